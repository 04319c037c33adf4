//! Calibration file formats, parsed from `&str` and written to `String` (file access lives in `sunlit-io`).
//!
//! - [`opencv`]: OpenCV FileStorage YAML / XML reader and YAML writer ([`opencv::FsNode`]), shared by the formats
//!   below and by the HOG crate's model files.
//! - [`iai`]: iai_kinect2 `calib_color.yaml`, `calib_ir.yaml`, `calib_pose.yaml`, `calib_depth.yaml`.
//! - [`ros`]: ROS `CameraInfo` YAML (camera_calibration_parsers).
//! - [`azure`]: Azure Kinect factory `calibration.json`.
//! - [`sunlit`]: Sunlit's own TOML for a rig or a single camera.
//!
//! Every parser fails with a [`crate::CameraError`] whose field names the file role and key, e.g.
//! `calib_color.yaml: cameraMatrix`; none panics on any input.

pub mod azure;
pub mod iai;
pub mod opencv;
pub mod ros;
pub mod sunlit;
