use crate::error::invalid;
use crate::{CameraError, Result, RigidTransform, Vec3};

/// Pinhole intrinsics for an image of `width x height` pixels.
///
/// Convention (OpenCV's): pixel centres at integer coordinates, `u = fx * x/z + cx`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Image width, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub height: usize,
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels (pixel-centre origin).
    pub cx: f64,
    /// Principal point y, pixels (pixel-centre origin).
    pub cy: f64,
}

impl Intrinsics {
    /// Validates: positive size, finite positive focal lengths, finite principal point.
    pub fn new(width: usize, height: usize, fx: f64, fy: f64, cx: f64, cy: f64) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(invalid(
                "image size",
                format!("{width}x{height} has no pixels"),
            ));
        }
        for (name, v) in [("fx", fx), ("fy", fy)] {
            if !v.is_finite() || v <= 0.0 {
                return Err(invalid(
                    name,
                    format!("focal length must be finite and > 0, got {v}"),
                ));
            }
        }
        for (name, v) in [("cx", cx), ("cy", cy)] {
            if !v.is_finite() {
                return Err(invalid(
                    name,
                    format!("principal point must be finite, got {v}"),
                ));
            }
        }
        Ok(Self {
            width,
            height,
            fx,
            fy,
            cx,
            cy,
        })
    }

    /// The same camera at another resolution (e.g. 1920x1080 → 960x540), scaling focal lengths and principal point
    /// with pixel-centre-at-integer convention.
    pub fn scaled_to(&self, width: usize, height: usize) -> Result<Self> {
        let sx = width as f64 / self.width as f64;
        let sy = height as f64 / self.height as f64;
        Self::new(
            width,
            height,
            self.fx * sx,
            self.fy * sy,
            (self.cx + 0.5) * sx - 0.5,
            (self.cy + 0.5) * sy - 0.5,
        )
    }

    /// Fails unless an image of `width x height` matches this camera.
    pub fn check_image_size(&self, what: &str, width: usize, height: usize) -> Result<()> {
        if width != self.width || height != self.height {
            return Err(CameraError::ImageSize {
                what: what.to_string(),
                expected_width: self.width,
                expected_height: self.height,
                actual_width: width,
                actual_height: height,
            });
        }
        Ok(())
    }
}

/// Brown–Conrady distortion in OpenCV's order `(k1, k2, p1, p2, k3)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Distortion {
    /// Radial coefficient of `r²`.
    pub k1: f64,
    /// Radial coefficient of `r⁴`.
    pub k2: f64,
    /// First tangential coefficient.
    pub p1: f64,
    /// Second tangential coefficient.
    pub p2: f64,
    /// Radial coefficient of `r⁶`.
    pub k3: f64,
}

impl Distortion {
    /// From OpenCV's coefficient vector (4, 5 or more entries; entries past k3 must be zero).
    pub fn from_coeffs(c: &[f64], field: &str) -> Result<Self> {
        if c.iter().any(|v| !v.is_finite()) {
            return Err(invalid(field, "non-finite distortion coefficient"));
        }
        match c.len() {
            0 => Ok(Self::default()),
            4 | 5 => Ok(Self { k1: c[0], k2: c[1], p1: c[2], p2: c[3], k3: c.get(4).copied().unwrap_or(0.0) }),
            n if n > 5 && c[5..].iter().all(|&v| v == 0.0) => Ok(Self::from_coeffs(&c[..5], field)?),
            n => Err(invalid(field, format!("{n} coefficients; Sunlit supports k1, k2, p1, p2, k3 (rational/thin-prism terms must be 0)"))),
        }
    }
    /// The polynomial distortion closest to OpenCV's rational model (radial `k1..k6`, tangential `p1, p2`) in the
    /// worst pixel over the image of `k`, with that worst pixel error (0 and exact when k4..k6 are 0). The same fit
    /// [`crate::formats::azure`] applies to the Azure Kinect's rational lenses.
    pub fn nearest_to_rational(k: &Intrinsics, radial: &[f64; 6], p1: f64, p2: f64) -> (Self, f64) {
        crate::formats::azure::fit_polynomial(k, radial, p1, p2)
    }
    /// `[k1, k2, p1, p2, k3]`, OpenCV's order.
    pub fn coeffs(&self) -> [f64; 5] {
        [self.k1, self.k2, self.p1, self.p2, self.k3]
    }
    /// True when every coefficient is exactly 0 (an ideal pinhole lens).
    pub fn is_zero(&self) -> bool {
        self.coeffs().iter().all(|&v| v == 0.0)
    }

