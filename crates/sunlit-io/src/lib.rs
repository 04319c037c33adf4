//! Sunlit's file and device layer: the only crate that touches the file system.
//!
//! Code map:
//! - `files`: reading input files within the resource limits (regular files only, size-capped); the process's
//!   [`sunlit_core::Limits`] ([`limits`], [`set_limits`]).
//! - `image_io`: PNG (8/16-bit) and JPEG read/write into typed images.
//! - `calib`: calibration files by path (iai_kinect2 folders, ROS CameraInfo, Azure Kinect JSON, Sunlit TOML).
//! - `model`: HOG model files by path.
//! - `annotations`: ground-truth and prediction files by path.
//! - `recording`: recording folders (read, pair streams by timestamp, write).
//! - `stream`: the frame-source interface (`FrameStream`) shared by recordings and live cameras.
//! - `kinect2` (feature `freenect2`): a live Kinect v2 through libfreenect2 (C++ shim in `freenect2/`).
//! - `cloud`: point-cloud files.
//! - `output`: outputs as transactions (fresh output folders, sets of files, whole-line writers, outputs kept out
//!   of inputs).
//! - `bag`: ROS 2 MCAP and ROS 1 bags (indexed random-access reader, writers).
//! - `ros2` (feature `ros2`): a ROS 2 node over DDS (ros2-client), the serde forms of the messages `sunlit node` uses.
//! - `ros`: ROS messages (CDR and ROS 1 wire formats) and their conversion to typed images / camera models.
//! - `viewer` (feature `rerun`): logging a run to the Rerun viewer (`.rrd` files or a live viewer).
//!
//! Every error names the file (and the field or line where the format allows).

mod error;
pub use error::IoError;

pub mod annotations;
pub mod bag;
pub mod calib;
pub mod cloud;
pub mod files;
pub mod image_io;
#[cfg(feature = "freenect2")]
pub mod kinect2;
pub mod model;
pub mod output;
pub mod recording;
pub mod ros;
#[cfg(feature = "ros2")]
pub mod ros2;
pub mod stream;
pub use files::{limits, set_limits};
#[cfg(feature = "rerun")]
pub mod viewer;

/// Result alias for this crate.
pub type Result<T, E = IoError> = std::result::Result<T, E>;
