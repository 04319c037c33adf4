//! Zhang's method: homographies → closed-form K → Levenberg–Marquardt over K, distortion and board poses.
use nalgebra::{DMatrix, Matrix3};
use sunlit_camera::{CameraModel, Intrinsics, RigidTransform};

use crate::board::BoardSpec;
use crate::error::invalid;
use crate::geom::{homography, pose_from_homography, rodrigues_log, smallest_right_singular};
use crate::lens::{DistortionModel, LensDistortion};
use crate::{lm, CalibError, Result};

/// Which camera parameters the optimisation may move (OpenCV's `CALIB_*` flags of the same names).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntrinsicsOptions {
    /// Polynomial (default) or rational radial distortion (`CALIB_RATIONAL_MODEL`).
    pub model: DistortionModel,
    /// `fx / fy` stays at its initial value (`CALIB_FIX_ASPECT_RATIO`): the intrinsic guess's ratio, or 1 without
    /// a guess.
    pub fix_aspect_ratio: bool,
    /// The principal point stays at the guess's, or the image centre without one (`CALIB_FIX_PRINCIPAL_POINT`).
    pub fix_principal_point: bool,
    /// p1 = p2 = 0 (`CALIB_ZERO_TANGENT_DIST`).
    pub zero_tangential: bool,
    /// `fix_k[i]`: k(i+1) stays at its initial value, 0 or the guess's (`CALIB_FIX_K1..K6`). k4..k6 exist only in
    /// the rational model.
    pub fix_k: [bool; 6],
    /// A view whose RMS exceeds this multiple of the median view RMS is flagged as an outlier.
    pub outlier_factor: f64,
    /// Most Levenberg–Marquardt iterations (1..=10000).
    pub max_iterations: usize,
}

impl Default for IntrinsicsOptions {
    fn default() -> Self {
        Self {
            model: DistortionModel::Polynomial,
            fix_aspect_ratio: false,
            fix_principal_point: false,
            zero_tangential: false,
            fix_k: [false; 6],
            outlier_factor: 2.0,
            max_iterations: 100,
        }
    }
}

/// A starting camera for the optimisation (`CALIB_USE_INTRINSIC_GUESS`): Zhang's closed form is skipped, fixed
/// parameters keep the guess's values and a fixed aspect ratio is the guess's `fx / fy`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraGuess {
    /// Starting intrinsics (pixels).
    pub intrinsics: Intrinsics,
    /// Starting distortion.
    pub distortion: LensDistortion,
}

/// Validated [`IntrinsicsOptions`], optionally with an intrinsic guess.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntrinsicsSpec {
    o: IntrinsicsOptions,
    guess: Option<CameraGuess>,
}

impl IntrinsicsSpec {
    /// Checks the options (outlier factor finite and > 1, iterations 1..=10000, no k4..k6 flag without the
    /// rational model) or fails with [`crate::CalibError::Invalid`]. No guess.
    pub fn new(o: IntrinsicsOptions) -> Result<Self> {
        if !o.outlier_factor.is_finite() || o.outlier_factor <= 1.0 {
            return Err(invalid(
                "outlier factor",
                format!("must be finite and > 1, got {}", o.outlier_factor),
            ));
        }
        if !(1..=10_000).contains(&o.max_iterations) {
            return Err(invalid(
                "max iterations",
                format!("must be 1..=10000, got {}", o.max_iterations),
            ));
        }
        if o.model == DistortionModel::Polynomial && o.fix_k[3..].iter().any(|&f| f) {
            return Err(invalid(
                "fix k4..k6",
                "k4, k5 and k6 exist only in the rational model; enable it or drop these flags",
            ));
        }
        Ok(Self { o, guess: None })
    }

    /// The same options starting from `guess` (`CALIB_USE_INTRINSIC_GUESS`). Its k4..k6 must be 0 unless the model
    /// is rational; with `zero_tangential` its p1, p2 are replaced by 0.
    pub fn with_guess(mut self, guess: CameraGuess) -> Result<Self> {
        let d = guess.distortion;
        if d.k.iter().chain([&d.p1, &d.p2]).any(|v| !v.is_finite()) {
            return Err(invalid(
                "intrinsic guess",
                "non-finite distortion coefficient",
            ));
        }
        if self.o.model == DistortionModel::Polynomial && !d.is_polynomial() {
            return Err(invalid(
                "intrinsic guess",
                "the guess has rational coefficients (k4..k6) but the model is polynomial",
            ));
        }
        let mut g = guess;
        if self.o.zero_tangential {
            g.distortion.p1 = 0.0;
            g.distortion.p2 = 0.0;
        }
        self.guess = Some(g);
        Ok(self)
    }

