//! Depth offset: the ToF depth measured on a board plane against the depth its pose implies.
use sunlit_camera::{CameraModel, RigidTransform};
use sunlit_core::{DepthMm, Image};

use crate::board::BoardSpec;
use crate::error::invalid;
use crate::{CalibError, Result};

/// Depth error (expected − measured) of the board pixels at one distance range.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DepthErrorBin {
    /// Start of the range (expected depth), metres.
    pub from_m: f64,
    /// End of the range (exclusive), metres.
    pub to_m: f64,
    /// Board pixels in the range.
    pub count: usize,
    /// Mean of expected − measured, mm (before applying the shift).
    pub mean_error_mm: f64,
    /// Standard deviation of expected − measured, mm.
    pub std_mm: f64,
}

/// Result of [`depth_offset`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DepthOffsetReport {
    /// Add to raw depth (iai_kinect2's `depthShift`), mm: the median of expected − measured over all board pixels.
    pub depth_shift_mm: f64,
    /// Board pixels with a measurement, over all views.
    pub samples: usize,
    /// RMS of expected − measured before and after adding the shift, mm.
    pub rms_before_mm: f64,
    /// See `rms_before_mm`.
    pub rms_after_mm: f64,
    /// Error against distance, in bins of the requested width.
    pub bins: Vec<DepthErrorBin>,
    /// Per view: (board pixels used, mean error mm).
    pub per_view: Vec<(usize, f64)>,
}

/// Estimates the depth shift from board poses in the depth camera (`depth_from_board`, e.g. from IR detections)
/// and the depth images taken at those poses. Only pixels whose ray hits the board inside its outer inner corners
/// count; pixels with no measurement (0) are skipped.
pub fn depth_offset(
    depth_camera: &CameraModel,
    board: &BoardSpec,
    views: &[(RigidTransform, &Image<DepthMm>)],
    bin_m: f64,
) -> Result<DepthOffsetReport> {
    if !bin_m.is_finite() || bin_m <= 0.0 {
        return Err(invalid(
            "distance bin",
            format!("must be finite and > 0 m, got {bin_m}"),
        ));
    }
    if views.is_empty() {
        return Err(CalibError::TooFewViews {
            found: 0,
            needed: 1,
        });
    }
    let (w, h) = (depth_camera.width(), depth_camera.height());
    let rays: Vec<(f64, f64)> = (0..w * h)
        .map(|i| depth_camera.ray((i % w) as f64, (i / w) as f64))
        .collect();
    let ext = board
        .object_points()
        .iter()
        .fold([0f64; 2], |m, p| [m[0].max(p[0]), m[1].max(p[1])]);
    let mut all: Vec<(f64, f64)> = Vec::new(); // (expected m, error mm)
    let mut per_view = Vec::with_capacity(views.len());
    for (vi, (pose, depth)) in views.iter().enumerate() {
        if depth.width() != w || depth.height() != h {
            return Err(invalid(
                "depth image",
                format!(
                    "view {vi} is {}x{}, the depth camera is {w}x{h}",
                    depth.width(),
                    depth.height()
                ),
            ));
        }
        let board_from_cam = pose.inverse();
        let r = board_from_cam.rotation();
        let o = *board_from_cam.translation();
        let (mut n, mut sum) = (0usize, 0.0);
        for (i, &(x, y)) in rays.iter().enumerate() {
            let d = depth.as_slice()[i];
            if d == 0 {
                continue;
            }
            let dir = [
                r[0][0] * x + r[0][1] * y + r[0][2],
                r[1][0] * x + r[1][1] * y + r[1][2],
                r[2][0] * x + r[2][1] * y + r[2][2],
            ];
            let z = -o[2] / dir[2];
            if !(z.is_finite() && z > 0.0) {
                continue;
            }
            let (bx, by) = (o[0] + z * dir[0], o[1] + z * dir[1]);
            if bx < 0.0 || by < 0.0 || bx > ext[0] || by > ext[1] {
                continue;
            }
            let e = z * 1000.0 - d as f64;
            all.push((z, e));
            n += 1;
            sum += e;
        }
        per_view.push((n, if n > 0 { sum / n as f64 } else { 0.0 }));
    }
    if all.is_empty() {
        return Err(CalibError::BoardNotFound {
            reason: "no depth measurements on the board in any view; check that the depth images match the IR images"
                .into(),
        });
    }
    let mut errs: Vec<f64> = all.iter().map(|a| a.1).collect();
    errs.sort_by(f64::total_cmp);
    let shift = errs[errs.len() / 2];
    let rms =
        |s: f64| (all.iter().map(|a| (a.1 - s).powi(2)).sum::<f64>() / all.len() as f64).sqrt();
    let zmax = all.iter().map(|a| a.0).fold(0.0, f64::max);
    let nb = (zmax / bin_m).floor() as usize + 1;
    let mut acc = vec![(0usize, 0.0f64, 0.0f64); nb.min(10_000)];
    for &(z, e) in &all {
        let b = ((z / bin_m) as usize).min(acc.len() - 1);
        acc[b].0 += 1;
        acc[b].1 += e;
        acc[b].2 += e * e;
    }
    let bins = acc
        .iter()
        .enumerate()
        .filter(|(_, a)| a.0 > 0)
        .map(|(i, &(n, s, s2))| {
            let mean = s / n as f64;
            DepthErrorBin {
                from_m: i as f64 * bin_m,
                to_m: (i + 1) as f64 * bin_m,
                count: n,
                mean_error_mm: mean,
                std_mm: (s2 / n as f64 - mean * mean).max(0.0).sqrt(),
            }
        })
        .collect();
    Ok(DepthOffsetReport {
        depth_shift_mm: shift,
        samples: all.len(),
        rms_before_mm: rms(0.0),
        rms_after_mm: rms(shift),
        bins,
        per_view,
    })
}
