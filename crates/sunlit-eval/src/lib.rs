//! Annotations, matching, detection and tracking metrics, reports and plots.
//!
//! Code map:
//! - `annotations`: ground-truth and prediction formats parsed from strings (`FORMATS.md`).
//! - `mot`: CLEAR-MOT and IDF1 (py-motmetrics definitions).
//! - `hungarian` (private): rectangular minimum-cost assignment.

mod error;
mod hungarian;

pub mod annotations;
pub mod mot;

pub use error::EvalError;

/// Result alias for this crate.
pub type Result<T, E = EvalError> = std::result::Result<T, E>;
