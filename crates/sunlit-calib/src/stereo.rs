//! Two cameras seeing the same boards: both intrinsics, the relative pose and the board poses refined jointly.
use sunlit_camera::RigidTransform;

use crate::board::BoardSpec;
use crate::error::invalid;
use crate::intrinsics::{
    calibrate_intrinsics, calibration, initialise, pose_from, pose_in, pose_params, project,
    CamLayout, IntrinsicsCalibration, IntrinsicsSpec, ParamStdDev,
};
use crate::lens::LensDistortion;
use crate::{lm, CalibError, Result};

/// Options of [`calibrate_stereo`] (OpenCV's `stereoCalibrate` flags).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StereoOptions {
    /// Camera a's model and flags, with its intrinsic guess if any (`CALIB_USE_INTRINSIC_GUESS`: a camera with a
    /// guess starts from it, one without is first calibrated on its own views).
    pub a: IntrinsicsSpec,
    /// Camera b's model and flags, as for `a`.
    pub b: IntrinsicsSpec,
    /// Keep each camera's intrinsics (its guess, else its own calibration) and refine only the poses
    /// (`CALIB_FIX_INTRINSIC`).
    pub fix_intrinsics: bool,
    /// Both cameras share fx and fy (`CALIB_SAME_FOCAL_LENGTH`; they start from the mean of the two).
    pub same_focal_length: bool,
}

impl StereoOptions {
    /// The same model and flags for both cameras, intrinsics refined, focal lengths independent.
    pub fn new(both: IntrinsicsSpec) -> Self {
        Self {
            a: both,
            b: both,
            fix_intrinsics: false,
            same_focal_length: false,
        }
    }
}

/// Validated [`StereoOptions`].
///
/// ```
/// use sunlit_calib::{IntrinsicsOptions, IntrinsicsSpec, StereoOptions, StereoSpec};
/// let i = IntrinsicsSpec::new(IntrinsicsOptions::default()).unwrap();
/// let spec = StereoSpec::new(StereoOptions { same_focal_length: true, ..StereoOptions::new(i) }).unwrap();
/// assert!(spec.options().same_focal_length);
/// assert!(StereoSpec::new(StereoOptions { fix_intrinsics: true, ..*spec.options() }).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StereoSpec {
    o: StereoOptions,
}

impl StereoSpec {
    /// Checks the options that concern both cameras (a shared focal length needs free intrinsics and the same
    /// aspect-ratio flag on both) or fails with [`crate::CalibError::Invalid`].
    pub fn new(o: StereoOptions) -> Result<Self> {
        if o.same_focal_length && o.fix_intrinsics {
            return Err(invalid(
                "same focal length",
                "has no effect with fixed intrinsics; drop one of the two",
            ));
        }
        if o.same_focal_length && o.a.options().fix_aspect_ratio != o.b.options().fix_aspect_ratio {
            return Err(invalid(
                "same focal length",
                "the two cameras share fx and fy, so fix-aspect-ratio must be set for both or neither",
            ));
        }
        Ok(Self { o })
    }
    /// The validated options.
    pub fn options(&self) -> &StereoOptions {
        &self.o
    }
}

