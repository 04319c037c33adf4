//! Sunlit's errors as Python exceptions, with Sunlit's messages.
//!
//! | Sunlit error | Python |
//! |---|---|
//! | a file or folder that cannot be read or written, a device | `OSError` (`FileNotFoundError`, `PermissionError`, ... by the OS's reason) |
//! | bad content of a file (a parse error naming the file and line), bad options, bad arrays | `ValueError` |
//! | a sink that failed (none of the binding's) | `RuntimeError` |

use pyo3::exceptions::{
    PyFileNotFoundError, PyIsADirectoryError, PyNotADirectoryError, PyOSError, PyPermissionError,
    PyRuntimeError, PyValueError,
};
use pyo3::PyErr;
use std::fmt::Display;
use sunlit_io::IoError;
use sunlit_pipeline::RunError;

/// `ValueError` with `e`'s message.
pub fn value(e: impl Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// `OSError` (or the subclass the OS's reason names) with `message`.
fn os(kind: Option<std::io::ErrorKind>, message: String) -> PyErr {
    use std::io::ErrorKind as K;
    match kind {
        Some(K::NotFound) => PyFileNotFoundError::new_err(message),
        Some(K::PermissionDenied) => PyPermissionError::new_err(message),
        Some(K::IsADirectory) => PyIsADirectoryError::new_err(message),
        Some(K::NotADirectory) => PyNotADirectoryError::new_err(message),
        _ => PyOSError::new_err(message),
    }
}

/// Whether `e` is about reading or writing (`OSError`) rather than about what was read (`ValueError`).
fn io_kind(e: &IoError) -> Option<Option<std::io::ErrorKind>> {
    match e {
        IoError::Fs { source, .. } => Some(Some(source.kind())),
        IoError::Encode { .. }
        | IoError::Middleware { .. }
        | IoError::Viewer { .. }
        | IoError::Device { .. } => Some(None),
        _ => None,
    }
}

/// An IO error, classed by [`io_kind`], with `message`.
fn io_with(e: &IoError, message: String) -> PyErr {
    match io_kind(e) {
        Some(kind) => os(kind, message),
        None => PyValueError::new_err(message),
    }
}

/// A `sunlit_io` error.
pub fn io(e: IoError) -> PyErr {
    io_with(&e, e.to_string())
}

/// A `sunlit_pipeline` error.
pub fn run(e: RunError) -> PyErr {
    let message = e.to_string();
    match &e {
        RunError::Io(inner) | RunError::Calibration { source: inner, .. } => {
            io_with(inner, message)
        }
        RunError::Output { source, .. } => os(Some(source.kind()), message),
        RunError::Sink { .. } => PyRuntimeError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}
