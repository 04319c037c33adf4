//! What the detector reports: candidates, the frame's status, and how a candidate is seen from another camera.

use serde::Serialize;
use sunlit_camera::{CameraModel, RigidTransform, Vec3};
use sunlit_core::{BBox, Detection};
use sunlit_people::{DepthNoise, GroundPlane, Person3d};

/// What the detector could (not) do with a frame. One value per frame, so a pipeline can count each kind and warn
/// once. [`DepthStatus::ran`] says whether candidates were looked for at all.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum DepthStatus {
    /// Ran on a ground plane the depth supports (given and checked, refitted, or estimated).
    Ok,
    /// Ran on the given plane unchecked: too little ground in view to confirm or correct it.
    GroundNotSeen,
    /// The given plane disagreed with the depth (much of the scene below it); ran on a plane estimated instead.
    GroundReplaced,
    /// Did not run: almost no pixel holds a depth (lens covered, sensor off, all invalid).
    NoDepth,
    /// Did not run: most pixels are saturated (the sensor's "too bright" code).
    Saturated,
    /// Did not run: most of the view is nearer than the minimum range (something right in front of the lens).
    Blocked,
    /// Did not run: no plane given and no ground found in the depth (or the given one is wrong and none found).
    NoGround,
    /// Did not run: the only ground found is above the image's top, so the camera is upside down; give the
    /// plane explicitly to run anyway.
    UpsideDown,
}

impl DepthStatus {
    /// True when the detector looked for people in this frame.
    pub fn ran(self) -> bool {
        matches!(self, Self::Ok | Self::GroundNotSeen | Self::GroundReplaced)
    }
    /// A short name for counters and logs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::GroundNotSeen => "ground not seen",
            Self::GroundReplaced => "ground replaced",
            Self::NoDepth => "no depth",
            Self::Saturated => "saturated",
            Self::Blocked => "view blocked",
            Self::NoGround => "no ground",
            Self::UpsideDown => "upside down",
        }
    }
    /// What a user should be told (once).
    pub fn message(self) -> &'static str {
        match self {
            Self::Ok => "depth people detection ran",
            Self::GroundNotSeen => "the ground is not in view: depth people detection used the given plane unchecked",
            Self::GroundReplaced => "the given ground plane disagrees with the depth: depth people detection estimated its own",
            Self::NoDepth => "the depth image holds almost no measurements: no depth people detection",
            Self::Saturated => "the depth image is mostly saturated: no depth people detection",
            Self::Blocked => "something covers most of the depth camera's view: no depth people detection",
            Self::NoGround => "no ground plane given or found in the depth: no depth people detection",
            Self::UpsideDown => "the depth camera looks upside down (ground above the image): no depth people detection unless a plane is given",
        }
    }
}

/// Where the plane the detector used came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum GroundUse {
    /// The given plane, as given.
    Given,
    /// The given plane refitted to this frame's floor points.
    Refined,
    /// Estimated from this frame's depth (none given, or the given one was wrong).
    Estimated,
}

/// Share of the frame's pixels in each state (a subsample), for diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct FrameStats {
    /// Share with a depth measurement.
    pub valid_share: f64,
    /// Share saturated (too much light returned: very close or retro-reflective).
    pub saturated_share: f64,
    /// Valid but nearer than the minimum range.
    pub near_share: f64,
}

/// The per-gate scores behind a candidate's confidence (each in 0..=1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ShapeScores {
    /// Height above the ground of what is seen (a standing person's top, or at least the chest when cut).
    pub height: f64,
    /// Width across the line of sight within a person's.
    pub width: f64,
    /// A head narrower than the shoulders under it (0.6 when the head is out of view).
    pub head_shoulders: f64,
    /// Depth relief: not a flat board, not a deep tangle; a width that changes with height (not a pole).
    pub relief: f64,
    /// Stands on the ground, or its lower part is cut by the image or hidden behind something.
    pub grounded: f64,
    /// Enough points, and not a slice of something that goes on along the line of sight.
    pub support: f64,
}

/// What the gates measured (metres), for diagnostics and tuning.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct ShapeMeasures {
    /// Width of the head slice and of the shoulder slice under it (`None` when the head is out or too few points).
    pub head_width_m: Option<f64>,
    /// Width of the shoulder slice under the head (see `head_width_m`).
    pub shoulder_width_m: Option<f64>,
    /// How far everything at shoulder distance beside the head lies below its top.
    pub head_drop_m: Option<f64>,
    /// RMS distance of the points from their best plane, and the depth noise measured on them.
    pub relief_m: f64,
    /// The depth noise (standard deviation, metres) measured on the candidate's points.
    pub noise_m: f64,
    /// Share of image rows where other depth at the same range touches both sides.
    pub attached_share: f64,
    /// Points of the same cluster in front of or behind the candidate at its bearing, per candidate point.
    pub continued_share: f64,
    /// Coefficient of variation of the width over 0.2 m slices down the candidate (0 when fewer than 3 slices).
    pub width_variation: f64,
}

