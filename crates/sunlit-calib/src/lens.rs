//! The distortion a calibration fits: OpenCV's polynomial (k1, k2, k3) or rational (k1..k6) radial model plus
//! tangential p1, p2.
use sunlit_camera::{Distortion, Intrinsics};

use crate::error::invalid;
use crate::Result;

/// Which radial model a calibration fits (OpenCV's default or `CALIB_RATIONAL_MODEL`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum DistortionModel {
    /// `1 + k1 r² + k2 r⁴ + k3 r⁶` (OpenCV's default, Sunlit's [`Distortion`]).
    #[default]
    Polynomial,
    /// `(1 + k1 r² + k2 r⁴ + k3 r⁶) / (1 + k4 r² + k5 r⁴ + k6 r⁶)` (`CALIB_RATIONAL_MODEL`; wide or strongly
    /// distorting lenses, e.g. the Azure Kinect's).
    Rational,
}

/// Calibrated distortion coefficients: radial `k[0..6]` = k1..k6 (k4..k6 are 0 for the polynomial model) and
/// tangential p1, p2.
///
/// ```
/// use sunlit_calib::LensDistortion;
/// let d = LensDistortion { k: [-0.26, -0.01, 0.0, 0.0, 0.0, -0.2], p1: 0.0, p2: 0.0 };
/// assert_eq!(d.opencv_coeffs().len(), 8);
/// let (xd, yd) = d.distort(0.3, -0.2);
/// let (x, y) = d.undistort(xd, yd).unwrap();
/// assert!((x - 0.3).abs() < 1e-10 && (y + 0.2).abs() < 1e-10);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct LensDistortion {
    /// Radial k1..k6.
    pub k: [f64; 6],
    /// First tangential coefficient.
    pub p1: f64,
    /// Second tangential coefficient.
    pub p2: f64,
}

impl LensDistortion {
    /// Sunlit's 5-coefficient distortion as a lens (k4..k6 = 0).
    pub fn from_polynomial(d: &Distortion) -> Self {
        Self {
            k: [d.k1, d.k2, d.k3, 0.0, 0.0, 0.0],
            p1: d.p1,
            p2: d.p2,
        }
    }

    /// From OpenCV's coefficient vector `(k1, k2, p1, p2[, k3[, k4, k5, k6[, s1..s4[, τx, τy]]]])`: 4, 5, 8, 12 or
    /// 14 entries; thin-prism and tilt terms must be 0.
    pub fn from_opencv(c: &[f64]) -> Result<Self> {
        if !matches!(c.len(), 4 | 5 | 8 | 12 | 14) {
            return Err(invalid(
                "distortion coefficients",
                format!("{} entries; OpenCV uses 4, 5, 8, 12 or 14", c.len()),
            ));
        }
        if c.iter().any(|v| !v.is_finite()) {
            return Err(invalid("distortion coefficients", "non-finite entry"));
        }
        if c.len() > 8 && c[8..].iter().any(|&v| v != 0.0) {
            return Err(invalid(
                "distortion coefficients",
                "thin-prism / tilted-sensor terms (entries 9..14) are not supported; they must be 0",
            ));
        }
        let g = |i: usize| c.get(i).copied().unwrap_or(0.0);
        Ok(Self {
            k: [g(0), g(1), g(4), g(5), g(6), g(7)],
            p1: g(2),
            p2: g(3),
        })
    }

    /// OpenCV's order `(k1, k2, p1, p2, k3, k4, k5, k6)`.
    pub fn opencv_coeffs(&self) -> [f64; 8] {
        let k = &self.k;
        [k[0], k[1], self.p1, self.p2, k[2], k[3], k[4], k[5]]
    }

    /// k4 = k5 = k6 = 0: Sunlit's [`Distortion`] holds it exactly.
    pub fn is_polynomial(&self) -> bool {
        self.k[3..].iter().all(|&v| v == 0.0)
    }

