//! Annotations, matching, detection and tracking metrics, reports and plots.
//!
//! Code map:
//! - `annotations`: ground-truth and prediction formats parsed from strings (`FORMATS.md`).
//! - `matching`: per-frame greedy matching by score, ignore boxes and regions.
//! - `frames`: the paper's frame metrics (properly labelled ratio, precision, recall, F1).
//! - `curves`: precision–recall / AP, miss rate vs FPPI / log-average miss rate.
//! - `mot`: CLEAR-MOT and IDF1 (py-motmetrics definitions).
//! - `evaluate`: ties it together: prediction sets against ground truth, by condition.
//! - `report`: paper-shaped table, Markdown and JSON as strings.
//! - `plot`: per-condition bars, PR and MR–FPPI curves as SVG strings / PNG bytes.
//! - `hungarian` (private): rectangular minimum-cost assignment.

mod error;
mod hungarian;

pub mod annotations;
pub mod curves;
pub mod evaluate;
pub mod frames;
pub mod matching;
pub mod mot;
pub mod plot;
pub mod report;

pub use error::EvalError;

/// Result alias for this crate.
pub type Result<T, E = EvalError> = std::result::Result<T, E>;