/// One person found in depth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DepthCandidate {
    /// Centre of the upper body (head and shoulders, or all of what is seen when the head is out) in the ToF
    /// camera's optical frame (metres).
    pub camera_m: Vec3,
    /// Ground position `[x, z]` on the plane used (the foot point below `camera_m`).
    pub ground_m: [f64; 2],
    /// Horizontal distance from the camera (metres).
    pub range_m: f64,
    /// The foot point on the ground and the head top (seen, or assumed 1.7 m when the head is out), camera frame.
    pub foot_camera_m: Vec3,
    /// The head top (see `foot_camera_m`), camera frame (metres).
    pub top_camera_m: Vec3,
    /// Height above the ground of the highest and the lowest point seen (metres).
    pub top_m: f64,
    /// Height above the ground of the lowest point seen (metres).
    pub bottom_m: f64,
    /// Extent across and along the line of sight of what is seen (metres).
    pub width_m: f64,
    /// Extent along the line of sight (metres).
    pub thickness_m: f64,
    /// Unit vector across the line of sight, on the ground (camera frame).
    pub across: Vec3,
    /// The depth-image pixels the candidate's points cover.
    pub visible_box: BBox,
    /// The whole body (head top to feet, body width) projected into the depth image; may reach past the image.
    pub body_box: BBox,
    /// The head is cut by the image's top; the legs by its bottom.
    pub head_out: bool,
    /// The legs are cut by the image's bottom (a person close to the camera).
    pub legs_out: bool,
    /// Sampled points that make up the candidate.
    pub points: usize,
    /// In 0..=1: the product of [`DepthCandidate::scores`].
    pub confidence: f64,
    /// The gate scores behind `confidence`.
    pub scores: ShapeScores,
    /// What the gates measured.
    pub measures: ShapeMeasures,
}

impl DepthCandidate {
    /// The body (an upright box from the foot point to the head top, `max(width, 0.25 · height)` wide) as seen by
    /// another camera: `camera_from_depth` maps ToF points into it (identity for the ToF image itself). `None` when
    /// any corner is behind that camera.
    ///
    /// For colour: `project_body(&calib.color, &calib.color_from_depth)` (or the colour camera scaled to the
    /// detection grid).
    pub fn project_body(
        &self,
        camera: &CameraModel,
        camera_from_depth: &RigidTransform,
    ) -> Option<BBox> {
        let h = sub(self.top_camera_m, self.foot_camera_m);
        let height = norm(h);
        let half = 0.5 * self.width_m.max(0.25 * height);
        let side = scale(self.across, half);
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        // Corners and the mid-points of the vertical edges (a distorting lens bends straight edges).
        for base in [
            self.foot_camera_m,
            add(self.foot_camera_m, scale(h, 0.5)),
            self.top_camera_m,
        ] {
            for s in [-1.0, 1.0] {
                let p = camera_from_depth.apply(add(base, scale(side, s)));
                if p[2] < 0.05 {
                    return None;
                }
                let q = camera.project(p)?;
                for k in 0..2 {
                    lo[k] = lo[k].min(q[k]);
                    hi[k] = hi[k].max(q[k]);
                }
            }
        }
        let b = BBox::new(lo[0], lo[1], hi[0] - lo[0], hi[1] - lo[1]);
        b.is_valid().then_some(b)
    }

    /// As a detection on the depth grid (window = person = the body box, score = confidence), for code that
    /// takes HOG detections.
    pub fn detection(&self) -> Detection {
        Detection {
            window: self.body_box,
            person: self.body_box,
            score: self.confidence,
        }
    }

    /// As a located person for fusion and tracking: `camera_m` with a covariance of the depth noise along the
    /// line of sight and 5 cm across (the spread of a cluster's centre), on `ground`.
    pub fn person3d(&self, ground: &GroundPlane, noise: &DepthNoise) -> Person3d {
        let p = self.camera_m;
        let z = p[2].max(0.0);
        let sz = noise.sigma_z(z);
        let r = norm(p).max(1e-9);
        let los = scale(p, 1.0 / r);
        let across = 0.05f64;
        let mut cov = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let eye = if i == j { 1.0 } else { 0.0 };
                cov[i][j] = across * across * (eye - los[i] * los[j])
                    + (sz * sz + across * across) * los[i] * los[j];
            }
        }
        Person3d {
            camera_m: p,
            camera_cov: cov,
            ground_m: Some(ground.to_ground(p)),
            ground_cov: Some(ground.project_cov(&cov)),
            sigma_z_m: sz,
        }
    }
}

/// One frame's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DepthDetections {
    /// Most confident first.
    pub candidates: Vec<DepthCandidate>,
    /// What the detector could do with the frame ([`DepthStatus::Ok`], or what it could not).
    pub status: DepthStatus,
    /// The plane used (feed it back as the next frame's `ground` to skip the search).
    pub ground: Option<GroundPlane>,
    /// How the plane was obtained (given, refitted, estimated).
    pub ground_use: Option<GroundUse>,
    /// The frame's pixel states.
    pub stats: FrameStats,
}

pub(crate) fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub(crate) fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub(crate) fn norm(a: Vec3) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