    /// Distorts normalised coordinates `(x, y) = (X/Z, Y/Z)`.
    #[inline]
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        let xd = x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y;
        (xd, yd)
    }

    /// Inverts [`Distortion::distort`]: damped Newton steps (analytic Jacobian) until the residual is below 1e-12.
    /// OpenCV's fixed-point iteration stalls for strong lenses (a Kinect v2 IR lens, k3 = 0.75) outside the image,
    /// where undistortion maps of a larger target sample; Newton converges there in a few steps.
    pub fn undistort(&self, xd: f64, yd: f64) -> (f64, f64) {
        if self.is_zero() {
            return (xd, yd);
        }
        let (x, y, _) = newton_2d(
            (xd, yd),
            |x, y| self.distort(x, y),
            |x, y| self.jacobian(x, y),
            50,
            1e-24,
        );
        (x, y)
    }

    /// `d(xd, yd) / d(x, y)` of [`Distortion::distort`].
    #[inline]
    fn jacobian(&self, x: f64, y: f64) -> [[f64; 2]; 2] {
        let s = x * x + y * y;
        let r = 1.0 + s * (self.k1 + s * (self.k2 + s * self.k3));
        let dr = self.k1 + s * (2.0 * self.k2 + 3.0 * s * self.k3);
        let cross = 2.0 * x * y * dr + 2.0 * self.p1 * x + 2.0 * self.p2 * y;
        [
            [
                r + 2.0 * x * x * dr + 2.0 * self.p1 * y + 6.0 * self.p2 * x,
                cross,
            ],
            [
                cross,
                r + 2.0 * y * y * dr + 6.0 * self.p1 * y + 2.0 * self.p2 * x,
            ],
        ]
    }
}

/// A camera: intrinsics plus lens distortion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraModel {
    /// Pinhole intrinsics and image size.
    pub intrinsics: Intrinsics,
    /// Lens distortion.
    pub distortion: Distortion,
}

impl CameraModel {
    /// The camera of these intrinsics and distortion (each already validated by its own constructor).
    pub fn new(intrinsics: Intrinsics, distortion: Distortion) -> Self {
        Self {
            intrinsics,
            distortion,
        }
    }

    /// Image width, pixels.
    pub fn width(&self) -> usize {
        self.intrinsics.width
    }
    /// Image height, pixels.
    pub fn height(&self) -> usize {
        self.intrinsics.height
    }

    /// Fails with [`CameraError::ImageSize`] unless `image` has this camera's size; `what` names it.
    pub fn check_image<P: sunlit_core::Pixel>(
        &self,
        what: &str,
        image: &sunlit_core::Image<P>,
    ) -> Result<()> {
        self.intrinsics
            .check_image_size(what, image.width(), image.height())
    }

    /// Pixel of a point in the camera frame (metres, +z forward); `None` behind the camera.
    /// The pixel may lie outside the image.
    #[inline]
    pub fn project(&self, p: Vec3) -> Option<[f64; 2]> {
        // `!(z > 0)` also rejects NaN.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(p[2] > 0.0) {
            return None;
        }
        let (x, y) = self.distortion.distort(p[0] / p[2], p[1] / p[2]);
        let k = &self.intrinsics;
        Some([k.fx * x + k.cx, k.fy * y + k.cy])
    }

    /// Normalised, undistorted ray `(x, y)` (with z = 1) through pixel `(u, v)`.
    #[inline]
    pub fn ray(&self, u: f64, v: f64) -> (f64, f64) {
        let k = &self.intrinsics;
        self.distortion
            .undistort((u - k.cx) / k.fx, (v - k.cy) / k.fy)
    }

    /// The point at depth `z` (along the optical axis) seen at pixel `(u, v)`.
    pub fn unproject(&self, u: f64, v: f64, z: f64) -> Vec3 {
        let (x, y) = self.ray(u, v);
        [x * z, y * z, z]
    }
}