    /// The validated options.
    pub fn options(&self) -> &IntrinsicsOptions {
        &self.o
    }
    /// The starting camera, when one was given.
    pub fn guess(&self) -> Option<&CameraGuess> {
        self.guess.as_ref()
    }
}

/// One standard deviation of each camera parameter (0 for fixed ones), from the Jacobian at the optimum.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct ParamStdDev {
    /// Of `fx`, pixels.
    pub fx: f64,
    /// Of `fy`, pixels.
    pub fy: f64,
    /// Of `cx`, pixels.
    pub cx: f64,
    /// Of `cy`, pixels.
    pub cy: f64,
    /// Of `k1`.
    pub k1: f64,
    /// Of `k2`.
    pub k2: f64,
    /// Of `p1`.
    pub p1: f64,
    /// Of `p2`.
    pub p2: f64,
    /// Of `k3`.
    pub k3: f64,
    /// Of `k4` (rational model).
    pub k4: f64,
    /// Of `k5` (rational model).
    pub k5: f64,
    /// Of `k6` (rational model).
    pub k6: f64,
}

/// How one view fits the calibrated camera.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewFit {
    /// The board's pose in the camera (metres).
    pub camera_from_board: RigidTransform,
    /// RMS of the 2D reprojection error over the view's points, pixels.
    pub rms_px: f64,
    /// Largest reprojection error of the view, pixels.
    pub max_px: f64,
    /// RMS above `outlier_factor` x the median view's.
    pub outlier: bool,
    /// The board points reprojected through the calibration, in detection order.
    pub reprojected: Vec<[f64; 2]>,
}

/// Result of [`calibrate_intrinsics`].
#[derive(Debug, Clone, PartialEq)]
pub struct IntrinsicsCalibration {
    /// Sunlit's camera model: exact for the polynomial model; for the rational model its distortion is the
    /// polynomial nearest to [`IntrinsicsCalibration::distortion`] (see `polynomial_fit_px`).
    pub camera: CameraModel,
    /// The fitted distortion, exactly (OpenCV's coefficients; k4..k6 with the rational model).
    pub distortion: LensDistortion,
    /// Worst pixel distance over the image between `camera` and the fitted lens (0 when exact).
    pub polynomial_fit_px: f64,
    /// One standard deviation of each parameter.
    pub std_dev: ParamStdDev,
    /// Per view, in input order.
    pub views: Vec<ViewFit>,
    /// RMS 2D reprojection error over all points (OpenCV's returned `rms`), pixels.
    pub rms_px: f64,
    /// Levenberg–Marquardt iterations run.
    pub iterations: usize,
}

pub(crate) const MIN_VIEWS: usize = 3;

/// Parameter vector layout of one camera under a spec: the free parameters in the order focal, principal point,
/// free k1..k6, p1 p2; fixed ones keep `k0` / `d0`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CamLayout {
    pub o: IntrinsicsOptions,
    /// Initial `[fx, fy, cx, cy]`.
    pub k0: [f64; 4],
    pub d0: LensDistortion,
    /// The focal lengths come from another camera (`CALIB_SAME_FOCAL_LENGTH`, second camera).
    pub shared_focal: bool,
}

impl CamLayout {
    pub fn new(o: IntrinsicsOptions, k: &Intrinsics, d: &LensDistortion) -> Self {
        Self {
            o,
            k0: [k.fx, k.fy, k.cx, k.cy],
            d0: *d,
            shared_focal: false,
        }
    }

    fn free_k(&self, i: usize) -> bool {
        !self.o.fix_k[i] && (i < 3 || self.o.model == DistortionModel::Rational)
    }

    fn focal_len(&self) -> usize {
        match (self.shared_focal, self.o.fix_aspect_ratio) {
            (true, _) => 0,
            (false, true) => 1,
            (false, false) => 2,
        }
    }

    pub fn len(&self) -> usize {
        self.focal_len()
            + 2 * usize::from(!self.o.fix_principal_point)
            + (0..6).filter(|&i| self.free_k(i)).count()
            + 2 * usize::from(!self.o.zero_tangential)
    }

    /// `fx / fy` kept by `fix_aspect_ratio`.
    fn aspect(&self) -> f64 {
        self.k0[0] / self.k0[1]
    }

