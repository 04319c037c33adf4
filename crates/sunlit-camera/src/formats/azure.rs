//! Azure Kinect factory `calibration.json` (as read from the device by the Azure Kinect SDK / pyk4a).
//!
//! What the file holds and how it becomes pixels (the Azure Kinect SDK's behaviour, checked against the sample frame):
//! - `ModelParameters` are `[cx, cy, fx, fy, k1, k2, k3, k4, k5, k6, codx, cody, p2, p1]` — note **p2 before p1**; in
//!   OpenCV's tangential convention once swapped back. `cx, fx` are normalised by the width and `cy, fy` by the height
//!   of the mode's *binned calibration resolution*, with the pixel-corner origin.
//! - A mode is (binned resolution, crop offset, output size): pixels = normalised x binned resolution − crop offset,
//!   then −0.5 to move to OpenCV's pixel-centre origin. NFOV unbinned depth is the 1024x1024 sensor cropped at
//!   (192, 180) to 640x576; 720p colour is the 4096x3072 sensor binned to 1280x960 and cropped at (0, 120).
//! - The distortion is OpenCV's rational model: radial `(1 + k1 r² + k2 r⁴ + k3 r⁶) / (1 + k4 r² + k5 r⁴ + k6 r⁶)`.
//!   Sunlit's [`Distortion`] holds k1, k2, p1, p2, k3 only, so [`parse_azure_kinect`] replaces the rational radial
//!   factor by the polynomial closest to it in the worst pixel over the whole image (minimax fit; p1, p2
//!   unchanged). [`AzureCamera::mode`] keeps the exact rational parameters and reports the fit's worst pixel error
//!   ([`ModeCamera::fit_max_error_px`]): on the sample file 0.71 px for NFOV unbinned depth (at the image corners,
//!   which lie outside the NFOV hexagon that has depth) and 0.81 px for 720p colour. A plain least-squares fit
//!   would leave 6.2 px at the depth corners.
//! - `Rt` of each camera maps points of the depth camera (the reference, `Rt` = identity) into that camera;
//!   rotation row-major, translation in **metres** in the JSON (the SDK multiplies it by 1000 for its mm API).
//!   So `color_from_depth = Rt_color ∘ Rt_depth⁻¹`.
//!
//! ```no_run
//! # let json = "";
//! use sunlit_camera::formats::azure::parse_azure_kinect;
//! let rig = parse_azure_kinect(json, (1280, 720), (640, 576)).unwrap();
//! assert_eq!(rig.depth.width(), 640);
//! ```

use serde_json::Value;

use crate::error::{invalid, missing};
use crate::{
    CameraError, CameraModel, Distortion, Intrinsics, Mat3, Result, RgbdCalibration, RigidTransform,
};

const ROLE: &str = "calibration.json";

/// One camera of the file, as stored (normalised intrinsics, rational distortion).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AzureCamera {
    /// Principal point x, normalised by the calibration resolution's width (pixel-corner origin; see the module docs).
    pub cx: f64,
    /// Principal point y, normalised by the calibration resolution's height.
    pub cy: f64,
    /// Focal length x, normalised by the calibration resolution's width.
    pub fx: f64,
    /// Focal length y, normalised by the calibration resolution's height.
    pub fy: f64,
    /// Radial `k1..k6` of the rational model.
    pub k: [f64; 6],
    /// Tangential coefficient `p1` in OpenCV's meaning (already swapped from the file's `p2, p1` order).
    pub p1: f64,
    /// Tangential coefficient `p2` in OpenCV's meaning.
    pub p2: f64,
    /// The radius (normalised image plane) up to which the model is valid; 0 = not given.
    pub metric_radius: f64,
    /// Maps depth-camera points into this camera (metres).
    pub this_from_depth: RigidTransform,
    /// Full sensor width in pixels (`SensorWidth`: 4096 for the colour camera, 1024 for depth).
    pub sensor_width: usize,
    /// Full sensor height in pixels (`SensorHeight`).
    pub sensor_height: usize,
}

/// Both cameras of an Azure Kinect, as stored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AzureKinectCalibration {
    /// The depth (ToF) camera, the reference of both `this_from_depth`.
    pub depth: AzureCamera,
    /// The colour camera.
    pub color: AzureCamera,
}

