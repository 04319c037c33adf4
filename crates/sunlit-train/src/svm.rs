//! Linear SVM by dual coordinate descent (Hsieh, Chang, Lin, Keerthi, Sundararajan, ICML 2008 — the liblinear
//! solver for `-s 1` / `-s 3`).
//!
//! Minimises `0.5·|w|² + Σ C_i·ξ_i` (hinge) or `0.5·|w|² + Σ C_i·ξ_i²` (squared hinge), with
//! `ξ_i = max(0, 1 − y_i·(w·x_i + b))`. As in liblinear the bias is an extra constant feature `bias_scale` and
//! is regularised with the weights. Features are `f32` (a training set of 20 k HOG windows is 300 MB as f32),
//! `w` and every sum are `f64`. One thread, seeded permutation: the same data and seed give the same bits.
//!
//! ```
//! use sunlit_train::svm::{train_svm, Samples, SvmOptions};
//! let mut s = Samples::new(1);
//! for (x, y) in [(-2.0, false), (-1.0, false), (1.0, true), (2.0, true)] {
//!     s.push(&[x], y).unwrap();
//! }
//! let spec = SvmOptions::default().validate().unwrap();
//! let (svm, report) = train_svm(&s, &spec).unwrap();
//! assert!(report.converged);
//! assert!(svm.score(&[1.5]) > 0.0 && svm.score(&[-1.5]) < 0.0);
//! ```

use crate::rng::SplitMix64;
use crate::{Result, TrainError};
use serde::{Deserialize, Serialize};

/// Which loss the SVM minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Loss {
    /// L1-loss (standard hinge) SVM: box constraint `0 ≤ α ≤ C`.
    Hinge,
    /// L2-loss (squared hinge) SVM: `α ≥ 0`, diagonal `1/(2C)` added to Q (liblinear's default `-s 1`).
    SquaredHinge,
}

/// A dense set of labelled feature vectors, row-major `f32`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Samples {
    dim: usize,
    features: Vec<f32>,
    positive: Vec<bool>,
}

impl Samples {
    /// An empty set of `dim`-dimensional samples.
    pub fn new(dim: usize) -> Self {
        Self {
            dim,
            features: Vec::new(),
            positive: Vec::new(),
        }
    }
    /// Appends one sample; its length must be `dim` and every value finite.
    pub fn push(&mut self, x: &[f32], positive: bool) -> Result<()> {
        if x.len() != self.dim {
            return Err(TrainError::Dimension {
                what: "sample",
                expected: self.dim,
                actual: x.len(),
            });
        }
        if let Some(index) = x.iter().position(|v| !v.is_finite()) {
            return Err(TrainError::NonFinite {
                what: "sample",
                index,
            });
        }
        self.features.extend_from_slice(x);
        self.positive.push(positive);
        Ok(())
    }
    /// Appends every sample of `other` (same dimension).
    pub fn extend(&mut self, other: &Samples) -> Result<()> {
        if other.dim != self.dim {
            return Err(TrainError::Dimension {
                what: "sample set",
                expected: self.dim,
                actual: other.dim,
            });
        }
        self.features.extend_from_slice(&other.features);
        self.positive.extend_from_slice(&other.positive);
        Ok(())
    }
    /// Length of every feature vector.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.positive.len()
    }
    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.positive.is_empty()
    }
    /// Sample `i`'s features (empty slice outside).
    pub fn row(&self, i: usize) -> &[f32] {
        self.features
            .get(i * self.dim..(i + 1) * self.dim)
            .unwrap_or(&[])
    }
    /// Whether sample `i` is positive (`false` outside).
    pub fn is_positive(&self, i: usize) -> bool {
        self.positive.get(i).copied().unwrap_or(false)
    }
    /// `(positives, negatives)`.
    pub fn counts(&self) -> (usize, usize) {
        let p = self.positive.iter().filter(|&&b| b).count();
        (p, self.len() - p)
    }
}