    pub fn pack(&self, k: &[f64; 4], d: &LensDistortion, out: &mut Vec<f64>) {
        match self.focal_len() {
            2 => out.extend([k[0], k[1]]),
            1 => out.push(k[0]),
            _ => {}
        }
        if !self.o.fix_principal_point {
            out.extend([k[2], k[3]]);
        }
        for i in 0..6 {
            if self.free_k(i) {
                out.push(d.k[i]);
            }
        }
        if !self.o.zero_tangential {
            out.extend([d.p1, d.p2]);
        }
    }

    /// `[fx, fy, cx, cy]` and distortion; `focal` supplies `[fx, fy]` when they are shared.
    pub fn unpack(&self, p: &[f64], focal: Option<[f64; 2]>) -> ([f64; 4], LensDistortion) {
        let mut i = 0;
        let mut next = || {
            let v = p[i];
            i += 1;
            v
        };
        let (fx, fy) = match (self.focal_len(), focal) {
            (0, Some(f)) => (f[0], f[1]),
            (0, None) => (self.k0[0], self.k0[1]),
            (1, _) => {
                let fx = next();
                (fx, fx / self.aspect())
            }
            _ => (next(), next()),
        };
        let (cx, cy) = if self.o.fix_principal_point {
            (self.k0[2], self.k0[3])
        } else {
            (next(), next())
        };
        let mut d = self.d0;
        for j in 0..6 {
            if self.free_k(j) {
                d.k[j] = next();
            } else if j >= 3 && self.o.model == DistortionModel::Polynomial {
                d.k[j] = 0.0;
            }
        }
        if self.o.zero_tangential {
            (d.p1, d.p2) = (0.0, 0.0);
        } else {
            (d.p1, d.p2) = (next(), next());
        }
        ([fx, fy, cx, cy], d)
    }

    /// Standard deviations from the covariance block starting at `off`; `focal` supplies those of shared focal
    /// lengths.
    pub fn std_dev(&self, cov: &DMatrix<f64>, off: usize, focal: Option<[f64; 2]>) -> ParamStdDev {
        let mut i = off;
        let mut next = || {
            let v = cov[(i, i)].max(0.0).sqrt();
            i += 1;
            v
        };
        let (fx, fy) = match self.focal_len() {
            0 => focal.map_or((0.0, 0.0), |f| (f[0], f[1])),
            1 => {
                let s = next();
                (s, s / self.aspect())
            }
            _ => (next(), next()),
        };
        let (cx, cy) = if self.o.fix_principal_point {
            (0.0, 0.0)
        } else {
            (next(), next())
        };
        let mut k = [0.0; 6];
        for (j, kj) in k.iter_mut().enumerate() {
            if self.free_k(j) {
                *kj = next();
            }
        }
        let (p1, p2) = if self.o.zero_tangential {
            (0.0, 0.0)
        } else {
            (next(), next())
        };
        ParamStdDev {
            fx,
            fy,
            cx,
            cy,
            k1: k[0],
            k2: k[1],
            p1,
            p2,
            k3: k[2],
            k4: k[3],
            k5: k[4],
            k6: k[5],
        }
    }
}

#[inline]
pub(crate) fn project(
    k: &[f64; 4],
    d: &LensDistortion,
    pose: &RigidTransform,
    x: [f64; 3],
) -> [f64; 2] {
    let p = pose.apply(x);
    // Behind the camera: a large but finite residual keeps the optimiser away.
    let z = if p[2] > 1e-9 { p[2] } else { 1e-9 };
    let (xd, yd) = d.distort(p[0] / z, p[1] / z);
    [k[0] * xd + k[2], k[1] * yd + k[3]]
}

pub(crate) fn pose_params(t: &RigidTransform, out: &mut Vec<f64>) {
    out.extend(rodrigues_log(t.rotation()));
    out.extend(*t.translation());
}

pub(crate) fn pose_from(p: &[f64]) -> RigidTransform {
    RigidTransform::from_rodrigues([p[0], p[1], p[2]], [p[3], p[4], p[5]])
}

/// Checks views and fits their homographies.
fn homographies(board: &BoardSpec, views: &[Vec<[f64; 2]>]) -> Result<Vec<Matrix3<f64>>> {
    if views.len() < MIN_VIEWS {
        return Err(CalibError::TooFewViews {
            found: views.len(),
            needed: MIN_VIEWS,
        });
    }
    let obj = board.object_points();
    let mut hs = Vec::with_capacity(views.len());
    for (i, v) in views.iter().enumerate() {
        if v.len() != obj.len() {
            return Err(invalid(
                "view points",
                format!(
                    "view {i} has {} points, the board has {}",
                    v.len(),
                    obj.len()
                ),
            ));
        }
        if v.iter().flatten().any(|c| !c.is_finite()) {
            return Err(invalid(
                "view points",
                format!("view {i} has non-finite points"),
            ));
        }
        hs.push(homography(&obj, v).ok_or_else(|| CalibError::Degenerate {
            reason: format!("view {i}: the board points do not span a plane"),
        })?);
    }
    Ok(hs)
}

