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

/// [`assign`] on sparse costs: `edges` lists the allowed `(row, col, cost)` pairs (finite costs, each pair at most
/// once); every other pair is forbidden. The optimum is the one [`assign`] finds on the dense matrix with the
/// forbidden pairs at ∞ (the most pairs, then the least cost), but the work grows with the edges searched, not with
/// `rows × cols`: a crowd of thousands of boxes, each overlapping a few others, is solved in a fraction of a second
/// and linear memory. Ties may resolve differently from [`assign`].
///
/// Successive shortest augmenting paths (Dijkstra on reduced costs, one row at a time), with a private "stay
/// unassigned" column per row priced like [`assign`]'s forbidden pairs. `max_steps` bounds the edges relaxed in
/// all; more is [`CoreError::Limit`] (`Limit::AssignmentSteps`).
///
/// ```
/// use sunlit_core::assign_sparse;
/// // row 0 may take column 0 or 1, row 1 only column 0
/// let a = assign_sparse(2, 2, &[(0, 0, 0.1), (0, 1, 0.9), (1, 0, 0.2)], u64::MAX).unwrap();
/// assert_eq!(a, vec![Some(1), Some(0)]);
/// ```
pub fn assign_sparse(
    rows: usize,
    cols: usize,
    edges: &[(usize, usize, f64)],
    max_steps: u64,
) -> Result<Vec<Option<usize>>, CoreError> {
    for &(r, c, w) in edges {
        if r >= rows || c >= cols || !w.is_finite() {
            return Err(input(
                "assignment edges",
                format!("edge ({r}, {c}, {w}) outside the {rows}x{cols} matrix or not finite"),
            ));
        }
    }
    // the smaller side searches (as `assign` does), so unassigned rows are the fewest
    let transpose = rows > cols;
    let (n, m) = if transpose {
        (cols, rows)
    } else {
        (rows, cols)
    };
    let mut start = vec![0usize; n + 1];
    for &(r, c, _) in edges {
        start[if transpose { c } else { r } + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut adj = vec![(0usize, 0.0f64); edges.len()];
    let mut fill = start.clone();
    for &(r, c, w) in edges {
        let (i, j) = if transpose { (c, r) } else { (r, c) };
        adj[fill[i]] = (j, w);
        fill[i] += 1;
    }
    for i in 0..n {
        adj[start[i]..start[i + 1]].sort_by_key(|e| e.0);
        if adj[start[i]..start[i + 1]]
            .windows(2)
            .any(|w| w[0].0 == w[1].0)
        {
            return Err(input(
                "assignment edges",
                format!("a pair of row {i} is listed twice"),
            ));
        }
    }
    let max_abs = edges.iter().fold(0.0f64, |a, e| a.max(e.2.abs()));
    let big = (max_abs + 1.0) * (n.max(m) as f64 + 1.0) * 2.0;
    // columns 0..m are real, m + i is row i's "unassigned" column
    const NONE: usize = usize::MAX;
    let total = m + n;
    let mut u = vec![0.0f64; n];
    let mut v = vec![0.0f64; total];
    let mut row_of = vec![NONE; total];
    let mut col_of = vec![NONE; n];
    let mut dist = vec![f64::INFINITY; total];
    let mut pred = vec![NONE; total];
    let mut done = vec![false; total];
    let mut touched: Vec<usize> = Vec::new();
    let mut visited_rows: Vec<(usize, f64)> = Vec::new();
    let mut heap: std::collections::BinaryHeap<Key> = std::collections::BinaryHeap::new();
    let mut steps = 0u64;
    for s in 0..n {
        heap.clear();
        visited_rows.clear();
        for &j in &touched {
            dist[j] = f64::INFINITY;
            pred[j] = NONE;
            done[j] = false;
        }
        touched.clear();
        // equal distances pop first in, first out: a breadth-first walk over ties finds the short augmenting
        // paths first (ties are the rule in identity assignments, where every weight may be 1)
        let mut seq = 0u64;
        let mut relax = |i: usize,
                         di: f64,
                         u: &[f64],
                         v: &[f64],
                         dist: &mut [f64],
                         pred: &mut [usize],
                         done: &[bool],
                         touched: &mut Vec<usize>,
                         heap: &mut std::collections::BinaryHeap<Key>|
         -> Result<(), CoreError> {
            let own = (m + i, big);
            for &(j, w) in adj[start[i]..start[i + 1]]
                .iter()
                .chain(std::iter::once(&own))
            {
                steps += 1;
                if steps > max_steps {
                    return Err(CoreError::Limit(crate::LimitExceeded {
                        limit: crate::Limit::AssignmentSteps,
                        amount: steps,
                        max: max_steps,
                    }));
                }
                if done[j] {
                    continue;
                }
                let d = di + w - u[i] - v[j];
                if d < dist[j] {
                    if dist[j] == f64::INFINITY {
                        touched.push(j);
                    }
                    dist[j] = d;
                    pred[j] = i;
                    seq += 1;
                    heap.push(Key(d, seq, j));
                }
            }
            Ok(())
        };
        visited_rows.push((s, 0.0));
        relax(
            s,
            0.0,
            &u,
            &v,
            &mut dist,
            &mut pred,
            &done,
            &mut touched,
            &mut heap,
        )?;
        let (free, d_free) = loop {
            let Some(Key(d, _, j)) = heap.pop() else {
                return Err(input(
                    "assignment costs",
                    "no augmenting column found (non-finite potentials)",
                ));
            };
            if done[j] || d > dist[j] {
                continue;
            }
            done[j] = true;
            let i = row_of[j];
            if i == NONE {
                break (j, d);
            }
            visited_rows.push((i, d));
            relax(
                i,
                d,
                &u,
                &v,
                &mut dist,
                &mut pred,
                &done,
                &mut touched,
                &mut heap,
            )?;
        };
        for &(i, di) in &visited_rows {
            u[i] += d_free - di;
        }
        for &j in &touched {
            if done[j] && j != free {
                v[j] -= d_free - dist[j];
            }
        }
        let mut j = free;
        loop {
            let i = pred[j];
            let next = col_of[i];
            col_of[i] = j;
            row_of[j] = i;
            if i == s {
                break;
            }
            j = next;
        }
    }
    let mut out = vec![None; rows];
    for (i, &j) in col_of.iter().enumerate() {
        if j < m {
            let (r, c) = if transpose { (j, i) } else { (i, j) };
            out[r] = Some(c);
        }
    }
    Ok(out)
}

/// A heap entry (distance, insertion number, column) ordered so the smallest distance, then the earliest, pops
/// first.
#[derive(PartialEq)]
struct Key(f64, u64, usize);

impl Eq for Key {}

impl PartialOrd for Key {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for Key {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        o.0.total_cmp(&self.0).then_with(|| o.1.cmp(&self.1))
    }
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

        /// The sparse solver finds the dense solver's optimum: as many pairs, the same total cost.
        #[test]
        fn sparse_finds_the_dense_optimum(
            rows in 1usize..9,
            cols in 1usize..9,
            costs in proptest::collection::vec(0.0..1.0f64, 64),
            keep in proptest::collection::vec(proptest::bool::weighted(0.35), 64),
        ) {
            let mut dense = vec![f64::INFINITY; rows * cols];
            let mut edges = Vec::new();
            for r in 0..rows {
                for c in 0..cols {
                    let k = r * 8 + c;
                    if keep[k] {
                        dense[r * cols + c] = costs[k];
                        edges.push((r, c, costs[k]));
                    }
                }
            }
            let a = assign(&dense, rows, cols).unwrap();
            let b = assign_sparse(rows, cols, &edges, u64::MAX).unwrap();
            let count = |x: &[Option<usize>]| x.iter().flatten().count();
            prop_assert_eq!(count(&a), count(&b));
            let mut seen = vec![false; cols];
            for (r, j) in b.iter().enumerate() {
                if let Some(j) = j {
                    prop_assert!(dense[r * cols + j].is_finite());
                    prop_assert!(!seen[*j]);
                    seen[*j] = true;
                }
            }
            prop_assert!((total(&dense, cols, &a) - total(&dense, cols, &b)).abs() < 1e-9);
        }
    }

    #[test]
    fn sparse_prefers_more_pairs_then_less_cost_and_counts_its_steps() {
        // rows 0 and 1 both want column 0; the cheaper one gets it when neither has another column
        assert_eq!(
            assign_sparse(2, 1, &[(0, 0, 0.9), (1, 0, 0.1)], u64::MAX).unwrap(),
            vec![None, Some(0)]
        );
        assert_eq!(assign_sparse(3, 0, &[], 10).unwrap(), vec![None; 3]);
        assert!(assign_sparse(1, 1, &[(0, 1, 0.5)], 10).is_err());
        assert!(assign_sparse(1, 1, &[(0, 0, f64::NAN)], 10).is_err());
        assert!(assign_sparse(1, 2, &[(0, 0, 0.5), (0, 0, 0.4)], 10).is_err());
        // a chain of 2,000 rows, each overlapping its two neighbours' columns: solved, and the step limit bites
        let n = 2000;
        let mut e = Vec::new();
        for r in 0..n {
            e.push((r, r, 0.5));
            if r + 1 < n {
                e.push((r, r + 1, 0.1));
            }
        }
        let a = assign_sparse(n, n, &e, u64::MAX).unwrap();
        assert_eq!(a.iter().flatten().count(), n);
        let err = assign_sparse(n, n, &e, 1000).unwrap_err().to_string();
        assert!(err.contains("steps") && err.contains("1000"), "{err}");
    }
}
