use crate::error::invalid;
use crate::{CameraError, Result, RigidTransform, Vec3};

/// Pinhole intrinsics for an image of `width x height` pixels.
///
/// Convention (OpenCV's): pixel centres at integer coordinates, `u = fx * x/z + cx`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub width: usize,
    pub height: usize,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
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
    pub k1: f64,
    pub k2: f64,
    pub p1: f64,
    pub p2: f64,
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
    pub fn coeffs(&self) -> [f64; 5] {
        [self.k1, self.k2, self.p1, self.p2, self.k3]
    }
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

    /// Inverts [`Distortion::distort`] by fixed-point iteration (as OpenCV's `undistortPoints`, but iterated until the
    /// residual is below 1e-12 or 50 steps).
    pub fn undistort(&self, xd: f64, yd: f64) -> (f64, f64) {
        if self.is_zero() {
            return (xd, yd);
        }
        let (mut x, mut y) = (xd, yd);
        for _ in 0..50 {
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
            let dx = 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x);
            let dy = self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y;
            let nx = (xd - dx) / radial;
            let ny = (yd - dy) / radial;
            let done = (nx - x).abs() < 1e-12 && (ny - y).abs() < 1e-12;
            x = nx;
            y = ny;
            if done {
                break;
            }
        }
        (x, y)
    }
}

/// A camera: intrinsics plus lens distortion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraModel {
    pub intrinsics: Intrinsics,
    pub distortion: Distortion,
}

impl CameraModel {
    pub fn new(intrinsics: Intrinsics, distortion: Distortion) -> Self {
        Self {
            intrinsics,
            distortion,
        }
    }

    pub fn width(&self) -> usize {
        self.intrinsics.width
    }
    pub fn height(&self) -> usize {
        self.intrinsics.height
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
    pub color: CameraModel,
    /// The ToF camera (depth and IR share its grid).
    pub depth: CameraModel,
    /// Maps points in the depth camera's frame into the colour camera's frame (metres).
    pub color_from_depth: RigidTransform,
    /// Added to every raw depth value before use (iai_kinect2's `depthShift`, millimetres).
    pub depth_shift_mm: f64,
}