/// A ToF + RGB rig: both cameras, the pose of the depth camera in the colour camera, and the depth shift.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RgbdCalibration {
    /// The colour camera.
    pub color: CameraModel,
    /// The ToF camera (depth and IR share its grid).
    pub depth: CameraModel,
    /// Maps points in the depth camera's frame into the colour camera's frame (metres).
    pub color_from_depth: RigidTransform,
    /// Added to every raw depth value before use (iai_kinect2's `depthShift`, millimetres).
    pub depth_shift_mm: f64,
}

/// What a real camera can be: the bounds [`CameraModel::check_plausible`] and [`RgbdCalibration::validate`]
/// apply to parsed calibrations. Finite but absurd values (a focal length of 1e308 or 1e-308, a principal point
/// a million pixels away, cameras 100 m apart) otherwise run to "0 pixels with depth" without a word.
pub mod plausible {
    /// Focal length per pixel of the larger image side: 0.05 is a 169° field of view, 1000 is 0.06°.
    pub const FOCAL_PER_SIDE: (f64, f64) = (0.05, 1000.0);
    /// The principal point may lie at most this share of the image outside it (a cropped or shifted sensor).
    pub const PRINCIPAL_OUTSIDE: f64 = 0.5;
    /// Largest |k1|, |k2|, |k3| (strong real lenses stay below 10).
    pub const MAX_RADIAL: f64 = 1000.0;
    /// Largest |p1|, |p2|.
    pub const MAX_TANGENTIAL: f64 = 1.0;
    /// Largest distance between the two cameras of a rig, metres.
    pub const MAX_BASELINE_M: f64 = 10.0;
    /// Largest |depth shift|, millimetres.
    pub const MAX_DEPTH_SHIFT_MM: f64 = 1000.0;
}

impl CameraModel {
    /// Fails unless the intrinsics and distortion could belong to a real camera ([`plausible`]); the error
    /// names the field (`fx`, `cx`, `k1`, ...).
    pub fn check_plausible(&self) -> Result<()> {
        let k = &self.intrinsics;
        Intrinsics::new(k.width, k.height, k.fx, k.fy, k.cx, k.cy)?;
        let side = k.width.max(k.height) as f64;
        let (lo, hi) = plausible::FOCAL_PER_SIDE;
        for (name, f) in [("fx", k.fx), ("fy", k.fy)] {
            if !(lo * side..=hi * side).contains(&f) {
                return Err(invalid(
                    name,
                    format!(
                        "focal length {} px is not between {} and {} px for a {}x{} image",
                        num(f),
                        num(lo * side),
                        num(hi * side),
                        k.width,
                        k.height
                    ),
                ));
            }
        }
        let m = plausible::PRINCIPAL_OUTSIDE;
        for (name, c, n) in [("cx", k.cx, k.width as f64), ("cy", k.cy, k.height as f64)] {
            if !(-m * n..=(1.0 + m) * n).contains(&c) {
                return Err(invalid(
                    name,
                    format!(
                        "principal point {} lies far outside the {}x{} image: the calibration is for another image size (use images of that size or scale the calibration explicitly)",
                        num(c), k.width, k.height
                    ),
                ));
            }
        }
        let d = &self.distortion;
        for (name, v, max) in [
            ("k1", d.k1, plausible::MAX_RADIAL),
            ("k2", d.k2, plausible::MAX_RADIAL),
            ("k3", d.k3, plausible::MAX_RADIAL),
            ("p1", d.p1, plausible::MAX_TANGENTIAL),
            ("p2", d.p2, plausible::MAX_TANGENTIAL),
        ] {
            if !v.is_finite() || v.abs() > max {
                return Err(invalid(
                    name,
                    format!("distortion coefficient {} is beyond ±{max}", num(v)),
                ));
            }
        }
        Ok(())
    }
}