/// Result of [`calibrate_stereo`]. Camera "a" is the first list (e.g. IR / depth), "b" the second (colour).
#[derive(Debug, Clone, PartialEq)]
pub struct StereoCalibration {
    /// Camera a after the joint refinement (its `views` give the per-pair fit in a).
    pub a: IntrinsicsCalibration,
    /// Camera b after the joint refinement.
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
    let so = &spec.o;
    let obj = board.object_points();
    let start_a = start(board, &obj, views_a, size_a, &so.a)?;
    let start_b = start(board, &obj, views_b, size_b, &so.b)?;
    // Initial relative pose: per-coordinate median over the pairs (robust to one bad pair).
    let rels: Vec<Vec<f64>> = start_a
        .poses
        .iter()
        .zip(&start_b.poses)
        .map(|(a, b)| {
            let rel = b.then(&a.inverse());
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

    let (oa, ob) = (*so.a.options(), *so.b.options());
    let (mut ka, mut kb) = (start_a.k, start_b.k);
    if so.same_focal_length {
        for i in 0..2 {
            let f = (ka[i] + kb[i]) / 2.0;
            (ka[i], kb[i]) = (f, f);
        }
    }
    let lay_a = CamLayout {
        o: oa,
        k0: ka,
        d0: start_a.d,
        shared_focal: false,
    };
    let lay_b = CamLayout {
        o: ob,
        k0: kb,
        d0: start_b.d,
        shared_focal: so.same_focal_length,
    };
    let mut fixed_a = Vec::new();
    lay_a.pack(&ka, &start_a.d, &mut fixed_a);
    let mut fixed_b = Vec::new();
    lay_b.pack(&kb, &start_b.d, &mut fixed_b);
    let (na, nb) = if so.fix_intrinsics {
        (0, 0)
    } else {
        (lay_a.len(), lay_b.len())
    };
    let mut p0 = Vec::new();
    if !so.fix_intrinsics {
        p0.extend(&fixed_a);
        p0.extend(&fixed_b);
    }
    let off_rel = na + nb;
    p0.extend(&rel0);
    for pose in &start_a.poses {
        pose_params(pose, &mut p0);
    }
    let off_pose = off_rel + 6;
    let n = obj.len();
    let nv = views_a.len();
    let cams = |p: &[f64]| -> (([f64; 4], LensDistortion), ([f64; 4], LensDistortion)) {
        let (pa, pb) = if so.fix_intrinsics {
            (&fixed_a[..], &fixed_b[..])
        } else {
            (&p[..na], &p[na..na + nb])
        };
        let a = lay_a.unpack(pa, None);
        let b = lay_b.unpack(pb, Some([a.0[0], a.0[1]]));
        (a, b)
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
    let res = lm::minimise(
        residuals,
        p0,
        m,
        oa.max_iterations.max(ob.max_iterations),
        Some(&blocks),
    );
    let p = &res.params;
    let ((ka2, da2), (kb2, db2)) = cams(p);
    let b_from_a = pose_from(&p[off_rel..off_rel + 6]);
    let poses_a: Vec<RigidTransform> = (0..nv)
        .map(|v| pose_from(&p[off_pose + 6 * v..off_pose + 6 * v + 6]))
        .collect();
    let poses_b: Vec<RigidTransform> = poses_a.iter().map(|pa| b_from_a.then(pa)).collect();
    let sigma2 = res.cost / m.saturating_sub(p.len()).max(1) as f64;
    let cov = res.jtj_inv.as_ref().map(|inv| inv * sigma2);
    let (std_a, std_b) = match (&cov, so.fix_intrinsics) {
        (Some(c), false) => {
            let sa = lay_a.std_dev(c, 0, None);
            (sa, lay_b.std_dev(c, na, Some([sa.fx, sa.fy])))
        }
        _ => (start_a.std_dev, start_b.std_dev),
    };
    let a = calibration(
        ka2,
        da2,
        size_a,
        std_a,
        &poses_a,
        &obj,
        views_a,
        oa.outlier_factor,
        res.iterations,
    )?;
    let b = calibration(
        kb2,
        db2,
        size_b,
        std_b,
        &poses_b,
        &obj,
        views_b,
        ob.outlier_factor,
        res.iterations,
    )?;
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

/// One camera's starting point: its guess (board poses by PnP), else its own calibration.
struct Start {
    k: [f64; 4],
    d: LensDistortion,
    poses: Vec<RigidTransform>,
    std_dev: ParamStdDev,
}

fn start(
    board: &BoardSpec,
    obj: &[[f64; 3]],
    views: &[Vec<[f64; 2]>],
    size: (usize, usize),
    spec: &IntrinsicsSpec,
) -> Result<Start> {
    if spec.guess().is_some() {
        let (k, d, _) = initialise(board, views, size.0, size.1, spec)?;
        let kk = [k.fx, k.fy, k.cx, k.cy];
        let poses = views
            .iter()
            .enumerate()
            .map(|(i, v)| {
                pose_in(&kk, &d, obj, v).ok_or_else(|| CalibError::Degenerate {
                    reason: format!(
                        "view {i}: no board pose fits its corners in the guessed camera"
                    ),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        return Ok(Start {
            k: kk,
            d,
            poses,
            std_dev: ParamStdDev::default(),
        });
    }
    let mono = calibrate_intrinsics(board, views, size.0, size.1, spec)?;
    let i = mono.camera.intrinsics;
    Ok(Start {
        k: [i.fx, i.fy, i.cx, i.cy],
        d: mono.distortion,
        poses: mono.views.iter().map(|v| v.camera_from_board).collect(),
        std_dev: mono.std_dev,
    })
}