    /// Distorts normalised coordinates `(x, y) = (X/Z, Y/Z)` (OpenCV's projectPoints model).
    #[inline]
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let k = &self.k;
        let r2 = x * x + y * y;
        let num = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[2]));
        let den = 1.0 + r2 * (k[3] + r2 * (k[4] + r2 * k[5]));
        let radial = num / den;
        let xd = x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y;
        (xd, yd)
    }

    /// Inverts [`LensDistortion::distort`] by damped Newton steps (numeric Jacobian); `None` when it does not
    /// converge (far outside the lens's valid field).
    pub fn undistort(&self, xd: f64, yd: f64) -> Option<(f64, f64)> {
        let d = |x: f64, y: f64| self.distort(x, y);
        let jacobian = |x: f64, y: f64| {
            let h = 1e-7;
            let (e0, a, b) = (d(x, y), d(x + h, y), d(x, y + h));
            [
                [(a.0 - e0.0) / h, (b.0 - e0.0) / h],
                [(a.1 - e0.1) / h, (b.1 - e0.1) / h],
            ]
        };
        let (x, y, err) = sunlit_camera::newton_2d((xd, yd), d, jacobian, 60, 1e-26);
        (err <= 1e-20).then_some((x, y))
    }

    /// Sunlit's 5-coefficient [`Distortion`]: exact for the polynomial model, else the polynomial closest to the
    /// rational radial factor in the worst pixel over the image of `k`. Returns it with that worst pixel error.
    pub fn to_polynomial(&self, k: &Intrinsics) -> (Distortion, f64) {
        Distortion::nearest_to_rational(k, &self.k, self.p1, self.p2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn opencv_vectors_round_trip_and_bad_ones_are_errors() {
        let c = [-0.26, -0.01, 1e-3, -2e-4, 0.02, 0.1, 0.01, -0.2];
        let d = LensDistortion::from_opencv(&c).unwrap();
        assert_eq!(d.opencv_coeffs(), c);
        assert!(!d.is_polynomial());
        let mut c14 = [0.0; 14];
        c14[..8].copy_from_slice(&c);
        assert_eq!(LensDistortion::from_opencv(&c14).unwrap(), d);
        c14[9] = 1e-3;
        assert!(LensDistortion::from_opencv(&c14).is_err());
        assert!(LensDistortion::from_opencv(&c[..6]).is_err());
        assert!(LensDistortion::from_opencv(&[0.1, f64::NAN, 0.0, 0.0]).is_err());
        let p = LensDistortion::from_opencv(&c[..5]).unwrap();
        assert!(p.is_polynomial());
        let k = Intrinsics::new(640, 480, 530.0, 530.0, 320.0, 240.0).unwrap();
        let (poly, err) = p.to_polynomial(&k);
        assert_eq!(
            (poly.coeffs(), err),
            ([-0.26, -0.01, 1e-3, -2e-4, 0.02], 0.0)
        );
    }

    proptest! {
        /// The polynomial model agrees with sunlit-camera's distortion, and undistort inverts distort.
        #[test]
        fn matches_camera_model_and_inverts(k1 in -0.4..0.4f64, k2 in -0.3..0.3f64, k6 in -0.5..0.5f64,
                                            p1 in -2e-3..2e-3f64, x in -0.55..0.55f64, y in -0.45..0.45f64) {
            let poly = Distortion { k1, k2, p1, p2: -p1 / 2.0, k3: 0.0 };
            let l = LensDistortion::from_polynomial(&poly);
            let (a, b) = l.distort(x, y);
            let (c, d) = poly.distort(x, y);
            prop_assert!((a - c).abs() < 1e-15 && (b - d).abs() < 1e-15);
            let r = LensDistortion { k: [k1, k2, 0.0, 0.0, 0.0, k6], ..l };
            let (xd, yd) = r.distort(x, y);
            let (ux, uy) = r.undistort(xd, yd).unwrap();
            prop_assert!((ux - x).abs() < 1e-9 && (uy - y).abs() < 1e-9, "({x}, {y}) -> ({ux}, {uy})");
        }
    }
}
