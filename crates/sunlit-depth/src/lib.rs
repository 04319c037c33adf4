//! People found in ToF depth: close, partly out of view, in any light.
//!
//! No IO, nothing printed; bad options are a [`DepthError`], bad depth is a [`DepthStatus`] — never a panic.
//!
//! Code map (per frame, in order — `detect.rs`):
//! 1. frame checks: share of valid, saturated and too-near pixels ([`FrameStats`]) → [`DepthStatus::NoDepth`],
//!    [`DepthStatus::Saturated`], [`DepthStatus::Blocked`];
//! 2. sampling every `stride`-th pixel through the lens (a ray table built once), flying pixels dropped;
//! 3. the ground ([`GroundPlane`] of `sunlit-people`): a given plane is checked against the floor points and
//!    refitted, replaced by a seeded RANSAC estimate when much of the scene lies below it; none given → estimated;
//!    an upside-down camera is told apart from one that sees no ground;
//! 4. points above the ground on a grid in ground coordinates, 8-connected clusters;
//! 5. long, flat, upright surfaces (walls and the posters on them) removed from each cluster;
//! 6. head-based split: heads are local tops of the height map at least `head_separation_m` apart, each point goes
//!    to the nearest taller head within `body_radius_m`;
//! 7. gates judged on what is visible ([`ShapeScores`]): height (the top, or the chest when the head is cut by the
//!    image), width, head narrower than shoulders, depth relief (not a flat board), standing on the ground (or cut
//!    by the image / hidden below), support → [`DepthCandidate::confidence`].
//!
//! Then, outside this crate, HOG confirms a candidate at its known scale (`sunlit_hog::Detector::score_around_*`
//! on [`DepthCandidate::project_body`]) and [`confirm`] combines the scores (`confirm.rs`).
//!
//! ```
//! use sunlit_camera::{CameraModel, Distortion, Intrinsics, RigidTransform};
//! use sunlit_core::{DepthMm, Image};
//! use sunlit_depth::{confirm, ConfirmSpec, DepthDetector, DepthDetectorSpec, ImageScores};
//! use sunlit_people::{GroundPlane, ModalityWeights};
//! let tof = CameraModel::new(Intrinsics::new(512, 424, 365.0, 365.0, 255.5, 211.5).unwrap(), Distortion::default());
//! let color = CameraModel::new(Intrinsics::new(960, 540, 530.0, 530.0, 479.5, 269.5).unwrap(), Distortion::default());
//! let color_from_depth = RigidTransform::from_translation([-0.052, 0.0, 0.0]);
//! let det = DepthDetector::new(DepthDetectorSpec::default(), &tof).unwrap();
//! let mut ground = Some(GroundPlane::from_height_tilt(1.0, 0.1).unwrap());
//! let depth = Image::<DepthMm>::filled(512, 424, 4000);
//! let out = det.detect(&depth, ground.as_ref()).unwrap();
//! ground = out.ground.or(ground); // carry the plane to the next frame
//! for c in &out.candidates {
//!     let _color_box = c.project_body(&color, &color_from_depth); // where HOG should look, at this scale
//!     let scores = ImageScores { color: None, ir: None };       // ... the HOG scores around it
//!     let fused = confirm(c.confidence, &scores, ModalityWeights { color: 1.0, ir: 1.0 }, &ConfirmSpec::default());
//!     assert!(fused.confidence >= c.confidence);
//! }
//! # let _ = ground;
//! ```

mod candidate;
mod confirm;
mod detect;
mod error;
mod spec;

pub use candidate::{
    DepthCandidate, DepthDetections, DepthStatus, FrameStats, GroundUse, ShapeMeasures, ShapeScores,
};
pub use confirm::{confirm, ConfirmSpec, Confirmed, ImageScores};
pub use detect::DepthDetector;
pub use error::DepthError;
pub use spec::{DepthDetectorOptions, DepthDetectorSpec};
pub use sunlit_people::{DepthNoise, GroundPlane};
