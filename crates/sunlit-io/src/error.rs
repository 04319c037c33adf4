use std::path::PathBuf;
use thiserror::Error;

/// Errors of file and device access; each names the file.
#[derive(Debug, Error)]
pub enum IoError {
    #[error("{path}: {source}")]
    Fs {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: cannot decode image: {reason}")]
    Decode { path: PathBuf, reason: String },
    #[error("{path}: cannot encode image: {reason}")]
    Encode { path: PathBuf, reason: String },
    #[error("{path}: expected {expected}, found {found}")]
    Format {
        path: PathBuf,
        expected: String,
        found: String,
    },
    #[error("{path}: {source}")]
    Camera {
        path: PathBuf,
        source: sunlit_camera::CameraError,
    },
    #[error("{path}: {source}")]
    Core {
        path: PathBuf,
        source: sunlit_core::CoreError,
    },
    #[error("{path}: {reason}")]
    Invalid { path: PathBuf, reason: String },
    /// The Rerun log (file or viewer connection) failed.
    #[error("{target}: viewer log failed: {reason}")]
    Viewer { target: String, reason: String },
}

impl IoError {
    pub(crate) fn fs(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        IoError::Fs {
            path: path.into(),
            source,
        }
    }
}
