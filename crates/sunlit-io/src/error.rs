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
    /// The work was stopped (Ctrl-C) before `path` was complete; nothing of it was left behind.
    #[error("{path}: interrupted; nothing written")]
    Interrupted { path: PathBuf },
    /// One of the [`sunlit_core::Limits`] was exceeded by this file (or the message / chunk it names).
    #[error("{path}: {source}")]
    Limit {
        path: PathBuf,
        source: sunlit_core::LimitExceeded,
    },
    /// The middleware (DDS) failed: `what` names the entity (participant, topic, publisher).
    #[error("ROS 2 {what}: {reason}")]
    Middleware { what: String, reason: String },
    /// A ROS message that does not decode; `origin` names the bag and message (or the topic, live).
    #[error("{origin}{}{msg_type}{}{field}: {reason}", if origin.is_empty() { "" } else { ": " }, if msg_type.is_empty() { "" } else { "." })]
    Message {
        origin: String,
        msg_type: String,
        field: String,
        reason: String,
    },
    /// The Rerun log (file or viewer connection) failed.
    #[error("{target}: viewer log failed: {reason}")]
    Viewer { target: String, reason: String },
    /// A live camera failed (not found, would not start, stopped delivering); `device` names it.
    #[error("{device}: {reason}")]
    Device { device: String, reason: String },
}

impl IoError {
    /// Names where a message error happened (a bag and message, or a topic).
    pub fn at(self, where_: impl Into<String>) -> Self {
        match self {
            IoError::Message {
                msg_type,
                field,
                reason,
                ..
            } => IoError::Message {
                origin: where_.into(),
                msg_type,
                field,
                reason,
            },
            other => other,
        }
    }

    pub(crate) fn fs(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        IoError::Fs {
            path: path.into(),
            source,
        }
    }
}
