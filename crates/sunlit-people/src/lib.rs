//! From detections to people: the depth filter, people in 3D, colour + IR fusion, tracking and the follow target.
//!
//! No IO, nothing printed; every public input is checked and bad input is a [`PeopleError`], never a panic.
//!
//! Code map (per frame, in pipeline order):
//! - [`depth_filter`](DepthFilter): the paper's rule and Sunlit's banded rule behind one [`DepthFilterSpec`];
//!   a [`FilterOutcome`] with a [`RejectReason`] for every rejection.
//! - [`locate`] → [`Person3d`]: torso point in the camera frame, ground position on a [`GroundPlane`] (from camera
//!   height and tilt, or [`estimate_ground`] by seeded RANSAC on the depth), covariance from [`DepthNoise`].
//! - [`LightingStats::measure`] (from `sunlit-light`) → [`LightingCondition`] → [`ModalityWeights`]; [`map_box`] between the depth and
//!   colour grids; [`fuse`] so a person seen in both modalities counts once, [`fuse_depth`] to add the people a
//!   depth detector found ([`DepthPerson`]).
//! - [`Tracker`]: constant-velocity Kalman filters on the ground, gated Hungarian ([`assign`]) assignment.
//! - [`FollowTarget`]: the person to follow, with a [`ColorHistogram`] appearance cue; a [`FollowState`] per frame.
//! - [`People`]: all of the above per frame ([`People::process`] on a [`PeopleFrame`] → [`PeopleResult`]).
//!
//! ```
//! use sunlit_people::*;
//! use sunlit_camera::{CameraModel, Distortion, Intrinsics};
//! use sunlit_core::{BBox, DepthMm, Detection, Image};
//! let cam = CameraModel::new(Intrinsics::new(512, 424, 365.0, 365.0, 255.5, 211.5).unwrap(), Distortion::default());
//! let depth = Image::<DepthMm>::filled(512, 424, 3000);
//! let ground = GroundPlane::from_height_tilt(1.0, 0.0).unwrap();
//! let (filter, noise) = (DepthFilter::new(DepthFilterSpec::default()), DepthNoise::default());
//! let mut tracker = Tracker::new(TrackerSpec::default());
//! let mut follow = FollowTarget::new(FollowSpec::default());
//! let det = Detection { window: BBox::new(200.0, 60.0, 104.0, 277.0), person: BBox::new(215.0, 100.0, 74.0, 207.0), score: 1.2 };
//! let mut state = None;
//! for frame in 0..3u64 {
//!     let out = filter.apply(&det, &depth, &cam.intrinsics).unwrap();
//!     let p = locate(&out, &cam, Some(&ground), &noise).unwrap();
//!     let obs = Observation::from_person(&p, &det).unwrap(); // add `appearance` when colour is at hand
//!     let tracks = tracker.update(frame * 50_000_000, &[obs]).unwrap();
//!     state = Some(follow.update(frame * 50_000_000, tracks));
//! }
//! assert_eq!(state.unwrap().status, FollowStatus::Following);
//! ```

// Small fixed-size matrix code (2x2, 3x3, 4x4) reads better with indices than with iterator chains.
#![allow(clippy::needless_range_loop)]

mod appearance;
mod depth_filter;
mod error;
mod follow;
mod fusion;
mod ground;
mod lighting;
mod pipeline;
mod rng;
mod tracker;

pub use appearance::{ColorHistogram, HISTOGRAM_BINS};
pub use depth_filter::{
    DepthFilter, DepthFilterOptions, DepthFilterSpec, DepthRule, FilterOutcome, RejectReason,
    RuleName,
};
pub use error::PeopleError;
pub use follow::{FollowMode, FollowOptions, FollowSpec, FollowState, FollowStatus, FollowTarget};
pub use fusion::{
    color_box_from_depth, depth_box_from_color, fuse, fuse_depth, map_box, DepthPerson,
    FusedPerson, FusionSpec, Located,
};
pub use ground::{
    estimate_ground, locate, DepthNoise, GroundFit, GroundFitSpec, GroundPlane, Person3d,
};
pub use lighting::{
    GlareRegion, LightError, LightingCondition, LightingOptions, LightingSpec, LightingStats,
    ModalityWeights,
};
pub use pipeline::{
    ColorInput, GroundSource, People, PeopleFrame, PeopleResult, PeopleSpec, PersonOut,
};
pub use sunlit_core::assign;
pub use tracker::{Observation, Track, TrackStatus, Tracker, TrackerOptions, TrackerSpec};
