//! Rectangular minimum-cost assignment (Hungarian method with potentials, O(n² m)).
//!
//! Shared by the tracker (track ↔ detection), fusion (IR ↔ colour) and the tracking metrics (py-motmetrics'
//! optimum): one solver, so they agree on ties and on forbidden pairs.

use crate::CoreError;

fn input(field: &'static str, reason: impl Into<String>) -> CoreError {
    CoreError::Invalid {
        field,
        reason: reason.into(),
    }
}

/// Assigns rows to columns minimising the total cost; `costs` is row-major `rows x cols`.
///
/// Non-finite costs (`f64::INFINITY`, NaN) mark forbidden pairs: they are never returned, and a row whose only
/// options are forbidden stays unassigned. Returns, per row, the assigned column. Ties resolve the same way for the
/// same input (the method has no randomness).
///
/// ```
/// use sunlit_core::assign;
/// let c = [4.0, 1.0, 3.0,
///          2.0, 0.0, 5.0];
/// assert_eq!(assign(&c, 2, 3).unwrap(), vec![Some(1), Some(0)]);
/// assert_eq!(assign(&[f64::INFINITY], 1, 1).unwrap(), vec![None]);
/// ```
pub fn assign(costs: &[f64], rows: usize, cols: usize) -> Result<Vec<Option<usize>>, CoreError> {
    let expected = rows
        .checked_mul(cols)
        .ok_or_else(|| input("assignment size", format!("{rows}x{cols} overflows")))?;
    if costs.len() != expected {
        return Err(input(
            "assignment costs",
            format!("{} values for a {rows}x{cols} matrix", costs.len()),
        ));
    }
    if rows == 0 || cols == 0 {
        return Ok(vec![None; rows]);
    }
    // Forbidden pairs get a cost larger than any all-allowed assignment, so they are used only when a row has no
    // allowed column left; they are dropped from the result afterwards.
    let max_abs = costs
        .iter()
        .filter(|c| c.is_finite())
        .fold(0.0f64, |m, c| m.max(c.abs()));
    let big = (max_abs + 1.0) * (rows.max(cols) as f64 + 1.0) * 2.0;
    let transpose = rows > cols;
    let (n, m) = if transpose {
        (cols, rows)
    } else {
        (rows, cols)
    };
    let at = |i: usize, j: usize| -> f64 {
        let c = if transpose {
            costs[j * cols + i]
        } else {
            costs[i * cols + j]
        };
        if c.is_finite() {
            c
        } else {
            big
        }
    };
    let col_of_row = hungarian(n, m, at)?;
    let mut out = vec![None; rows];
    for (i, j) in col_of_row.into_iter().enumerate() {
        let (r, c) = if transpose { (j, i) } else { (i, j) };
        if costs[r * cols + c].is_finite() {
            out[r] = Some(c);
        }
    }
    Ok(out)
}

/// Core for `n <= m`: returns the column of every row.
fn hungarian(n: usize, m: usize, a: impl Fn(usize, usize) -> f64) -> Result<Vec<usize>, CoreError> {
    let inf = f64::INFINITY;
    let mut u = vec![0.0; n + 1];
    let mut v = vec![0.0; m + 1];
    // p[j]: row (1-based) matched to column j (1-based), 0 = free. Column 0 is the virtual start.
    let mut p = vec![0usize; m + 1];
    let mut way = vec![0usize; m + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0usize;
        let mut minv = vec![inf; m + 1];
        let mut used = vec![false; m + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = inf;
            let mut j1 = 0usize;
            for j in 1..=m {
                if !used[j] {
                    let cur = a(i0 - 1, j - 1) - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            if j1 == 0 {
                return Err(input(
                    "assignment costs",
                    "no augmenting column found (non-finite potentials)",
                ));
            }
            for j in 0..=m {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut col_of_row = vec![0usize; n];
    for j in 1..=m {
        if p[j] > 0 {
            col_of_row[p[j] - 1] = j - 1;
        }
    }
    Ok(col_of_row)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn total(c: &[f64], cols: usize, a: &[Option<usize>]) -> f64 {
        a.iter()
            .enumerate()
            .filter_map(|(i, j)| j.map(|j| c[i * cols + j]))
            .sum()
    }

    /// Best total over all injective maps of rows into columns (small sizes only).
    fn brute(c: &[f64], rows: usize, cols: usize) -> f64 {
        fn rec(c: &[f64], rows: usize, cols: usize, i: usize, used: &mut Vec<bool>) -> f64 {
            if i == rows {
                return 0.0;
            }
            let mut best = f64::INFINITY;
            for j in 0..cols {
                if !used[j] {
                    used[j] = true;
                    best = best.min(c[i * cols + j] + rec(c, rows, cols, i + 1, used));
                    used[j] = false;
                }
            }
            best
        }
        if rows <= cols {
            rec(c, rows, cols, 0, &mut vec![false; cols])
        } else {
            let t: Vec<f64> = (0..cols)
                .flat_map(|j| (0..rows).map(move |i| (i, j)))
                .map(|(i, j)| c[i * cols + j])
                .collect();
            rec(&t, cols, rows, 0, &mut vec![false; rows])
        }
    }

    #[test]
    fn small_cases() {
        assert_eq!(assign(&[], 0, 3).unwrap(), Vec::<Option<usize>>::new());
        assert_eq!(assign(&[], 2, 0).unwrap(), vec![None, None]);
        // 3 rows, 2 columns: the row with the highest costs is left out.
        let c = [1.0, 9.0, 9.0, 1.0, 5.0, 5.0];
        assert_eq!(assign(&c, 3, 2).unwrap(), vec![Some(0), Some(1), None]);
        // Forbidden pair: row 0 may only take column 1.
        let c = [f64::INFINITY, 3.0, 1.0, 1.0];
        assert_eq!(assign(&c, 2, 2).unwrap(), vec![Some(1), Some(0)]);
        let c = [f64::NAN, f64::INFINITY];
        assert_eq!(assign(&c, 2, 1).unwrap(), vec![None, None]);
        assert!(assign(&[1.0, 2.0], 2, 2).is_err());
    }

    proptest! {
        #[test]
        fn matches_brute_force(rows in 1usize..5, cols in 1usize..5, seed in proptest::collection::vec(0.0..100.0f64, 16)) {
            let c: Vec<f64> = seed[..rows * cols].to_vec();
            let a = assign(&c, rows, cols).unwrap();
            prop_assert_eq!(a.iter().filter(|x| x.is_some()).count(), rows.min(cols));
            let mut seen = vec![false; cols];
            for j in a.iter().flatten() { prop_assert!(!seen[*j]); seen[*j] = true; }
            prop_assert!((total(&c, cols, &a) - brute(&c, rows, cols)).abs() < 1e-9);
        }
    }
}