impl RgbdCalibration {
    /// Checks every field: the constructors' rules (its fields are public, so they may not have gone through
    /// them) and [`plausible`] values. Fields are named `color.fx`, `color_from_depth.translation`,
    /// `depth_shift_mm`, ...
    pub fn validate(&self) -> Result<()> {
        for (name, cam) in [("color", &self.color), ("depth", &self.depth)] {
            cam.check_plausible().map_err(|e| match e {
                CameraError::InvalidParameter { field, reason } => CameraError::InvalidParameter {
                    field: format!("{name}.{field}"),
                    reason,
                },
                other => other,
            })?;
        }
        let t = &self.color_from_depth;
        RigidTransform::new(*t.rotation(), *t.translation(), "color_from_depth")?;
        check_baseline(t.translation(), "color_from_depth.translation")?;
        check_depth_shift(self.depth_shift_mm, "depth_shift_mm")
    }
}

/// Fails unless `t` (metres) is within [`plausible::MAX_BASELINE_M`].
pub(crate) fn check_baseline(t: &[f64; 3], field: &str) -> Result<()> {
    let n = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
    if !n.is_finite() || n > plausible::MAX_BASELINE_M {
        return Err(invalid(
            field,
            format!(
                "[{}, {}, {}] puts the cameras {} m apart (more than {} m: not metres?)",
                num(t[0]),
                num(t[1]),
                num(t[2]),
                num(n),
                plausible::MAX_BASELINE_M
            ),
        ));
    }
    Ok(())
}

/// Fails unless `v` (mm) is finite and within [`plausible::MAX_DEPTH_SHIFT_MM`].
pub(crate) fn check_depth_shift(v: f64, field: &str) -> Result<()> {
    if !v.is_finite() || v.abs() > plausible::MAX_DEPTH_SHIFT_MM {
        return Err(invalid(
            field,
            format!(
                "must be finite and within ±{} mm, got {}",
                plausible::MAX_DEPTH_SHIFT_MM,
                num(v)
            ),
        ));
    }
    Ok(())
}

