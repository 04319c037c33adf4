//! Minimum-cost assignment for the tracking metrics, on top of `sunlit_core::assign` (the workspace's one
//! rectangular Hungarian solver, shared with the tracker): dense costs, and py-motmetrics' partial semantics.

/// Solves `min Σ cost[r][c]` over assignments of every row of the smaller side, returning `(row, col)` pairs
/// sorted by row. `cost` is `rows × cols`, row-major; entries must be finite.
pub(crate) fn assign(cost: &[f64], rows: usize, cols: usize) -> Vec<(usize, usize)> {
    sunlit_core::assign(cost, rows, cols)
        .map(|a| {
            a.into_iter()
                .enumerate()
                .filter_map(|(r, c)| c.map(|c| (r, c)))
                .collect()
        })
        .unwrap_or_default()
}

/// Minimum-cost matching of maximum cardinality over the valid (`Some`) entries: py-motmetrics' semantics
/// (invalid pairs priced above any all-valid alternative, then dropped — `sunlit_core::assign` treats non-finite
/// costs exactly so).
pub(crate) fn assign_partial(
    cost: &[Option<f64>],
    rows: usize,
    cols: usize,
) -> Vec<(usize, usize)> {
    let dense: Vec<f64> = cost.iter().map(|c| c.unwrap_or(f64::INFINITY)).collect();
    assign(&dense, rows, cols)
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