fn focal_degenerate() -> CalibError {
    CalibError::Degenerate {
        reason: "the views do not determine the focal length: the boards are (nearly) parallel to each other or \
                 to the image; capture the board tilted 20-45° about different axes"
            .into(),
    }
}

/// Checks views and finds the starting camera (the guess, else Zhang's closed form) and board poses.
pub(crate) fn initialise(
    board: &BoardSpec,
    views: &[Vec<[f64; 2]>],
    width: usize,
    height: usize,
    spec: &IntrinsicsSpec,
) -> Result<(Intrinsics, LensDistortion, Vec<RigidTransform>)> {
    let o = &spec.o;
    let hs = homographies(board, views)?;
    let obj = board.object_points();
    let (k, d, poses) = if let Some(g) = &spec.guess {
        let k = g.intrinsics;
        if (k.width, k.height) != (width, height) {
            return Err(invalid(
                "intrinsic guess",
                format!(
                    "the guess is for {}x{} images, these are {width}x{height}",
                    k.width, k.height
                ),
            ));
        }
        let kk = [k.fx, k.fy, k.cx, k.cy];
        let mut poses = Vec::with_capacity(views.len());
        for (i, v) in views.iter().enumerate() {
            poses.push(pose_in(&kk, &g.distortion, &obj, v).ok_or_else(|| {
                CalibError::Degenerate {
                    reason: format!(
                        "view {i}: no board pose fits its corners in the guessed camera"
                    ),
                }
            })?);
        }
        (k, g.distortion, poses)
    } else {
        let (k, poses) = closed_form(&hs, width, height, o)?;
        (k, LensDistortion::default(), poses)
    };
    // Parallel boards leave the focal length unconstrained whatever the closed form returned.
    let normal = |p: &RigidTransform| [p.rotation()[0][2], p.rotation()[1][2], p.rotation()[2][2]];
    let mut max_angle: f64 = 0.0;
    for a in &poses {
        for b in &poses {
            let (na, nb) = (normal(a), normal(b));
            let c = (na[0] * nb[0] + na[1] * nb[1] + na[2] * nb[2]).clamp(-1.0, 1.0);
            max_angle = max_angle.max(c.acos().to_degrees());
        }
    }
    if max_angle < 5.0 {
        return Err(CalibError::Degenerate {
            reason: format!(
                "all {} boards are parallel (normals within {max_angle:.1}°): capture the board tilted 20-45° \
                 about different axes",
                poses.len()
            ),
        });
    }
    Ok((k, d, poses))
}

/// Zhang's closed form (the principal point at the image centre where it is fixed or Zhang's lies outside the
/// image) and the board poses of its homographies.
fn closed_form(
    hs: &[Matrix3<f64>],
    width: usize,
    height: usize,
    o: &IntrinsicsOptions,
) -> Result<(Intrinsics, Vec<RigidTransform>)> {
    let (cx0, cy0) = ((width as f64 - 1.0) / 2.0, (height as f64 - 1.0) / 2.0);
    let s = width.max(height) as f64;
    let zhang = if o.fix_principal_point {
        None
    } else {
        zhang_closed_form(hs, s, cx0, cy0)
    };
    let (mut fx, mut fy, cx, cy) = match zhang {
        Some(k) if k[2] > 0.0 && k[2] < width as f64 && k[3] > 0.0 && k[3] < height as f64 => {
            (k[0], k[1], k[2], k[3])
        }
        _ => {
            let (fx, fy) =
                focal_with_centre(hs, cx0, cy0, o.fix_aspect_ratio).ok_or_else(focal_degenerate)?;
            (fx, fy, cx0, cy0)
        }
    };
    if o.fix_aspect_ratio {
        let f = (fx * fy).sqrt();
        fx = f;
        fy = f;
    }
    let (cx, cy) = if o.fix_principal_point {
        (cx0, cy0)
    } else {
        (cx, cy)
    };
    let k = Intrinsics::new(width, height, fx, fy, cx, cy).map_err(|_| focal_degenerate())?;
    let km = Matrix3::new(fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0);
    let mut poses = Vec::with_capacity(hs.len());
    for (i, h) in hs.iter().enumerate() {
        poses.push(
            pose_from_homography(h, &km).ok_or_else(|| CalibError::Degenerate {
                reason: format!("view {i}: no board pose fits its homography"),
            })?,
        );
    }
    Ok((k, poses))
}