/// A number for messages: plain when moderate, in exponent form when huge or tiny (1e308 is not 309 digits).
pub(crate) fn num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e7).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Solves `f(x, y) = target` by damped Newton steps from `target` (each step halved until the residual shrinks,
/// which keeps it from jumping to another branch of a strong lens), for at most `iterations` steps or until the
/// squared residual is at most `tol_sq`. Returns the point and its squared residual (check it: a singular or
/// non-finite Jacobian, or no step that helps, stops early).
pub fn newton_2d(
    target: (f64, f64),
    f: impl Fn(f64, f64) -> (f64, f64),
    jacobian: impl Fn(f64, f64) -> [[f64; 2]; 2],
    iterations: usize,
    tol_sq: f64,
) -> (f64, f64, f64) {
    let residual = |x: f64, y: f64| {
        let (a, b) = f(x, y);
        (a - target.0, b - target.1)
    };
    let (mut x, mut y) = target;
    let (mut ex, mut ey) = residual(x, y);
    for _ in 0..iterations {
        let err = ex * ex + ey * ey;
        if err.is_nan() || err <= tol_sq {
            break;
        }
        let [[a, b], [c, d]] = jacobian(x, y);
        let det = a * d - b * c;
        if !det.is_finite() || det == 0.0 {
            break;
        }
        let dx = (d * ex - b * ey) / det;
        let dy = (-c * ex + a * ey) / det;
        let mut step = 1.0;
        let mut moved = false;
        for _ in 0..30 {
            let (nx, ny) = (x - step * dx, y - step * dy);
            let (nex, ney) = residual(nx, ny);
            if nex * nex + ney * ney < err {
                (x, y, ex, ey, moved) = (nx, ny, nex, ney, true);
                break;
            }
            step *= 0.5;
        }
        if !moved {
            break;
        }
    }
    (x, y, ex * ex + ey * ey)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Real lenses: Kinect v2 IR and colour (iai_kinect2 sensor 001530565347, 004429261047's strong IR) and a
    /// wide-angle one like the Azure Kinect depth fit.
    fn cameras() -> Vec<CameraModel> {
        let cam = |w, h, fx, fy, cx, cy, d: [f64; 5]| {
            CameraModel::new(
                Intrinsics::new(w, h, fx, fy, cx, cy).unwrap(),
                Distortion::from_coeffs(&d, "d").unwrap(),
            )
        };
        vec![
            cam(
                512,
                424,
                364.967317,
                365.517374,
                257.188112,
                210.766338,
                [0.131306, -0.565426, -8.05206e-4, 8.97959e-4, 0.745149],
            ),
            cam(
                1920,
                1080,
                1066.450706,
                1065.640205,
                947.653465,
                539.703007,
                [0.0773558, -0.1446208, 2.16418e-3, -5.87846e-5, 0.0659287],
            ),
            cam(
                640,
                576,
                504.6,
                504.7,
                332.8,
                324.3,
                [-0.31516, 0.108653, 2.0558e-5, -7.2104e-5, -0.017837],
            ),
        ]
    }

    #[test]
    fn bad_intrinsics_are_errors() {
        assert!(Intrinsics::new(512, 424, 0.0, 365.0, 256.0, 212.0).is_err());
        assert!(Intrinsics::new(512, 424, 365.0, f64::NAN, 256.0, 212.0).is_err());
        assert!(Intrinsics::new(512, 424, 365.0, 365.0, f64::INFINITY, 212.0).is_err());
        assert!(Intrinsics::new(0, 424, 365.0, 365.0, 256.0, 212.0).is_err());
        assert!(Distortion::from_coeffs(&[0.1, 0.0, 0.0, 0.0, 0.0, 0.2, 0.0, 0.0], "D").is_err());
        assert!(Distortion::from_coeffs(&[0.1, f64::NAN, 0.0, 0.0], "D").is_err());
        let cam = cameras()[0];
        let e = cam
            .check_image(
                "ir",
                &sunlit_core::Image::<sunlit_core::Ir16>::new(640, 480),
            )
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("ir: image is 640x480 but the calibration is for 512x424"),
            "{e}"
        );
        assert!(cam
            .check_image(
                "ir",
                &sunlit_core::Image::<sunlit_core::Ir16>::new(512, 424)
            )
            .is_ok());
        assert_eq!(cam.project([0.0, 0.0, -1.0]), None);
        assert_eq!(cam.project([0.0, 0.0, f64::NAN]), None);
    }

    proptest! {
        #[test]
        fn unproject_then_project_returns_the_pixel(which in 0usize..3, fu in 0.0..1.0f64, fv in 0.0..1.0f64, z in 0.3..10.0f64) {
            let cam = cameras()[which];
            let (u, v) = (fu * (cam.width() - 1) as f64, fv * (cam.height() - 1) as f64);
            let p = cam.unproject(u, v, z);
            prop_assert!((p[2] - z).abs() < 1e-12);
            let q = cam.project(p).unwrap();
            prop_assert!((q[0] - u).abs() < 1e-6 && (q[1] - v).abs() < 1e-6, "({u}, {v}) -> {q:?}");
        }

        #[test]
        fn distort_and_undistort_are_inverse_over_the_image(which in 0usize..3, fu in 0.0..1.0f64, fv in 0.0..1.0f64) {
            let cam = cameras()[which];
            let k = cam.intrinsics;
            let (xd, yd) = ((fu * (k.width - 1) as f64 - k.cx) / k.fx, (fv * (k.height - 1) as f64 - k.cy) / k.fy);
            let (x, y) = cam.distortion.undistort(xd, yd);
            let (a, b) = cam.distortion.distort(x, y);
            prop_assert!((a - xd).abs() < 1e-9 && (b - yd).abs() < 1e-9, "{which}: ({xd}, {yd}) -> ({x}, {y}) -> ({a}, {b})");
            let (x2, y2) = cam.distortion.undistort(a, b);
            prop_assert!((x2 - x).abs() < 1e-9 && (y2 - y).abs() < 1e-9);
        }
    }
}
