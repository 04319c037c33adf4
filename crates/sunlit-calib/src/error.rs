use thiserror::Error;

/// Errors of board detection and calibration. Each says what went wrong and, where it helps, what to capture instead.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CalibError {
    /// An option or input value is out of range.
    #[error("invalid `{field}`: {reason}")]
    Invalid {
        /// The option or input.
        field: &'static str,
        /// Why its value is refused.
        reason: String,
    },
    /// No complete board of the expected size was found in an image.
    #[error("board not found: {reason}")]
    BoardNotFound {
        /// What the detector saw instead.
        reason: String,
    },
    /// Fewer usable views than the estimation needs.
    #[error("too few views: {found} usable, at least {needed} needed; capture more images with the whole board visible")]
    TooFewViews {
        /// Usable views given.
        found: usize,
        /// Views the estimation needs.
        needed: usize,
    },
    /// The views do not constrain the camera (e.g. all boards parallel).
    #[error("degenerate views: {reason}")]
    Degenerate {
        /// Why the views do not constrain the camera.
        reason: String,
    },
    /// Two lists that must pair up differ in length.
    #[error(
        "mismatched {what}: {left} vs {right}; every colour image needs its synchronised IR image"
    )]
    Mismatch {
        /// Which lists.
        what: &'static str,
        /// Length of the first.
        left: usize,
        /// Length of the second.
        right: usize,
    },
    /// The optimisation produced a camera the model rejects (non-finite or non-positive focal length).
    #[error("calibration diverged: {reason}")]
    Diverged {
        /// What went wrong, and what to check.
        reason: String,
    },
}

pub(crate) fn invalid(field: &'static str, reason: impl Into<String>) -> CalibError {
    CalibError::Invalid {
        field,
        reason: reason.into(),
    }
}