/// A starting camera from board views as OpenCV's `initCameraMatrix2D` finds it: the principal point at the image
/// centre and the focal lengths from the vanishing points of each board's axes and diagonals (two orthogonality
/// constraints per view, each direction normalised, least squares in `1/fx²`, `1/fy²`). With `aspect_ratio`
/// (`fx / fy`), the two are then rescaled to it keeping `fx + fy`. Use it as a [`CameraGuess`] to reproduce
/// OpenCV's `stereo_calib` sample.
pub fn initial_intrinsics(
    board: &BoardSpec,
    views: &[Vec<[f64; 2]>],
    width: usize,
    height: usize,
    aspect_ratio: Option<f64>,
) -> Result<Intrinsics> {
    if let Some(a) = aspect_ratio {
        if !a.is_finite() || a <= 0.0 {
            return Err(invalid(
                "aspect ratio",
                format!("must be finite and > 0, got {a}"),
            ));
        }
    }
    let obj = board.object_points();
    let hs: Vec<Matrix3<f64>> = homographies(board, views)?
        .iter()
        .zip(views)
        .map(|(h, v)| refine_homography(h, &obj, v))
        .collect();
    let (cx, cy) = ((width as f64 - 1.0) / 2.0, (height as f64 - 1.0) / 2.0);
    let (mut m11, mut m12, mut m22, mut r1, mut r2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for h in &hs {
        let col = |j: usize| {
            [
                h[(0, j)] - h[(2, j)] * cx,
                h[(1, j)] - h[(2, j)] * cy,
                h[(2, j)],
            ]
        };
        let (hx, vy) = (col(0), col(1));
        let unit = |v: [f64; 3]| {
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-300);
            [v[0] / n, v[1] / n, v[2] / n]
        };
        let d1 = unit([0, 1, 2].map(|i| (hx[i] + vy[i]) / 2.0));
        let d2 = unit([0, 1, 2].map(|i| (hx[i] - vy[i]) / 2.0));
        let (hx, vy) = (unit(hx), unit(vy));
        for (a, b) in [(hx, vy), (d1, d2)] {
            // a·K⁻ᵀK⁻¹·b = 0 with the centre removed: a0 b0 / fx² + a1 b1 / fy² + a2 b2 = 0.
            let (p, q, r) = (a[0] * b[0], a[1] * b[1], -a[2] * b[2]);
            m11 += p * p;
            m12 += p * q;
            m22 += q * q;
            r1 += p * r;
            r2 += q * r;
        }
    }
    let det = m11 * m22 - m12 * m12;
    if det.is_nan() || det.abs() <= 1e-12 * (m11 * m22).abs().max(1e-300) {
        return Err(focal_degenerate());
    }
    let (ia, ib) = ((m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det);
    let (mut fx, mut fy) = (1.0 / ia.abs().sqrt(), 1.0 / ib.abs().sqrt());
    if let Some(a) = aspect_ratio {
        let t = (fx + fy) / (a + 1.0);
        (fx, fy) = (a * t, t);
    }
    Intrinsics::new(width, height, fx, fy, cx, cy).map_err(|_| focal_degenerate())
}

/// The homography minimising the image-space reprojection error, from the DLT's (as OpenCV's findHomography
/// refines its least-squares estimate).
fn refine_homography(h: &Matrix3<f64>, obj: &[[f64; 3]], img: &[[f64; 2]]) -> Matrix3<f64> {
    let p0: Vec<f64> = (0..8).map(|i| h[(i / 3, i % 3)]).collect();
    let to_h = |p: &[f64]| Matrix3::new(p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], 1.0);
    let res = lm::minimise(
        |p: &[f64], _: Option<usize>, out: &mut [f64]| {
            let m = to_h(p);
            for (j, (x, uv)) in obj.iter().zip(img).enumerate() {
                let w = m[(2, 0)] * x[0] + m[(2, 1)] * x[1] + m[(2, 2)];
                let w = if w.abs() > 1e-12 { w } else { 1e-12 };
                out[2 * j] = (m[(0, 0)] * x[0] + m[(0, 1)] * x[1] + m[(0, 2)]) / w - uv[0];
                out[2 * j + 1] = (m[(1, 0)] * x[0] + m[(1, 1)] * x[1] + m[(1, 2)]) / w - uv[1];
            }
        },
        p0,
        2 * obj.len(),
        30,
        None,
    );
    to_h(&res.params)
}

