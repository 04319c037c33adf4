//! Two cameras seeing the same boards: both intrinsics, the relative pose and the board poses refined jointly.
use sunlit_camera::{Distortion, Intrinsics, RigidTransform};

use crate::board::BoardSpec;
use crate::intrinsics::{
    calibrate_intrinsics, fit_views, pose_from, pose_params, project, CamLayout,
    IntrinsicsCalibration, IntrinsicsSpec,
};
use crate::{lm, CalibError, Result};

/// Options of [`calibrate_stereo`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StereoSpec {
    /// Applied to each camera's own calibration and to the joint refinement.
    pub intrinsics: IntrinsicsSpec,
    /// Keep each camera's intrinsics from its own calibration and refine only the poses.
    pub fix_intrinsics: bool,
}

/// Result of [`calibrate_stereo`]. Camera "a" is the first list (e.g. IR / depth), "b" the second (colour).
#[derive(Debug, Clone, PartialEq)]
pub struct StereoCalibration {
    /// Camera a after the joint refinement (its `views` give the per-pair fit in a).
    pub a: IntrinsicsCalibration,
    pub b: IntrinsicsCalibration,
    /// Maps points in camera a's frame into camera b's (`color_from_depth` when a = depth, b = colour).
    pub b_from_a: RigidTransform,
    /// Standard deviations of `b_from_a`: Rodrigues vector (rad) then translation (m).
    pub b_from_a_std: [f64; 6],
    /// RMS reprojection error over both cameras' points, pixels.
    pub rms_px: f64,
}

