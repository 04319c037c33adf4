//! Minimum-cost assignment on a dense rectangular `f64` matrix.
//!
//! Written here (about 60 lines, shortest augmenting paths with potentials) rather than taken from `lsap`: it is
//! all the workspace needs, and the tracking metrics must reproduce py-motmetrics' optimum exactly, so the
//! invalid-pair handling stays in our hands.

/// Solves `min Σ cost[r][c]` over assignments of every row of the smaller side, returning `(row, col)` pairs
/// sorted by row. `cost` is `rows × cols`, row-major; entries must be finite.
pub(crate) fn assign(cost: &[f64], rows: usize, cols: usize) -> Vec<(usize, usize)> {
    if rows == 0 || cols == 0 || cost.len() != rows * cols {
        return Vec::new();
    }
    if rows > cols {
        let mut t = vec![0.0; rows * cols];
        for r in 0..rows {
            for c in 0..cols {
                t[c * rows + r] = cost[r * cols + c];
            }
        }
        let mut out: Vec<(usize, usize)> = assign(&t, cols, rows)
            .into_iter()
            .map(|(c, r)| (r, c))
            .collect();
        out.sort_unstable();
        return out;
    }
    // Rows n ≤ columns m; 1-based arrays with a virtual column 0 (the classic potentials formulation).
    let (n, m) = (rows, cols);
    let mut u = vec![0.0f64; n + 1];
    let mut v = vec![0.0f64; m + 1];
    let mut p = vec![0usize; m + 1]; // p[j]: row assigned to column j
    let mut way = vec![0usize; m + 1];
    let mut minv = vec![0.0f64; m + 1];
    let mut used = vec![false; m + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0usize;
        minv.iter_mut().for_each(|x| *x = f64::INFINITY);
        used.iter_mut().for_each(|x| *x = false);
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = f64::INFINITY;
            let mut j1 = 0usize;
            for j in 1..=m {
                if !used[j] {
                    let cur = cost[(i0 - 1) * m + (j - 1)] - u[i0] - v[j];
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
                break; // cannot happen with finite costs; guards against NaN input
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
    let mut out: Vec<(usize, usize)> = (1..=m)
        .filter(|&j| p[j] != 0)
        .map(|j| (p[j] - 1, j - 1))
        .collect();
    out.sort_unstable();
    out
}

/// Minimum-cost matching of maximum cardinality over the valid (`Some`) entries: py-motmetrics' semantics
/// (invalid pairs priced above any all-valid alternative, then dropped).
pub(crate) fn assign_partial(
    cost: &[Option<f64>],
    rows: usize,
    cols: usize,
) -> Vec<(usize, usize)> {
    let max_abs = cost.iter().flatten().fold(None, |acc: Option<f64>, &c| {
        Some(acc.map_or(c.abs(), |a| a.max(c.abs())))
    });
    let Some(max_abs) = max_abs else {
        return Vec::new();
    };
    let large = 2.0 * rows.min(cols) as f64 * (max_abs + 1.0) + 1.0;
    let dense: Vec<f64> = cost.iter().map(|c| c.unwrap_or(large)).collect();
    assign(&dense, rows, cols)
        .into_iter()
        .filter(|&(r, c)| cost[r * cols + c].is_some())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(cost: &[f64], rows: usize, cols: usize) -> f64 {
        // all injections of rows into cols (rows ≤ cols)
        fn rec(
            r: usize,
            rows: usize,
            cols: usize,
            used: &mut Vec<bool>,
            cost: &[f64],
            acc: f64,
            best: &mut f64,
        ) {
            if r == rows {
                *best = best.min(acc);
                return;
            }
            for c in 0..cols {
                if !used[c] {
                    used[c] = true;
                    rec(
                        r + 1,
                        rows,
                        cols,
                        used,
                        cost,
                        acc + cost[r * cols + c],
                        best,
                    );
                    used[c] = false;
                }
            }
        }
        let mut best = f64::INFINITY;
        rec(0, rows, cols, &mut vec![false; cols], cost, 0.0, &mut best);
        best
    }

    #[test]
    fn small_square_case() {
        // rows: worker, cols: job. Optimum: (0,1)=1, (1,0)=2, (2,2)=2 → 5.
        let c = [4.0, 1.0, 3.0, 2.0, 0.0, 5.0, 3.0, 2.0, 2.0];
        let a = assign(&c, 3, 3);
        assert_eq!(a, vec![(0, 1), (1, 0), (2, 2)]);
    }

    #[test]
    fn rectangular_matches_brute_force() {
        let mut s = 12345u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % 1000) as f64 / 100.0
        };
        for (rows, cols) in [(2, 5), (5, 2), (4, 4), (1, 6), (6, 1), (3, 4)] {
            for _ in 0..20 {
                let c: Vec<f64> = (0..rows * cols).map(|_| rnd()).collect();
                let a = assign(&c, rows, cols);
                assert_eq!(a.len(), rows.min(cols));
                let total: f64 = a.iter().map(|&(r, k)| c[r * cols + k]).sum();
                let best = if rows <= cols {
                    brute(&c, rows, cols)
                } else {
                    let mut t = vec![0.0; rows * cols];
                    for r in 0..rows {
                        for k in 0..cols {
                            t[k * rows + r] = c[r * cols + k];
                        }
                    }
                    brute(&t, cols, rows)
                };
                assert!(
                    (total - best).abs() < 1e-9,
                    "{rows}x{cols}: {total} vs {best}"
                );
            }
        }
    }

    #[test]
    fn partial_prefers_more_matches_over_cheaper_ones() {
        // Valid: (0,0)=0.1, (0,1)=0.9, (1,0)=0.9. Cheapest single pair is (0,0) but two pairs (0,1),(1,0) win.
        let c = [Some(0.1), Some(0.9), Some(0.9), None];
        assert_eq!(assign_partial(&c, 2, 2), vec![(0, 1), (1, 0)]);
        assert!(assign_partial(&[None, None], 1, 2).is_empty());
        assert!(assign(&[], 0, 3).is_empty());
    }
}