/// Zhang's closed form from homographies, in coordinates scaled by `s` about the image centre; `[fx, fy, cx, cy]`.
fn zhang_closed_form(hs: &[Matrix3<f64>], s: f64, c0x: f64, c0y: f64) -> Option<[f64; 4]> {
    let t = Matrix3::new(
        1.0 / s,
        0.0,
        -c0x / s,
        0.0,
        1.0 / s,
        -c0y / s,
        0.0,
        0.0,
        1.0,
    );
    let mut a = DMatrix::<f64>::zeros(2 * hs.len(), 6);
    for (k, h) in hs.iter().enumerate() {
        let h = t * h;
        let v = |i: usize, j: usize| {
            [
                h[(0, i)] * h[(0, j)],
                h[(0, i)] * h[(1, j)] + h[(1, i)] * h[(0, j)],
                h[(1, i)] * h[(1, j)],
                h[(2, i)] * h[(0, j)] + h[(0, i)] * h[(2, j)],
                h[(2, i)] * h[(1, j)] + h[(1, i)] * h[(2, j)],
                h[(2, i)] * h[(2, j)],
            ]
        };
        let (v12, v11, v22) = (v(0, 1), v(0, 0), v(1, 1));
        for c in 0..6 {
            a[(2 * k, c)] = v12[c];
            a[(2 * k + 1, c)] = v11[c] - v22[c];
        }
    }
    let b = smallest_right_singular(&a)?;
    let (b11, b12, b22, b13, b23, b33) = (b[0], b[1], b[2], b[3], b[4], b[5]);
    let den = b11 * b22 - b12 * b12;
    if den.abs() < 1e-300 || b11.abs() < 1e-300 {
        return None;
    }
    let v0 = (b12 * b13 - b11 * b23) / den;
    let lambda = b33 - (b13 * b13 + v0 * (b12 * b13 - b11 * b23)) / b11;
    let alpha2 = lambda / b11;
    let beta2 = lambda * b11 / den;
    if !(alpha2 > 0.0 && beta2 > 0.0) {
        return None;
    }
    let (alpha, beta) = (alpha2.sqrt(), beta2.sqrt());
    let gamma = -b12 * alpha * alpha * beta / lambda;
    let u0 = gamma * v0 / beta - b13 * alpha * alpha / lambda;
    let k = [alpha * s, beta * s, u0 * s + c0x, v0 * s + c0y];
    k.iter().all(|v| v.is_finite()).then_some(k)
}

