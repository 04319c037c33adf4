//! Annotations, matching, detection and tracking metrics, reports and plots.
//!
//! Score any detector or tracker output — Sunlit's or another tool's — against labels: the paper's per-condition
//! tables (ratio of properly labelled frames, F1, colour / IR), PR / AP, MR–FPPI / log-average miss rate, and
//! CLEAR-MOT / IDF1. No IO: parsers take `&str`, reports and plots come back as strings / bytes. The formats are
//! documented in `FORMATS.md` beside this crate.
//!
//! ```
//! use sunlit_eval::annotations::{parse_ground_truth, parse_predictions};
//! use sunlit_eval::evaluate::{evaluate, EvalSpec, PredictionSet};
//! let gt = parse_ground_truth("1,1,0,0,40,100,1,1,1\n2,1,0,0,40,100,1,1,1\n").unwrap();
//! let tracks = parse_predictions("1,7,0,0,40,100,0.9\n2,7,1,0,40,100,0.8\n").unwrap();
//! let r = evaluate(&gt, &[PredictionSet::new("tracker", tracks)], &EvalSpec::default()).unwrap();
//! assert_eq!(r.sets[0].overall.ratio(), Some(1.0));
//! assert_eq!(r.sets[0].tracking.as_ref().unwrap().mota, 1.0);
//! println!("{}", sunlit_eval::report::table(&r));
//! ```
//!
//! Code map:
//! - `annotations`: ground-truth and prediction formats parsed from strings (`FORMATS.md`).
//! - `matching`: per-frame greedy matching by score, ignore boxes and regions.
//! - `frames`: the paper's frame metrics (properly labelled ratio, precision, recall, F1).
//! - `curves`: precision–recall / AP, miss rate vs FPPI / log-average miss rate.
//! - `mot`: CLEAR-MOT and IDF1 (py-motmetrics definitions).
//! - `conditions`: one image set replicated per simulated lighting condition; classifier confusion matrix.
//! - `evaluate`: ties it together: prediction sets against ground truth, by condition.
//! - `report`: paper-shaped table, Markdown and JSON as strings.
//! - `plot`: per-condition bars, PR and MR–FPPI curves as SVG strings / PNG bytes.
//! - `hungarian` (private): rectangular minimum-cost assignment.
//! - `overlap` (private): which boxes of two sets overlap, through a grid (crowd frames stay near-linear).

mod error;
mod hungarian;
mod overlap;

pub mod annotations;
pub mod conditions;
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
