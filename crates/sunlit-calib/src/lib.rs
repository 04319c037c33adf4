//! Calibrating ToF + RGB rigs from board images.
//!
//! Code map:
//! - [`BoardSpec`]: the target (chessboard inner corners, symmetric / asymmetric circle grids) and its points.
//! - [`find_chessboard`] (`chess.rs`, sub-pixel refinement in `subpix.rs`): inner corners in OpenCV's order.
//! - [`find_circle_grid`] (`circles.rs`): symmetric / asymmetric circle grids from dark round blobs, same grid growing.
//! - [`calibrate_intrinsics`] (`intrinsics.rs`, homographies / rotations in `geom.rs`, the optimiser in `lm.rs`):
//!   Zhang's closed form (or an intrinsic guess, e.g. [`initial_intrinsics`] = OpenCV's initCameraMatrix2D) then
//!   Levenberg–Marquardt over K, the distortion and the board poses. [`IntrinsicsOptions`] carries OpenCV's
//!   calibrateCamera flags: polynomial or rational model ([`DistortionModel`], `lens.rs`: [`LensDistortion`] holds
//!   k1..k6, p1, p2), fixed aspect ratio / principal point / k1..k6, zero tangential, intrinsic guess.
//! - [`calibrate_stereo`]: both cameras, their relative pose (`b_from_a`) and the board poses refined jointly
//!   ([`StereoOptions`]: per-camera flags and guesses, fixed intrinsics, same focal length).
//! - [`depth_offset`]: iai_kinect2's `depthShift` from board poses and the depth measured on the board, with the
//!   error against distance.
//! - 16-bit IR boards go through `sunlit_hog::ir_to_gray8` with a linear 1..99 % stretch (see `sunlit calibrate`).
//! - [`synth`]: boards rendered through a known camera (tests, benchmarks).
//!
//! Everything takes images and returns structured results: no IO, no printing.

mod board;
mod chess;
mod circles;
mod depth;
mod error;
mod geom;
mod imgproc;
mod intrinsics;
mod lens;
mod lm;
mod stereo;
mod subpix;
pub mod synth;

pub use board::{BoardKind, BoardSpec};
pub use chess::{find_chessboard, ChessSpec};
pub use circles::{find_circle_grid, CircleSpec};
pub use depth::{depth_offset, DepthErrorBin, DepthOffsetReport};
pub use error::CalibError;
pub use geom::rotation_angle_deg;
pub use intrinsics::{
    board_pose, calibrate_intrinsics, initial_intrinsics, CameraGuess, IntrinsicsCalibration,
    IntrinsicsOptions, IntrinsicsSpec, ParamStdDev, ViewFit,
};
pub use lens::{DistortionModel, LensDistortion};
pub use stereo::{calibrate_stereo, StereoCalibration, StereoOptions, StereoSpec};

/// Result alias for this crate.
pub type Result<T, E = CalibError> = std::result::Result<T, E>;