/// Focal lengths with the principal point at the image centre (two constraints per view, linear in 1/f²).
fn focal_with_centre(hs: &[Matrix3<f64>], cx: f64, cy: f64, same: bool) -> Option<(f64, f64)> {
    let t = Matrix3::new(1.0, 0.0, -cx, 0.0, 1.0, -cy, 0.0, 0.0, 1.0);
    let (mut m11, mut m12, mut m22, mut r1, mut r2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for h in hs {
        let h = t * h;
        let rows = [
            (
                h[(0, 0)] * h[(0, 1)],
                h[(1, 0)] * h[(1, 1)],
                -h[(2, 0)] * h[(2, 1)],
            ),
            (
                h[(0, 0)].powi(2) - h[(0, 1)].powi(2),
                h[(1, 0)].powi(2) - h[(1, 1)].powi(2),
                -(h[(2, 0)].powi(2) - h[(2, 1)].powi(2)),
            ),
        ];
        for (a, b, r) in rows {
            // Each row normalised so views weigh alike.
            let n = (a * a + b * b).sqrt().max(1e-300);
            let (a, b, r) = (a / n, b / n, r / n);
            m11 += a * a;
            m12 += a * b;
            m22 += b * b;
            r1 += a * r;
            r2 += b * r;
        }
    }
    let (ia, ib) = if same {
        let x = (r1 + r2) / (m11 + 2.0 * m12 + m22);
        (x, x)
    } else {
        let det = m11 * m22 - m12 * m12;
        if det.abs() < 1e-12 * (m11 * m22).abs().max(1e-300) {
            return None;
        }
        ((m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det)
    };
    (ia > 0.0 && ib > 0.0).then(|| (1.0 / ia.sqrt(), 1.0 / ib.sqrt()))
}

/// Calibrates one camera from board detections (`views[i]` in [`BoardSpec::object_points`] order) in images of
/// `width x height`.
///
/// ```
/// use sunlit_calib::{calibrate_intrinsics, BoardSpec, IntrinsicsOptions, IntrinsicsSpec};
/// use sunlit_camera::{CameraModel, Distortion, Intrinsics, RigidTransform};
/// let board = BoardSpec::chessboard(9, 6, 0.025).unwrap();
/// let cam = CameraModel::new(Intrinsics::new(640, 480, 520.0, 520.0, 320.0, 240.0).unwrap(), Distortion::default());
/// let views: Vec<Vec<[f64; 2]>> = [[0.3, 0.0, 0.0], [0.0, 0.35, 0.0], [-0.25, -0.2, 0.1], [0.1, -0.3, 0.0]]
///     .iter()
///     .map(|&r| {
///         let pose = RigidTransform::from_rodrigues(r, [-0.1, -0.06, 0.45]);
///         board.object_points().iter().map(|&p| cam.project(pose.apply(p)).unwrap()).collect()
///     })
///     .collect();
/// let spec = IntrinsicsSpec::new(IntrinsicsOptions::default()).unwrap();
/// let calib = calibrate_intrinsics(&board, &views, 640, 480, &spec).unwrap();
/// assert!((calib.camera.intrinsics.fx - 520.0).abs() < 1e-3);
/// assert!(calib.rms_px < 1e-4);
/// ```
pub fn calibrate_intrinsics(
    board: &BoardSpec,
    views: &[Vec<[f64; 2]>],
    width: usize,
    height: usize,
    spec: &IntrinsicsSpec,
) -> Result<IntrinsicsCalibration> {
    let o = spec.o;
    let (k0, d0, poses0) = initialise(board, views, width, height, spec)?;
    let lay = CamLayout::new(o, &k0, &d0);
    let nk = lay.len();
    let mut p0 = Vec::with_capacity(nk + 6 * views.len());
    lay.pack(&lay.k0, &d0, &mut p0);
    for pose in &poses0 {
        pose_params(pose, &mut p0);
    }
    let obj = board.object_points();
    let n = obj.len();
    let m = 2 * n * views.len();
    let residuals = |p: &[f64], only: Option<usize>, out: &mut [f64]| {
        let (k, d) = lay.unpack(&p[..nk], None);
        for (v, pts) in views.iter().enumerate() {
            if only.is_some_and(|o| o != v) {
                continue;
            }
            let pose = pose_from(&p[nk + 6 * v..nk + 6 * v + 6]);
            for (j, (x, uv)) in obj.iter().zip(pts).enumerate() {
                let q = project(&k, &d, &pose, *x);
                out[2 * (v * n + j)] = q[0] - uv[0];
                out[2 * (v * n + j) + 1] = q[1] - uv[1];
            }
        }
    };
    let blocks = lm::Blocks {
        ranges: (0..views.len())
            .map(|v| (2 * n * v, 2 * n * (v + 1)))
            .collect(),
        of_param: (0..p0.len())
            .map(|j| (j >= nk).then(|| (j - nk) / 6))
            .collect(),
    };
    let res = lm::minimise(residuals, p0, m, o.max_iterations, Some(&blocks));
    let (k, d) = lay.unpack(&res.params[..nk], None);
    let dof = m.saturating_sub(res.params.len()).max(1) as f64;
    let sigma2 = res.cost / dof;
    let std_dev = res
        .jtj_inv
        .as_ref()
        .map(|inv| lay.std_dev(&(inv * sigma2), 0, None))
        .unwrap_or_default();
    let poses: Vec<RigidTransform> = (0..views.len())
        .map(|v| pose_from(&res.params[nk + 6 * v..nk + 6 * v + 6]))
        .collect();
    calibration(
        k,
        d,
        (width, height),
        std_dev,
        &poses,
        &obj,
        views,
        o.outlier_factor,
        res.iterations,
    )
}

/// Assembles a result: validates the camera, fits Sunlit's polynomial where the lens is rational, scores views.
#[allow(clippy::too_many_arguments)]
pub(crate) fn calibration(
    k: [f64; 4],
    d: LensDistortion,
    size: (usize, usize),
    std_dev: ParamStdDev,
    poses: &[RigidTransform],
    obj: &[[f64; 3]],
    views: &[Vec<[f64; 2]>],
    outlier_factor: f64,
    iterations: usize,
) -> Result<IntrinsicsCalibration> {
    let intr = Intrinsics::new(size.0, size.1, k[0], k[1], k[2], k[3]).map_err(|e| {
        CalibError::Diverged {
            reason: format!("{e}; check the board size and that every image shows the same board"),
        }
    })?;
    if d.k.iter().chain([&d.p1, &d.p2]).any(|v| !v.is_finite()) {
        return Err(CalibError::Diverged {
            reason: "non-finite distortion coefficient".into(),
        });
    }
    let (poly, polynomial_fit_px) = d.to_polynomial(&intr);
    let views_fit = fit_views(&k, &d, poses, obj, views, outlier_factor);
    let n = obj.len();
    let total: f64 = views_fit
        .iter()
        .map(|v| v.rms_px * v.rms_px * n as f64)
        .sum();
    Ok(IntrinsicsCalibration {
        camera: CameraModel::new(intr, poly),
        distortion: d,
        polynomial_fit_px,
        std_dev,
        views: views_fit,
        rms_px: (total / (n * views.len()).max(1) as f64).sqrt(),
        iterations,
    })
}

pub(crate) fn fit_views(
    k: &[f64; 4],
    d: &LensDistortion,
    poses: &[RigidTransform],
    obj: &[[f64; 3]],
    views: &[Vec<[f64; 2]>],
    outlier_factor: f64,
) -> Vec<ViewFit> {
    let mut fits: Vec<ViewFit> = poses
        .iter()
        .zip(views)
        .map(|(pose, pts)| {
            let reprojected: Vec<[f64; 2]> = obj.iter().map(|x| project(k, d, pose, *x)).collect();
            let errs: Vec<f64> = reprojected
                .iter()
                .zip(pts)
                .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
                .collect();
            let rms = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len().max(1) as f64).sqrt();
            ViewFit {
                camera_from_board: *pose,
                rms_px: rms,
                max_px: errs.iter().copied().fold(0.0, f64::max),
                outlier: false,
                reprojected,
            }
        })
        .collect();
    let mut rms: Vec<f64> = fits.iter().map(|f| f.rms_px).collect();
    rms.sort_by(f64::total_cmp);
    let median = rms.get(rms.len() / 2).copied().unwrap_or(0.0);
    for f in &mut fits {
        f.outlier = f.rms_px > outlier_factor * median;
    }
    fits
}

/// Board pose (`camera_from_board`) from one view: a homography on undistorted points, then Levenberg–Marquardt
/// on the reprojection error.
pub(crate) fn pose_in(
    k: &[f64; 4],
    d: &LensDistortion,
    obj: &[[f64; 3]],
    corners: &[[f64; 2]],
) -> Option<RigidTransform> {
    let norm: Vec<[f64; 2]> = corners
        .iter()
        .map(|c| {
            let (xd, yd) = ((c[0] - k[2]) / k[0], (c[1] - k[3]) / k[1]);
            let (x, y) = d.undistort(xd, yd).unwrap_or((xd, yd));
            [x, y]
        })
        .collect();
    let h = homography(obj, &norm)?;
    let pose0 = pose_from_homography(&h, &Matrix3::identity())?;
    let mut p0 = Vec::with_capacity(6);
    pose_params(&pose0, &mut p0);
    let res = lm::minimise(
        |p: &[f64], _: Option<usize>, out: &mut [f64]| {
            let pose = pose_from(p);
            for (j, (x, uv)) in obj.iter().zip(corners).enumerate() {
                let q = project(k, d, &pose, *x);
                out[2 * j] = q[0] - uv[0];
                out[2 * j + 1] = q[1] - uv[1];
            }
        },
        p0,
        2 * obj.len(),
        50,
        None,
    );
    Some(pose_from(&res.params))
}

/// The pose of the board in a calibrated camera (`camera_from_board`) from one view's corners: a homography on
/// undistorted points, then Levenberg–Marquardt on the reprojection error.
pub fn board_pose(
    camera: &CameraModel,
    board: &BoardSpec,
    corners: &[[f64; 2]],
) -> Result<RigidTransform> {
    let obj = board.object_points();
    if corners.len() != obj.len() {
        return Err(invalid(
            "view points",
            format!("{} points, the board has {}", corners.len(), obj.len()),
        ));
    }
    let i = camera.intrinsics;
    let d = LensDistortion::from_polynomial(&camera.distortion);
    pose_in(&[i.fx, i.fy, i.cx, i.cy], &d, &obj, corners).ok_or_else(|| CalibError::Degenerate {
        reason: "no board pose fits the corners (do the points span a plane?)".into(),
    })
}
