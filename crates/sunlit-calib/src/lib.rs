//! Calibrating ToF + RGB rigs from board images.
//!
//! Code map:
//! - [`BoardSpec`]: the target (chessboard inner corners, symmetric / asymmetric circle grids) and its points.
//! - [`find_chessboard`] (`chess.rs`, sub-pixel refinement in `subpix.rs`): inner corners in OpenCV's order.
//! - [`ir_to_gray8`]: percentile contrast stretch so 16-bit IR boards go through the 8-bit detectors.
//! - [`synth`]: boards rendered through a known camera (tests, benchmarks).
//!
//! Everything takes images and returns structured results: no IO, no printing.

mod board;
mod chess;
mod error;
mod imgproc;
mod ir;
mod subpix;
pub mod synth;

pub use board::{BoardKind, BoardSpec};
pub use chess::{find_chessboard, ChessSpec};
pub use error::CalibError;
pub use ir::ir_to_gray8;

/// Result alias for this crate.
pub type Result<T, E = CalibError> = std::result::Result<T, E>;