/// A camera at one sensor mode: the Sunlit model (polynomial fit of the radial factor) and the fit's quality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeCamera {
    /// Intrinsics in pixels at this mode's output size (pixel-centre origin), with the polynomial distortion fit.
    pub model: CameraModel,
    /// The exact rational radial coefficients `k1..k6` at this mode (intrinsics as in `model`).
    pub rational_k: [f64; 6],
    /// The largest distance, in pixels, between the rational model and `model` over a grid covering the image.
    pub fit_max_error_px: f64,
}

/// A sensor mode: (binned calibration resolution, crop offset, output size).
struct Mode {
    binned: (usize, usize),
    crop: (usize, usize),
    size: (usize, usize),
}

const DEPTH_MODES: [Mode; 4] = [
    Mode {
        binned: (512, 512),
        crop: (96, 90),
        size: (320, 288),
    }, // NFOV 2x2 binned
    Mode {
        binned: (1024, 1024),
        crop: (192, 180),
        size: (640, 576),
    }, // NFOV unbinned
    Mode {
        binned: (512, 512),
        crop: (0, 0),
        size: (512, 512),
    }, // WFOV 2x2 binned
    Mode {
        binned: (1024, 1024),
        crop: (0, 0),
        size: (1024, 1024),
    }, // WFOV unbinned, passive IR
];

const COLOR_MODES: [Mode; 6] = [
    Mode {
        binned: (1280, 960),
        crop: (0, 120),
        size: (1280, 720),
    },
    Mode {
        binned: (1920, 1440),
        crop: (0, 180),
        size: (1920, 1080),
    },
    Mode {
        binned: (2560, 1920),
        crop: (0, 240),
        size: (2560, 1440),
    },
    Mode {
        binned: (2048, 1536),
        crop: (0, 0),
        size: (2048, 1536),
    },
    Mode {
        binned: (3840, 2880),
        crop: (0, 360),
        size: (3840, 2160),
    },
    Mode {
        binned: (4096, 3072),
        crop: (0, 0),
        size: (4096, 3072),
    },
];

/// `calibration.json` → both cameras at the modes whose image sizes are `color_size` and `depth_size`
/// (`(width, height)`), with `color_from_depth` from the file's extrinsics. Unknown sizes are an error.
pub fn parse_azure_kinect(
    json: &str,
    color_size: (usize, usize),
    depth_size: (usize, usize),
) -> Result<RgbdCalibration> {
    let raw = parse_azure_kinect_raw(json)?;
    let color = raw.color.at_mode(color_size, &COLOR_MODES, "colour")?;
    let depth = raw.depth.at_mode(depth_size, &DEPTH_MODES, "depth")?;
    let color_from_depth = raw
        .color
        .this_from_depth
        .then(&raw.depth.this_from_depth.inverse());
    let rig = RgbdCalibration {
        color: color.model,
        depth: depth.model,
        color_from_depth,
        depth_shift_mm: 0.0,
    };
    rig.validate().map_err(|e| e.in_role(ROLE))?;
    Ok(rig)
}

/// `calibration.json` as stored, for callers that want the exact rational model or other modes.
pub fn parse_azure_kinect_raw(json: &str) -> Result<AzureKinectCalibration> {
    let v: Value = serde_json::from_str(json).map_err(|e| CameraError::Parse {
        format: ROLE,
        line: e.line(),
        reason: e.to_string(),
    })?;
    let cams = v
        .get("CalibrationInformation")
        .ok_or_else(|| missing("calibration.json: CalibrationInformation"))?
        .get("Cameras")
        .and_then(Value::as_array)
        .ok_or_else(|| missing("calibration.json: CalibrationInformation.Cameras"))?;
    let find = |purpose: &str| -> Result<AzureCamera> {
        let field = format!("CalibrationInformation.Cameras[Purpose={purpose}]");
        let (i, cam) = cams
            .iter()
            .enumerate()
            .find(|(_, c)| c.get("Purpose").and_then(Value::as_str) == Some(purpose))
            .ok_or_else(|| missing(format!("{ROLE}: {field}")))?;
        camera(cam, &format!("CalibrationInformation.Cameras[{i}]")).map_err(|e| e.in_role(ROLE))
    };
    Ok(AzureKinectCalibration {
        depth: find("CALIBRATION_CameraPurposeDepth")?,
        color: find("CALIBRATION_CameraPurposePhotoVideo")?,
    })
}

fn num(v: &Value, field: &str) -> Result<f64> {
    let x = v
        .as_f64()
        .ok_or_else(|| invalid(field, format!("expected a number, found {v}")))?;
    if !x.is_finite() {
        return Err(invalid(field, "not finite"));
    }
    Ok(x)
}

