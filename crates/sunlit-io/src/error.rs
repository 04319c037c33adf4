use std::path::PathBuf;
use thiserror::Error;

/// Errors of file and device access; each names the file.
#[derive(Debug, Error)]
pub enum IoError {
    /// The operating system refused a file operation.
    #[error("{path}: {source}")]
    Fs {
        /// The file or folder.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// An image file that does not decode.
    #[error("{path}: cannot decode image: {reason}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// The codec's message.
        reason: String,
    },
    /// An image that cannot be encoded.
    #[error("{path}: cannot encode image: {reason}")]
    Encode {
        /// The file being written.
        path: PathBuf,
        /// The codec's message.
        reason: String,
    },
    /// A file of another kind or pixel format than the caller needs.
    #[error("{path}: expected {expected}, found {found}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What was needed.
        expected: String,
        /// What the file holds.
        found: String,
    },
    /// A calibration file that does not parse or describes an impossible camera.
    #[error("{path}: {source}")]
    Camera {
        /// The file.
        path: PathBuf,
        /// The parser's error (naming the field).
        source: sunlit_camera::CameraError,
    },
    /// An image whose size or buffer disagrees with what it is used for.
    #[error("{path}: {source}")]
    Core {
        /// The file.
        path: PathBuf,
        /// The size error.
        source: sunlit_core::CoreError,
    },
    /// Content that cannot be used (a bad recording layout, a model or annotation that does not parse, ...).
    #[error("{path}: {reason}")]
    Invalid {
        /// The file or folder.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The work was stopped (Ctrl-C) before `path` was complete; nothing of it was left behind.
    #[error("{path}: interrupted; nothing written")]
    Interrupted {
        /// The output that was not written.
        path: PathBuf,
    },
    /// One of the [`sunlit_core::Limits`] was exceeded by this file (or the message / chunk it names).
    #[error("{path}: {source}")]
    Limit {
        /// The file.
        path: PathBuf,
        /// Which limit, and by how much.
        source: sunlit_core::LimitExceeded,
    },
    /// The middleware (DDS) failed: `what` names the entity (participant, topic, publisher).
    #[error("ROS 2 {what}: {reason}")]
    Middleware {
        /// The DDS entity.
        what: String,
        /// The middleware's message.
        reason: String,
    },
    /// A ROS message that does not decode; `origin` names the bag and message (or the topic, live).
    #[error("{origin}{}{msg_type}{}{field}: {reason}", if origin.is_empty() { "" } else { ": " }, if msg_type.is_empty() { "" } else { "." })]
    Message {
        /// The bag and message, or the topic (empty until [`IoError::at`] sets it).
        origin: String,
        /// The message type (empty when unknown).
        msg_type: String,
        /// The field that does not decode.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The Rerun log (file or viewer connection) failed.
    #[error("{target}: viewer log failed: {reason}")]
    Viewer {
        /// The `.rrd` file or viewer address.
        target: String,
        /// Rerun's message.
        reason: String,
    },
    /// A live camera failed (not found, would not start, stopped delivering); `device` names it.
    #[error("{device}: {reason}")]
    Device {
        /// The device (e.g. `Kinect v2 <serial>`, or the library when no device was named).
        device: String,
        /// What went wrong.
        reason: String,
    },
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