/// SVM options as given by a user; [`SvmOptions::validate`] turns them into an [`SvmSpec`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SvmOptions {
    /// Hinge or squared hinge.
    pub loss: Loss,
    /// Cost of a margin violation (liblinear `-c`).
    pub c: f64,
    /// Multiplier of `c` for positive samples (liblinear `-w1`); negatives use `c`.
    pub positive_weight: f64,
    /// Stop when the projected-gradient spread `max PG − min PG` falls below this (liblinear `-e`, default 0.1).
    pub tolerance: f64,
    /// At most this many passes over the data.
    pub max_epochs: usize,
    /// Value of the constant bias feature (liblinear `-B`); 0 trains without a bias.
    pub bias_scale: f64,
    /// Skip variables stuck at a bound (liblinear's shrinking); the result satisfies the same tolerance.
    pub shrinking: bool,
    /// Seed of the per-epoch random permutation.
    pub seed: u64,
}

impl Default for SvmOptions {
    fn default() -> Self {
        Self {
            loss: Loss::SquaredHinge,
            c: 0.01,
            positive_weight: 1.0,
            tolerance: 0.1,
            max_epochs: 1000,
            bias_scale: 1.0,
            shrinking: true,
            seed: 0,
        }
    }
}

/// Validated SVM options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SvmSpec(SvmOptions);

impl SvmSpec {
    /// The validated options.
    pub fn options(&self) -> &SvmOptions {
        &self.0
    }
}

impl SvmOptions {
    /// Checks every option once.
    pub fn validate(self) -> Result<SvmSpec> {
        let positive = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(TrainError::Invalid {
                    field,
                    reason: format!("must be a positive finite number, got {v}"),
                })
            }
        };
        positive("c", self.c)?;
        positive("positive_weight", self.positive_weight)?;
        positive("tolerance", self.tolerance)?;
        if !(self.bias_scale.is_finite() && self.bias_scale >= 0.0) {
            return Err(TrainError::Invalid {
                field: "bias_scale",
                reason: format!("must be finite and >= 0, got {}", self.bias_scale),
            });
        }
        if self.max_epochs == 0 {
            return Err(TrainError::Invalid {
                field: "max_epochs",
                reason: "must be at least 1".into(),
            });
        }
        Ok(SvmSpec(self))
    }
}

/// A trained linear classifier: `score(x) = w·x + bias`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearSvm {
    /// `w`, one per feature.
    pub weights: Vec<f32>,
    /// The bias.
    pub bias: f32,
}

impl LinearSvm {
    /// `w·x + bias` in `f64` (0-padded / truncated to the shorter length).
    pub fn score(&self, x: &[f32]) -> f64 {
        dot_f32(&self.weights, x) + self.bias as f64
    }
}

/// What the solver did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SvmReport {
    /// Passes over the data made.
    pub epochs: usize,
    /// True when the tolerance was met before `max_epochs`.
    pub converged: bool,
    /// Primal objective at the returned `w` (bias included in the regulariser, as trained).
    pub primal: f64,
    /// Dual objective (maximisation form); `primal − dual ≥ 0` is the duality gap.
    pub dual: f64,
    /// Samples with `α > 0`.
    pub support_vectors: usize,
}