fn nums(obj: &Value, key: &str, n: usize, path: &str) -> Result<Vec<f64>> {
    let field = format!("{path}.{key}");
    let a = obj.get(key).ok_or_else(|| missing(&field))?;
    let a = a
        .as_array()
        .ok_or_else(|| invalid(&field, "expected an array"))?;
    if a.len() != n {
        return Err(invalid(&field, format!("{} values, expected {n}", a.len())));
    }
    a.iter()
        .enumerate()
        .map(|(i, v)| num(v, &format!("{field}[{i}]")))
        .collect()
}

fn camera(cam: &Value, path: &str) -> Result<AzureCamera> {
    let ip = format!("{path}.Intrinsics");
    let intr = cam.get("Intrinsics").ok_or_else(|| missing(&ip))?;
    let model = intr
        .get("ModelType")
        .and_then(Value::as_str)
        .ok_or_else(|| missing(format!("{ip}.ModelType")))?;
    // The SDK's Rational6KT (early internal devices only) distorts about a centre (codx, cody) with its own
    // tangential terms: reading it as Brown–Conrady would be silently wrong.
    if model != "CALIBRATION_LensDistortionModelBrownConrady" {
        return Err(invalid(
            format!("{ip}.ModelType"),
            format!(
                "unsupported lens model `{model}` (only CALIBRATION_LensDistortionModelBrownConrady, what production devices report)"
            ),
        ));
    }
    let p = nums(intr, "ModelParameters", 14, &ip)?;
    let field = format!("{ip}.ModelParameters");
    if p[10] != 0.0 || p[11] != 0.0 {
        return Err(invalid(
            &field,
            format!(
                "centre of distortion (codx, cody) = ({}, {}) is not supported (must be 0)",
                p[10], p[11]
            ),
        ));
    }
    for (name, v) in [("cx", p[0]), ("cy", p[1]), ("fx", p[2]), ("fy", p[3])] {
        if !(0.0..=4.0).contains(&v) || ((name == "fx" || name == "fy") && v == 0.0) {
            return Err(invalid(
                format!("{field} ({name})"),
                format!("normalised value {v} is out of range"),
            ));
        }
    }
    let size = |key: &str| -> Result<usize> {
        let f = format!("{path}.{key}");
        cam.get(key)
            .and_then(Value::as_u64)
            .filter(|&s| s > 0 && s < 1 << 16)
            .map(|s| s as usize)
            .ok_or_else(|| invalid(&f, "expected a positive integer"))
    };
    let rtp = format!("{path}.Rt");
    let rt = cam.get("Rt").ok_or_else(|| missing(&rtp))?;
    let r = nums(rt, "Rotation", 9, &rtp)?;
    let t = nums(rt, "Translation", 3, &rtp)?;
    if t.iter().any(|v| v.abs() > 1.0) {
        return Err(invalid(
            format!("{rtp}.Translation"),
            format!("{t:?} is over 1 m: the file stores metres"),
        ));
    }
    let rot: Mat3 = [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]];
    let this_from_depth = RigidTransform::new(rot, [t[0], t[1], t[2]], &format!("{rtp}.Rotation"))?;
    let metric_radius = match cam.get("MetricRadius") {
        Some(v) => num(v, &format!("{path}.MetricRadius"))?,
        None => 0.0,
    };
    Ok(AzureCamera {
        cx: p[0],
        cy: p[1],
        fx: p[2],
        fy: p[3],
        k: [p[4], p[5], p[6], p[7], p[8], p[9]],
        p1: p[13],
        p2: p[12],
        metric_radius,
        this_from_depth,
        sensor_width: size("SensorWidth")?,
        sensor_height: size("SensorHeight")?,
    })
}

impl AzureCamera {
    /// This camera at the mode of output size `size`; `what` ("colour"/"depth") names it in errors.
    fn at_mode(&self, size: (usize, usize), modes: &[Mode], what: &str) -> Result<ModeCamera> {
        let mode = modes.iter().find(|m| m.size == size).ok_or_else(|| {
            let known: Vec<String> = modes
                .iter()
                .map(|m| format!("{}x{}", m.size.0, m.size.1))
                .collect();
            invalid(
                format!("{ROLE}: {what} image size"),
                format!(
                    "{}x{} is not an Azure Kinect {what} mode (known: {})",
                    size.0,
                    size.1,
                    known.join(", ")
                ),
            )
        })?;
        let (bw, bh) = (mode.binned.0 as f64, mode.binned.1 as f64);
        let k = Intrinsics::new(
            size.0,
            size.1,
            self.fx * bw,
            self.fy * bh,
            self.cx * bw - mode.crop.0 as f64 - 0.5,
            self.cy * bh - mode.crop.1 as f64 - 0.5,
        )
        .map_err(|e| e.under(&format!("{what} intrinsics")).in_role(ROLE))?;
        let (distortion, fit_max_error_px) = fit_polynomial(&k, &self.k, self.p1, self.p2);
        Ok(ModeCamera {
            model: CameraModel::new(k, distortion),
            rational_k: self.k,
            fit_max_error_px,
        })
    }

