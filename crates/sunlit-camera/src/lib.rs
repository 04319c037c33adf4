//! Camera models and calibration for Sunlit.
//!
//! Code map:
//! - [`Intrinsics`], [`Distortion`], [`CameraModel`]: pinhole + Brown–Conrady (k1, k2, p1, p2, k3); project / unproject.
//! - [`RigidTransform`]: a rotation + translation named by direction (`color_from_depth` maps depth-camera points
//!   into the colour camera's frame).
//! - [`UndistortMap`]: undistortion lookup tables and remapping of depth (nearest) and grey / RGB (bilinear).
//! - [`RgbdCalibration`]: the two cameras of a ToF + RGB rig, their relative pose and the depth shift.
//! - [`formats`]: calibration file formats parsed from / written to strings: OpenCV FileStorage YAML / XML
//!   ([`formats::opencv`]), iai_kinect2 ([`formats::iai`]), ROS CameraInfo ([`formats::ros`]), Azure Kinect
//!   ([`formats::azure`]), Sunlit TOML ([`formats::sunlit`]). File access lives in `sunlit-io`.
//!
//! Tests: unit tests and geometry proptests beside the code; `tests/real_files.rs` (every real calibration in
//! ../shared), `tests/bad_input.rs`, `tests/fuzz_parsers.rs` (stable stand-in for `fuzz/`), `tests/peers.rs`
//! (OpenCV parity). Benchmarks: `benches/camera.rs`, `benches/compare.sh` (beside OpenCV).
//!
//! ```
//! use sunlit_camera::{CameraModel, Intrinsics, Distortion};
//! let k = Intrinsics::new(512, 424, 365.0, 365.0, 256.0, 212.0).unwrap();
//! let cam = CameraModel::new(k, Distortion::default());
//! let uv = cam.project([0.1, -0.2, 2.0]).unwrap();
//! let p = cam.unproject(uv[0], uv[1], 2.0);
//! assert!((p[0] - 0.1).abs() < 1e-9 && (p[1] + 0.2).abs() < 1e-9);
//! ```

mod error;
pub mod formats;
mod model;
mod transform;
mod undistort;

pub use error::CameraError;
pub use model::{newton_2d, plausible, CameraModel, Distortion, Intrinsics, RgbdCalibration};
pub use transform::RigidTransform;
pub use undistort::UndistortMap;

/// Result alias for this crate.
pub type Result<T, E = CameraError> = std::result::Result<T, E>;

/// A 3D point or vector, metres unless named otherwise.
pub type Vec3 = [f64; 3];
/// A row-major 3x3 matrix.
pub type Mat3 = [[f64; 3]; 3];
