//! Depth-to-colour registration, upsampling, denoising, point clouds and a synthetic RGB-D scene renderer.
//!
//! Code map:
//! - [`Registration`] (`registration.rs`): built once per [`RgbdCalibration`](sunlit_camera::RgbdCalibration) (ray
//!   tables), then per frame: [`Registration::depth_to_color`] (z-buffered, with the [`Upsample`] mode of its
//!   [`RegisterSpec`]), [`Registration::color_on_depth`] (colour sampled on the depth grid, occlusion-aware),
//!   [`Registration::ir_on_color`], [`Registration::point_cloud`].
//! - `spec.rs`: [`RegisterOptions`] → [`RegisterSpec`] (validated once), [`Upsample`], [`Occlusion`].
//! - `jbu.rs`: joint-bilateral hole filling guided by the colour image.
//! - `denoise.rs`: [`denoise`] (range limits, IR masks, flying pixels) and [`TemporalFilter`].
//! - `cloud.rs`: [`PointCloud`] encoded as PLY / PCD ([`CloudFormat`]) to bytes or any `Write`.
//! - [`synth`]: scene renderer (planes, boxes, upright capsules) for ground-truth tests and the demo.
//! - [`tof`]: ToF scenes with articulated people, plant rows, posters, walls and the sensor's faults (flying pixels,
//!   range noise, dropouts, multipath), seeded random scene sets with ground truth, for the depth people detector.
//!
//! No IO, no printing: files are `sunlit-io`'s job.

mod cloud;
mod denoise;
mod error;
mod jbu;
mod registration;
mod spec;
pub mod synth;
pub mod tof;

pub use cloud::{CloudFormat, PointCloud};
pub use denoise::{denoise, DenoiseOptions, DenoiseSpec, DenoiseStats, TemporalFilter};
pub use error::RegisterError;
pub use registration::{ColorOnDepth, Registration};
pub use spec::{Occlusion, RegisterOptions, RegisterSpec, Upsample};

/// Result alias for this crate.
pub type Result<T, E = RegisterError> = std::result::Result<T, E>;
