//! A small dense Levenberg–Marquardt with central-difference Jacobians (the problems here have at most a few hundred
//! parameters, so dense normal equations are cheap and keep the code short).
use nalgebra::{DMatrix, DVector};

pub(crate) struct LmResult {
    pub params: Vec<f64>,
    /// Sum of squared residuals at the optimum.
    pub cost: f64,
    /// `(JᵀJ)⁻¹` at the optimum (`None` when singular).
    pub jtj_inv: Option<DMatrix<f64>>,
    pub iterations: usize,
}

/// Residual blocks: parameters local to one block (a view's pose) only move that block's residuals, so their
/// Jacobian columns cost one block's evaluation instead of all of them.
pub(crate) struct Blocks {
    /// Residual range `[start, end)` of each block.
    pub ranges: Vec<(usize, usize)>,
    /// The block a parameter is local to, or `None` for parameters every residual depends on.
    pub of_param: Vec<Option<usize>>,
}

/// `f(p, None, out)` writes all residuals; `f(p, Some(b), out)` at least block `b`'s range.
pub(crate) trait Residuals: Fn(&[f64], Option<usize>, &mut [f64]) + Sync {}
impl<T: Fn(&[f64], Option<usize>, &mut [f64]) + Sync> Residuals for T {}

fn jacobian(f: &impl Residuals, p: &[f64], m: usize, blocks: Option<&Blocks>) -> DMatrix<f64> {
    use rayon::prelude::*;
    let n = p.len();
    let cols: Vec<(usize, Vec<f64>)> = (0..n)
        .into_par_iter()
        .map(|j| {
            let h = 1e-6 * p[j].abs().max(1e-2);
            let block = blocks.and_then(|b| b.of_param.get(j).copied().flatten());
            let (lo, hi) = match (block, blocks) {
                (Some(k), Some(b)) => b.ranges[k],
                _ => (0, m),
            };
            let mut q = p.to_vec();
            let mut rp = vec![0.0; m];
            let mut rm = vec![0.0; m];
            q[j] = p[j] + h;
            f(&q, block, &mut rp);
            q[j] = p[j] - h;
            f(&q, block, &mut rm);
            let col = rp[lo..hi]
                .iter()
                .zip(&rm[lo..hi])
                .map(|(a, b)| (a - b) / (2.0 * h))
                .collect();
            (lo, col)
        })
        .collect();
    let mut jac = DMatrix::zeros(m, n);
    for (j, (lo, col)) in cols.iter().enumerate() {
        for (k, v) in col.iter().enumerate() {
            jac[(lo + k, j)] = *v;
        }
    }
    jac
}

/// Minimises `Σ f(p)²` from `p0`; `f` writes `m` residuals.
pub(crate) fn minimise(
    f: impl Residuals,
    p0: Vec<f64>,
    m: usize,
    max_iter: usize,
    blocks: Option<&Blocks>,
) -> LmResult {
    let n = p0.len();
    let mut p = p0;
    let mut r = vec![0.0; m];
    f(&p, None, &mut r);
    let mut cost: f64 = r.iter().map(|v| v * v).sum();
    let mut mu = 1e-3;
    let mut iterations = 0;
    let mut jac = jacobian(&f, &p, m, blocks);
    for _ in 0..max_iter {
        iterations += 1;
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * DVector::from_column_slice(&r);
        let mut improved = false;
        for _ in 0..12 {
            let mut a = jtj.clone();
            for i in 0..n {
                a[(i, i)] += mu * jtj[(i, i)].max(1e-12);
            }
            let Some(ch) = a.cholesky() else {
                mu *= 10.0;
                continue;
            };
            let delta = ch.solve(&(-&jtr));
            let q: Vec<f64> = p.iter().zip(delta.iter()).map(|(a, d)| a + d).collect();
            let mut rq = vec![0.0; m];
            f(&q, None, &mut rq);
            let cq: f64 = rq.iter().map(|v| v * v).sum();
            if cq.is_finite() && cq < cost {
                let rel = (cost - cq) / cost.max(1e-300);
                let step = delta.norm() / (p.iter().map(|v| v * v).sum::<f64>().sqrt() + 1e-12);
                p = q;
                r = rq;
                cost = cq;
                mu = (mu / 3.0).max(1e-12);
                improved = true;
                if rel < 1e-14 || step < 1e-14 {
                    return finish(&f, p, m, cost, iterations, blocks);
                }
                break;
            }
            mu *= 4.0;
        }
        if !improved {
            break;
        }
        jac = jacobian(&f, &p, m, blocks);
    }
    finish(&f, p, m, cost, iterations, blocks)
}

fn finish(
    f: &impl Residuals,
    p: Vec<f64>,
    m: usize,
    cost: f64,
    iterations: usize,
    blocks: Option<&Blocks>,
) -> LmResult {
    let jac = jacobian(f, &p, m, blocks);
    let jtj = jac.transpose() * &jac;
    let jtj_inv = jtj.try_inverse();
    LmResult {
        params: p,
        cost,
        jtj_inv,
        iterations,
    }
}
