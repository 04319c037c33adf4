use thiserror::Error;

/// Errors of the core types: every size or type disagreement is one of these, never a panic.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum CoreError {
    /// A buffer does not hold `width * height * channels` values.
    #[error("buffer of {actual} values does not fit a {width}x{height} image with {channels} channel(s) (needs {expected})")]
    BufferLength {
        width: usize,
        height: usize,
        channels: usize,
        expected: usize,
        actual: usize,
    },
    /// Two images that must share a size do not.
    #[error("{what}: size {actual_width}x{actual_height} disagrees with the expected {expected_width}x{expected_height}")]
    SizeMismatch {
        what: &'static str,
        expected_width: usize,
        expected_height: usize,
        actual_width: usize,
        actual_height: usize,
    },
    /// An image with no pixels where one is needed.
    #[error("{what}: image is empty (0 pixels)")]
    Empty { what: &'static str },
    /// A value outside its allowed range (name of the field and why).
    #[error("invalid {field}: {reason}")]
    Invalid { field: &'static str, reason: String },
    /// One of the [`crate::Limits`] was exceeded.
    #[error(transparent)]
    Limit(#[from] crate::LimitExceeded),
}