    /// The camera at the sensor mode of `size` (any known depth or colour mode of this camera's sensor).
    pub fn mode(&self, size: (usize, usize)) -> Result<ModeCamera> {
        if self.sensor_width == 4096 {
            self.at_mode(size, &COLOR_MODES, "colour")
        } else {
            self.at_mode(size, &DEPTH_MODES, "depth")
        }
    }
}

/// Rational radial factor at `r2`.
fn rational(k: &[f64; 6], r2: f64) -> f64 {
    let num = 1.0 + r2 * (k[0] + r2 * (k[1] + r2 * k[2]));
    let den = 1.0 + r2 * (k[3] + r2 * (k[4] + r2 * k[5]));
    num / den
}

fn distort_rational(k: &[f64; 6], p1: f64, p2: f64, x: f64, y: f64) -> (f64, f64) {
    let r2 = x * x + y * y;
    let f = rational(k, r2);
    (
        x * f + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
        y * f + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
    )
}

/// Inverts the rational model by Newton steps with a numeric Jacobian (the fixed-point iteration diverges for
/// strongly rational lenses near the corners).
fn undistort_rational(k: &[f64; 6], p1: f64, p2: f64, xd: f64, yd: f64) -> Option<(f64, f64)> {
    let (mut x, mut y) = (xd, yd);
    for _ in 0..100 {
        let (fx, fy) = distort_rational(k, p1, p2, x, y);
        let (ex, ey) = (fx - xd, fy - yd);
        if ex.abs() < 1e-13 && ey.abs() < 1e-13 {
            return Some((x, y));
        }
        let h = 1e-7;
        let (ax, ay) = distort_rational(k, p1, p2, x + h, y);
        let (bx, by) = distort_rational(k, p1, p2, x, y + h);
        let (j00, j10, j01, j11) = ((ax - fx) / h, (ay - fy) / h, (bx - fx) / h, (by - fy) / h);
        let det = j00 * j11 - j01 * j10;
        if !det.is_finite() || det.abs() < 1e-12 {
            return None;
        }
        x -= (j11 * ex - j01 * ey) / det;
        y -= (-j10 * ex + j00 * ey) / det;
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
    }
    None
}

/// Undistorted normalised points under an `nx x ny` grid of pixels spanning the image (edges included).
fn grid(k: &Intrinsics, rk: &[f64; 6], p1: f64, p2: f64, nx: usize, ny: usize) -> Vec<(f64, f64)> {
    let mut pts = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let u = i as f64 * (k.width as f64 - 1.0) / (nx - 1) as f64;
            let v = j as f64 * (k.height as f64 - 1.0) / (ny - 1) as f64;
            if let Some(p) = undistort_rational(rk, p1, p2, (u - k.cx) / k.fx, (v - k.cy) / k.fy) {
                pts.push(p);
            }
        }
    }
    pts
}

/// Pixel distance between the rational model and `d` at undistorted point `(x, y)`.
fn pixel_error(k: &Intrinsics, rk: &[f64; 6], d: &Distortion, (x, y): (f64, f64)) -> f64 {
    let (ax, ay) = distort_rational(rk, d.p1, d.p2, x, y);
    let (bx, by) = d.distort(x, y);
    (k.fx * (ax - bx)).hypot(k.fy * (ay - by))
}