fn dot_f64_f32(w: &[f64], x: &[f32]) -> f64 {
    // Four independent sums so the loop vectorises; order is fixed, so results are reproducible.
    let mut acc = [0.0f64; 4];
    let n = w.len().min(x.len());
    let (wc, xc) = (w[..n].chunks_exact(4), x[..n].chunks_exact(4));
    let (wr, xr) = (wc.remainder(), xc.remainder());
    for (a, b) in wc.zip(xc) {
        for k in 0..4 {
            acc[k] += a[k] * b[k] as f64;
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (a, b) in wr.iter().zip(xr) {
        s += a * *b as f64;
    }
    s
}

/// `a·b` of two `f32` slices accumulated in `f64`.
pub fn dot_f32(a: &[f32], b: &[f32]) -> f64 {
    let mut acc = [0.0f64; 4];
    let n = a.len().min(b.len());
    let (ac, bc) = (a[..n].chunks_exact(4), b[..n].chunks_exact(4));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (p, q) in ac.zip(bc) {
        for k in 0..4 {
            acc[k] += p[k] as f64 * q[k] as f64;
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (p, q) in ar.iter().zip(br) {
        s += *p as f64 * *q as f64;
    }
    s
}

fn axpy(w: &mut [f64], d: f64, x: &[f32]) {
    for (wi, xi) in w.iter_mut().zip(x) {
        *wi += d * *xi as f64;
    }
}

/// Trains a linear SVM on `samples` (both classes needed).
pub fn train_svm(samples: &Samples, spec: &SvmSpec) -> Result<(LinearSvm, SvmReport)> {
    let o = spec.0;
    let (pos, neg) = samples.counts();
    if pos == 0 || neg == 0 {
        return Err(TrainError::OneClass {
            positives: pos,
            negatives: neg,
        });
    }
    let l = samples.len();
    let dim = samples.dim();
    let b = o.bias_scale;
    let cost = |i: usize| {
        if samples.is_positive(i) {
            o.c * o.positive_weight
        } else {
            o.c
        }
    };
    // Hinge: 0 ≤ α ≤ C_i, no diagonal. Squared hinge: α ≥ 0, diagonal 1/(2 C_i).
    let (upper, diag): (Vec<f64>, Vec<f64>) = (0..l)
        .map(|i| match o.loss {
            Loss::Hinge => (cost(i), 0.0),
            Loss::SquaredHinge => (f64::INFINITY, 0.5 / cost(i)),
        })
        .unzip();
    let qd: Vec<f64> = (0..l)
        .map(|i| dot_f32(samples.row(i), samples.row(i)) + b * b + diag[i])
        .collect();
    let y = |i: usize| if samples.is_positive(i) { 1.0 } else { -1.0 };

    let mut alpha = vec![0.0f64; l];
    let mut w = vec![0.0f64; dim];
    let mut wb = 0.0f64; // coefficient of the bias feature
    let mut index: Vec<usize> = (0..l).collect();
    let mut active = l;
    let mut rng = SplitMix64::new(o.seed);
    let (mut pg_max_old, mut pg_min_old) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut epochs = 0;
    let mut converged = false;

    while epochs < o.max_epochs {
        epochs += 1;
        let (mut pg_max, mut pg_min) = (f64::NEG_INFINITY, f64::INFINITY);
        rng.shuffle(&mut index[..active]);
        let mut s = 0;
        while s < active {
            let i = index[s];
            let yi = y(i);
            let xi = samples.row(i);
            let g = yi * (dot_f64_f32(&w, xi) + wb * b) - 1.0 + diag[i] * alpha[i];
            let mut pg = 0.0;
            if alpha[i] == 0.0 {
                if g > pg_max_old && o.shrinking {
                    active -= 1;
                    index.swap(s, active);
                    continue;
                } else if g < 0.0 {
                    pg = g;
                }
            } else if alpha[i] == upper[i] {
                if g < pg_min_old && o.shrinking {
                    active -= 1;
                    index.swap(s, active);
                    continue;
                } else if g > 0.0 {
                    pg = g;
                }
            } else {
                pg = g;
            }
            pg_max = pg_max.max(pg);
            pg_min = pg_min.min(pg);
            if pg.abs() > 1e-12 {
                let old = alpha[i];
                alpha[i] = (old - g / qd[i]).clamp(0.0, upper[i]);
                let d = (alpha[i] - old) * yi;
                axpy(&mut w, d, xi);
                wb += d * b;
            }
            s += 1;
        }
        if pg_max - pg_min <= o.tolerance {
            if active == l {
                converged = true;
                break;
            }
            // Shrunk variables may have moved off the bound: check everyone once more.
            active = l;
            pg_max_old = f64::INFINITY;
            pg_min_old = f64::NEG_INFINITY;
            continue;
        }
        pg_max_old = if pg_max <= 0.0 { f64::INFINITY } else { pg_max };
        pg_min_old = if pg_min >= 0.0 {
            f64::NEG_INFINITY
        } else {
            pg_min
        };
    }

    let wsq = w.iter().map(|v| v * v).sum::<f64>() + wb * wb;
    let mut primal = 0.5 * wsq;
    let mut dual = -0.5 * wsq;
    for i in 0..l {
        let margin = 1.0 - y(i) * (dot_f64_f32(&w, samples.row(i)) + wb * b);
        let xi = margin.max(0.0);
        primal += cost(i) * if o.loss == Loss::Hinge { xi } else { xi * xi };
        dual += alpha[i] - 0.5 * diag[i] * alpha[i] * alpha[i];
    }
    let report = SvmReport {
        epochs,
        converged,
        primal,
        dual,
        support_vectors: alpha.iter().filter(|&&a| a > 0.0).count(),
    };
    let svm = LinearSvm {
        weights: w.iter().map(|&v| v as f32).collect(),
        bias: (wb * b) as f32,
    };
    Ok((svm, report))
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    fn spec(loss: Loss, c: f64, tol: f64) -> SvmSpec {
        SvmOptions {
            loss,
            c,
            tolerance: tol,
            max_epochs: 100_000,
            ..SvmOptions::default()
        }
        .validate()
        .unwrap()
    }

    /// Primal objective of (w, b) with the bias regularised, as the solver defines it.
    fn primal(s: &Samples, w: &[f64], wb: f64, loss: Loss, c: f64) -> f64 {
        let mut p = 0.5 * (w.iter().map(|v| v * v).sum::<f64>() + wb * wb);
        for i in 0..s.len() {
            let f: f64 = s
                .row(i)
                .iter()
                .zip(w)
                .map(|(x, w)| *x as f64 * w)
                .sum::<f64>()
                + wb;
            let y = if s.is_positive(i) { 1.0 } else { -1.0 };
            let xi = (1.0 - y * f).max(0.0);
            p += c * if loss == Loss::Hinge { xi } else { xi * xi };
        }
        p
    }

    fn toy(n: usize, overlap: f64, seed: u64) -> Samples {
        let mut g = SplitMix64::new(seed);
        let mut s = Samples::new(2);
        for i in 0..n {
            let pos = i % 2 == 0;
            let c = if pos { 1.0 } else { -1.0 };
            let x = c + (g.unit() - 0.5) * 2.0 * overlap;
            let y = 0.5 * c + (g.unit() - 0.5) * 2.0 * overlap;
            s.push(&[x as f32, y as f32], pos).unwrap();
        }
        s
    }

    #[test]
    fn separable_1d_has_the_known_max_margin_solution() {
        // Points ±1 and ±2, hinge loss, large C: the hard-margin SVM in (w, b) with b regularised is
        // w = 1, b = 0 (margin 1 at x = ±1).
        let mut s = Samples::new(1);
        for (x, y) in [(-2.0, false), (-1.0, false), (1.0, true), (2.0, true)] {
            s.push(&[x], y).unwrap();
        }
        let (svm, r) = train_svm(&s, &spec(Loss::Hinge, 100.0, 1e-9)).unwrap();
        assert!(r.converged);
        assert!((svm.weights[0] - 1.0).abs() < 1e-6, "{svm:?}");
        assert!(svm.bias.abs() < 1e-6, "{svm:?}");
        assert_eq!(r.support_vectors, 2);
        assert!(
            (r.primal - 0.5).abs() < 1e-6 && (r.dual - 0.5).abs() < 1e-6,
            "{r:?}"
        );
    }

    #[test]
    fn non_separable_matches_a_brute_force_minimum() {
        let s = toy(60, 1.3, 11);
        for loss in [Loss::Hinge, Loss::SquaredHinge] {
            let c = 0.5;
            let (svm, r) = train_svm(&s, &spec(loss, c, 1e-8)).unwrap();
            assert!(r.converged, "{loss:?}");
            let w = [svm.weights[0] as f64, svm.weights[1] as f64];
            let ours = primal(&s, &w, svm.bias as f64, loss, c);
            assert!((ours - r.primal).abs() < 1e-4, "{ours} vs {}", r.primal);
            // Duality gap closes at the optimum.
            assert!(
                r.primal - r.dual >= -1e-9 && r.primal - r.dual < 1e-5,
                "{loss:?} {r:?}"
            );
            // Brute force over a grid around the solution and random far points: nothing is lower.
            let mut best = f64::INFINITY;
            for a in -40..=40 {
                for bb in -40..=40 {
                    for cc in -20..=20 {
                        let cand = [w[0] + a as f64 * 0.01, w[1] + bb as f64 * 0.01];
                        best = best.min(primal(
                            &s,
                            &cand,
                            svm.bias as f64 + cc as f64 * 0.01,
                            loss,
                            c,
                        ));
                    }
                }
            }
            assert!(ours <= best + 1e-6, "{loss:?}: solver {ours}, grid {best}");
            assert!(ours < primal(&s, &[0.0, 0.0], 0.0, loss, c));
        }
    }

    #[test]
    fn kkt_conditions_hold_at_the_optimum() {
        // Hinge: margin > 1 ⇒ α = 0; margin < 1 ⇒ α = C. Checked through the scores: no point with a margin
        // clearly below 1 may be unbounded, so the subgradient of the primal contains 0.
        let s = toy(80, 1.0, 5);
        let c = 1.0;
        let (svm, _) = train_svm(&s, &spec(Loss::Hinge, c, 1e-10)).unwrap();
        // Subgradient: w − C Σ_{m<1} y x − C Σ_{m=1} θ y x = 0 with θ ∈ [0,1]. Check the part with strict margins
        // leaves a residual that the m≈1 points can cancel: here simply that the full gradient of the smooth
        // squared-hinge model is ~0 is covered below; for hinge check ‖w‖ is consistent with the active set.
        let mut g = [
            svm.weights[0] as f64,
            svm.weights[1] as f64,
            svm.bias as f64,
        ];
        let mut on_margin = Vec::new();
        for i in 0..s.len() {
            let y = if s.is_positive(i) { 1.0 } else { -1.0 };
            let x = s.row(i);
            let m = y * svm.score(x);
            let v = [y * x[0] as f64, y * x[1] as f64, y];
            if m < 1.0 - 1e-5 {
                for k in 0..3 {
                    g[k] -= c * v[k];
                }
            } else if m <= 1.0 + 1e-5 {
                on_margin.push(v);
            }
        }
        // The margin points (≤ 3 in general position) must absorb the residual with θ ∈ [0, 1].
        assert!(
            on_margin.len() <= 3 && !on_margin.is_empty(),
            "{}",
            on_margin.len()
        );
        // Solve least squares θ for residual g = C Σ θ_j v_j via normal equations (tiny system).
        let n = on_margin.len();
        let mut a = vec![vec![0.0; n + 1]; n];
        for r in 0..n {
            for k in 0..n {
                a[r][k] = (0..3)
                    .map(|d| on_margin[r][d] * on_margin[k][d])
                    .sum::<f64>()
                    * c;
            }
            a[r][n] = (0..3).map(|d| on_margin[r][d] * g[d]).sum();
        }
        for p in 0..n {
            let piv = a[p][p];
            for k in 0..=n {
                a[p][k] /= piv;
            }
            for r in 0..n {
                if r != p {
                    let f = a[r][p];
                    for k in 0..=n {
                        a[r][k] -= f * a[p][k];
                    }
                }
            }
        }
        let theta: Vec<f64> = (0..n).map(|r| a[r][n]).collect();
        for t in &theta {
            assert!((-1e-3..=1.0 + 1e-3).contains(t), "{theta:?}");
        }
        let mut res = g;
        for (v, t) in on_margin.iter().zip(&theta) {
            for k in 0..3 {
                res[k] -= c * t * v[k];
            }
        }
        assert!(res.iter().all(|r| r.abs() < 1e-3), "{res:?}");
    }

    #[test]
    fn squared_hinge_gradient_vanishes() {
        let s = toy(100, 1.2, 9);
        let c = 2.0;
        let (svm, r) = train_svm(&s, &spec(Loss::SquaredHinge, c, 1e-10)).unwrap();
        assert!(r.converged);
        let mut g = [
            svm.weights[0] as f64,
            svm.weights[1] as f64,
            svm.bias as f64,
        ];
        for i in 0..s.len() {
            let y = if s.is_positive(i) { 1.0 } else { -1.0 };
            let x = s.row(i);
            let xi = (1.0 - y * svm.score(x)).max(0.0);
            let v = [x[0] as f64, x[1] as f64, 1.0];
            for k in 0..3 {
                g[k] -= 2.0 * c * xi * y * v[k];
            }
        }
        assert!(g.iter().all(|v| v.abs() < 1e-4), "{g:?}");
    }

    #[test]
    fn shrinking_does_not_change_the_answer_and_seed_gives_same_bits() {
        let s = toy(200, 1.0, 1);
        let mut o = SvmOptions {
            c: 1.0,
            tolerance: 1e-6,
            max_epochs: 10_000,
            ..SvmOptions::default()
        };
        let (a, _) = train_svm(&s, &o.validate().unwrap()).unwrap();
        let (a2, _) = train_svm(&s, &o.validate().unwrap()).unwrap();
        assert_eq!(a, a2);
        o.shrinking = false;
        let (b, _) = train_svm(&s, &o.validate().unwrap()).unwrap();
        for (x, y) in a.weights.iter().zip(&b.weights) {
            assert!((x - y).abs() < 1e-3, "{a:?} {b:?}");
        }
        assert!((a.bias - b.bias).abs() < 1e-3);
    }

    #[test]
    fn iteration_cap_is_reported() {
        let s = toy(200, 2.0, 2);
        let o = SvmOptions {
            c: 10.0,
            tolerance: 1e-12,
            max_epochs: 3,
            loss: Loss::Hinge,
            ..SvmOptions::default()
        };
        let (_, r) = train_svm(&s, &o.validate().unwrap()).unwrap();
        assert_eq!(r.epochs, 3);
        assert!(!r.converged);
    }

    #[test]
    fn bad_input_is_an_error() {
        let mut s = Samples::new(2);
        assert!(matches!(
            s.push(&[1.0], true),
            Err(TrainError::Dimension {
                expected: 2,
                actual: 1,
                ..
            })
        ));
        assert!(matches!(
            s.push(&[1.0, f32::NAN], true),
            Err(TrainError::NonFinite { index: 1, .. })
        ));
        s.push(&[1.0, 1.0], true).unwrap();
        let sp = SvmOptions::default().validate().unwrap();
        assert!(matches!(
            train_svm(&s, &sp),
            Err(TrainError::OneClass {
                positives: 1,
                negatives: 0
            })
        ));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(SvmOptions {
                c: bad,
                ..SvmOptions::default()
            }
            .validate()
            .is_err());
            assert!(SvmOptions {
                tolerance: bad,
                ..SvmOptions::default()
            }
            .validate()
            .is_err());
        }
        assert!(SvmOptions {
            max_epochs: 0,
            ..SvmOptions::default()
        }
        .validate()
        .is_err());
    }
}
