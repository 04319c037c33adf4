//! Sunlit's serialisable results as Python objects: the very JSON Sunlit writes to its files
//! (`detections.jsonl`, `report.json`, `sunlit detect`'s lines), parsed by Python's `json`.

use crate::errors::value;
use pyo3::prelude::*;
use serde::Serialize;

/// `v` as the dict (list, ...) its JSON is.
pub fn to_py<'py>(py: Python<'py>, v: &impl Serialize) -> PyResult<Bound<'py, PyAny>> {
    from_str(py, &serde_json::to_string(v).map_err(value)?)
}

/// Parses JSON text with Python's `json.loads`.
pub fn from_str<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}