/// The polynomial `1 + k1 r² + k2 r⁴ + k3 r⁶` closest to the rational radial factor in the worst pixel over the
/// image (minimax by Lawson's iteratively reweighted least squares; plain least squares leaves 6 px at the NFOV
/// corners). Returns the distortion and its worst pixel error on a finer grid than the fit's.
pub(crate) fn fit_polynomial(k: &Intrinsics, rk: &[f64; 6], p1: f64, p2: f64) -> (Distortion, f64) {
    if rk[3..].iter().all(|&v| v == 0.0) {
        return (
            Distortion {
                k1: rk[0],
                k2: rk[1],
                p1,
                p2,
                k3: rk[2],
            },
            0.0,
        );
    }
    let pts = grid(k, rk, p1, p2, 64, 48);
    // Residual in pixels = sqrt(w) * (polynomial - rational) for the radial part.
    let rows: Vec<([f64; 3], f64, f64)> = pts
        .iter()
        .map(|&(x, y)| {
            let r2 = x * x + y * y;
            (
                [r2, r2 * r2, r2 * r2 * r2],
                rational(rk, r2) - 1.0,
                (k.fx * k.fx * x * x + k.fy * k.fy * y * y).sqrt(),
            )
        })
        .collect();
    let mut lawson = vec![1.0f64; rows.len()];
    let mut best = ([rk[0], rk[1], rk[2]], f64::INFINITY);
    for _ in 0..60 {
        let mut ata = [[0.0f64; 3]; 3];
        let mut atb = [0.0f64; 3];
        for ((a, b, s), l) in rows.iter().zip(&lawson) {
            let w = s * s * l;
            for i in 0..3 {
                atb[i] += w * a[i] * b;
                for j in 0..3 {
                    ata[i][j] += w * a[i] * a[j];
                }
            }
        }
        let Some(c) = solve3(&ata, &atb) else { break };
        let errs: Vec<f64> = rows
            .iter()
            .map(|(a, b, s)| s * (a[0] * c[0] + a[1] * c[1] + a[2] * c[2] - b).abs())
            .collect();
        let emax = errs.iter().copied().fold(0.0, f64::max);
        if emax < best.1 {
            best = (c, emax);
        }
        if emax == 0.0 {
            break;
        }
        // Damped Lawson update: weight grows where the error is large.
        for (l, e) in lawson.iter_mut().zip(&errs) {
            *l *= (e / emax).sqrt() + 1e-9;
        }
        let lmax = lawson.iter().copied().fold(0.0, f64::max);
        lawson.iter_mut().for_each(|l| *l /= lmax);
    }
    let c = best.0;
    let d = Distortion {
        k1: c[0],
        k2: c[1],
        p1,
        p2,
        k3: c[2],
    };
    let max_err = grid(k, rk, p1, p2, 128, 96)
        .into_iter()
        .map(|p| pixel_error(k, rk, &d, p))
        .fold(0.0, f64::max);
    (d, max_err)
}

/// Solves a 3x3 system by Cramer's rule; `None` if singular.
fn solve3(a: &Mat3, b: &[f64; 3]) -> Option<[f64; 3]> {
    let det = crate::transform::det3(a);
    if !det.is_finite() || det.abs() < 1e-300 {
        return None;
    }
    let mut x = [0.0; 3];
    for (c, xc) in x.iter_mut().enumerate() {
        let mut m = *a;
        for r in 0..3 {
            m[r][c] = b[r];
        }
        *xc = crate::transform::det3(&m) / det;
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
#[allow(clippy::excessive_precision)] // values copied from real files
mod tests {
    use super::*;

    #[test]
    fn rational_inverse_and_fit() {
        let k = [0.33, -2.49, 1.45, 0.21, -2.30, 1.38];
        let (x, y) = undistort_rational(&k, 1e-4, -1e-4, 0.5, -0.3).unwrap();
        let (a, b) = distort_rational(&k, 1e-4, -1e-4, x, y);
        assert!((a - 0.5).abs() < 1e-12 && (b + 0.3).abs() < 1e-12);
        // A polynomial model is reproduced exactly.
        let intr = Intrinsics::new(640, 480, 500.0, 500.0, 320.0, 240.0).unwrap();
        let (d, err) = fit_polynomial(&intr, &[0.1, -0.2, 0.05, 0.0, 0.0, 0.0], 0.0, 0.0);
        assert_eq!((d.k1, d.k2, d.k3, err), (0.1, -0.2, 0.05, 0.0));
    }

    #[test]
    fn bad_json_names_the_field() {
        let e = parse_azure_kinect_raw("{").unwrap_err();
        assert!(
            matches!(
                e,
                CameraError::Parse {
                    format: "calibration.json",
                    ..
                }
            ),
            "{e}"
        );
        let e =
            parse_azure_kinect_raw("{\"CalibrationInformation\": {\"Cameras\": []}}").unwrap_err();
        assert!(e.to_string().contains("calibration.json: CalibrationInformation.Cameras[Purpose=CALIBRATION_CameraPurposeDepth]"), "{e}");
    }
}
