//! Sunlit from Python: the `sunlit` package's native module (`sunlit._sunlit`), thin over the library crates.
//!
//! Nothing here decides anything Sunlit's libraries do not: each class and function converts arrays and
//! options, releases the GIL, calls one library entry point and converts its result.
//!
//! Code map:
//! - [`arrays`]: NumPy in (checked, borrowed) and out (moved).
//! - [`errors`]: Sunlit's errors as `ValueError` / `OSError`.
//! - [`json`]: results as the dicts of the JSON Sunlit writes.
//! - [`detector`]: `Detector`, `Detections` (`sunlit_pipeline::detect::ImageDetector`, `sunlit_hog`).
//! - [`calib`]: `Calibration` (`sunlit_io::calib`, `sunlit_camera`).
//! - [`register`]: `Registration`, `register`, `point_cloud` (`sunlit_register`).
//! - [`pipeline`]: `Pipeline`, `run_defaults` (`sunlit_pipeline::{Pipeline, RunOptions}`).
//! - [`recording`]: `open_recording`, `Recording`, `Frame` (`sunlit_pipeline::Source`).
//! - [`eval`]: `score` (`sunlit_io::annotations::score_files`), exposed as `sunlit.eval.score`.
//!
//! The Python side (`python/sunlit/`) only re-exports; its stubs (`_sunlit.pyi`) document the signatures.

mod arrays;
mod calib;
mod detector;
mod errors;
mod eval;
mod json;
mod pipeline;
mod recording;
mod register;

use pyo3::prelude::*;

#[pymodule]
fn _sunlit(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<detector::Detector>()?;
    m.add_class::<detector::Detections>()?;
    m.add_class::<calib::Calibration>()?;
    m.add_class::<register::Registration>()?;
    m.add_function(wrap_pyfunction!(register::register, m)?)?;
    m.add_function(wrap_pyfunction!(register::point_cloud, m)?)?;
    m.add_class::<pipeline::Pipeline>()?;
    m.add_function(wrap_pyfunction!(pipeline::run_defaults, m)?)?;
    m.add_class::<recording::Frame>()?;
    m.add_class::<recording::Recording>()?;
    m.add_function(wrap_pyfunction!(recording::open_recording, m)?)?;
    m.add_function(wrap_pyfunction!(eval::score, m)?)?;
    Ok(())
}