impl StereoCalibration {
    /// Distance between the camera centres, metres.
    pub fn baseline_m(&self) -> f64 {
        let t = self.b_from_a.translation();
        (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt()
    }
}

/// Calibrates a camera pair from synchronised board detections: `views_a[i]` and `views_b[i]` see the same board
/// pose. Images are `size_a` and `size_b` (width, height).
pub fn calibrate_stereo(
    board: &BoardSpec,
    views_a: &[Vec<[f64; 2]>],
    views_b: &[Vec<[f64; 2]>],
    size_a: (usize, usize),
    size_b: (usize, usize),
    spec: &StereoSpec,
) -> Result<StereoCalibration> {
    if views_a.len() != views_b.len() {
        return Err(CalibError::Mismatch {
            what: "view pairs",
            left: views_a.len(),
            right: views_b.len(),
        });
    }
    let mono_a = calibrate_intrinsics(board, views_a, size_a.0, size_a.1, &spec.intrinsics)?;
    let mono_b = calibrate_intrinsics(board, views_b, size_b.0, size_b.1, &spec.intrinsics)?;
    // Initial relative pose: per-coordinate median over the pairs (robust to one bad pair).
    let rels: Vec<Vec<f64>> = mono_a
        .views
        .iter()
        .zip(&mono_b.views)
        .map(|(a, b)| {
            let rel = b.camera_from_board.then(&a.camera_from_board.inverse());
            let mut v = Vec::with_capacity(6);
            pose_params(&rel, &mut v);
            v
        })
        .collect();
    let rel0: Vec<f64> = (0..6)
        .map(|j| {
            let mut c: Vec<f64> = rels.iter().map(|r| r[j]).collect();
            c.sort_by(f64::total_cmp);
            c[c.len() / 2]
        })
        .collect();

    let o = *spec.intrinsics.options();
    let ka = mono_a.camera.intrinsics;
    let kb = mono_b.camera.intrinsics;
    let lay_a = CamLayout {
        o,
        cx0: ka.cx,
        cy0: ka.cy,
    };
    let lay_b = CamLayout {
        o,
        cx0: kb.cx,
        cy0: kb.cy,
    };
    let mut fixed_a = Vec::new();
    lay_a.pack(&ka, &mono_a.camera.distortion, &mut fixed_a);
    let mut fixed_b = Vec::new();
    lay_b.pack(&kb, &mono_b.camera.distortion, &mut fixed_b);
    let (na, nb) = if spec.fix_intrinsics {
        (0, 0)
    } else {
        (lay_a.len(), lay_b.len())
    };
    let mut p0 = Vec::new();
    if !spec.fix_intrinsics {
        p0.extend(&fixed_a);
        p0.extend(&fixed_b);
    }
    let off_rel = na + nb;
    p0.extend(&rel0);
    for v in &mono_a.views {
        pose_params(&v.camera_from_board, &mut p0);
    }
    let off_pose = off_rel + 6;
    let obj = board.object_points();
    let n = obj.len();
    let nv = views_a.len();
    let cams = |p: &[f64]| -> (([f64; 4], Distortion), ([f64; 4], Distortion)) {
        if spec.fix_intrinsics {
            (lay_a.unpack(&fixed_a), lay_b.unpack(&fixed_b))
        } else {
            (lay_a.unpack(&p[..na]), lay_b.unpack(&p[na..na + nb]))
        }
    };
    let residuals = |p: &[f64], only: Option<usize>, out: &mut [f64]| {
        let ((ka, da), (kb, db)) = cams(p);
        let rel = pose_from(&p[off_rel..off_rel + 6]);
        for v in 0..nv {
            if only.is_some_and(|o| o != v) {
                continue;
            }
            let pa = pose_from(&p[off_pose + 6 * v..off_pose + 6 * v + 6]);
            let pb = rel.then(&pa);
            for (j, x) in obj.iter().enumerate() {
                let i = 4 * (v * n + j);
                let qa = project(&ka, &da, &pa, *x);
                let qb = project(&kb, &db, &pb, *x);
                out[i] = qa[0] - views_a[v][j][0];
                out[i + 1] = qa[1] - views_a[v][j][1];
                out[i + 2] = qb[0] - views_b[v][j][0];
                out[i + 3] = qb[1] - views_b[v][j][1];
            }
        }
    };
    let m = 4 * n * nv;
    let blocks = lm::Blocks {
        ranges: (0..nv).map(|v| (4 * n * v, 4 * n * (v + 1))).collect(),
        of_param: (0..p0.len())
            .map(|j| (j >= off_pose).then(|| (j - off_pose) / 6))
            .collect(),
    };
    let res = lm::minimise(residuals, p0, m, o.max_iterations, Some(&blocks));
    let p = &res.params;
    let ((ka2, da2), (kb2, db2)) = cams(p);
    let b_from_a = pose_from(&p[off_rel..off_rel + 6]);
    let poses_a: Vec<RigidTransform> = (0..nv)
        .map(|v| pose_from(&p[off_pose + 6 * v..off_pose + 6 * v + 6]))
        .collect();
    let poses_b: Vec<RigidTransform> = poses_a.iter().map(|pa| b_from_a.then(pa)).collect();
    let sigma2 = res.cost / m.saturating_sub(p.len()).max(1) as f64;
    let cov = res.jtj_inv.as_ref().map(|inv| inv * sigma2);
    let diverged = |e: sunlit_camera::CameraError| CalibError::Diverged {
        reason: e.to_string(),
    };
    let mk = |k: [f64; 4],
              d: Distortion,
              size: (usize, usize),
              lay: &CamLayout,
              off: usize,
              mono: &IntrinsicsCalibration,
              poses: &[RigidTransform],
              views: &[Vec<[f64; 2]>]|
     -> Result<IntrinsicsCalibration> {
        let intr = Intrinsics::new(size.0, size.1, k[0], k[1], k[2], k[3]).map_err(diverged)?;
        let fits = fit_views(&k, &d, poses, &obj, views, o.outlier_factor);
        let total: f64 = fits.iter().map(|f| f.rms_px * f.rms_px * n as f64).sum();
        Ok(IntrinsicsCalibration {
            camera: sunlit_camera::CameraModel::new(intr, d),
            std_dev: match (&cov, spec.fix_intrinsics) {
                (Some(c), false) => lay.std_dev(c, off),
                _ => mono.std_dev,
            },
            views: fits,
            rms_px: (total / (n * nv).max(1) as f64).sqrt(),
            iterations: res.iterations,
        })
    };
    let a = mk(ka2, da2, size_a, &lay_a, 0, &mono_a, &poses_a, views_a)?;
    let b = mk(kb2, db2, size_b, &lay_b, na, &mono_b, &poses_b, views_b)?;
    let mut b_from_a_std = [0.0; 6];
    if let Some(c) = &cov {
        for (i, s) in b_from_a_std.iter_mut().enumerate() {
            *s = c[(off_rel + i, off_rel + i)].max(0.0).sqrt();
        }
    }
    let rms_px = ((a.rms_px.powi(2) + b.rms_px.powi(2)) / 2.0).sqrt();
    Ok(StereoCalibration {
        a,
        b,
        b_from_a,
        b_from_a_std,
        rms_px,
    })
}
