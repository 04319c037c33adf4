use thiserror::Error;

/// Errors of the core types: every size or type disagreement is one of these, never a panic.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum CoreError {
    /// A buffer does not hold `width * height * channels` values.
    #[error("buffer of {actual} values does not fit a {width}x{height} image with {channels} channel(s) (needs {expected})")]
    BufferLength {
        /// Image width in pixels.
        width: usize,
        /// Image height in pixels.
        height: usize,
        /// Channel values per pixel.
        channels: usize,
        /// Values the image needs (`width * height * channels`).
        expected: usize,
        /// Values the buffer holds.
        actual: usize,
    },
    /// Two images that must share a size do not.
    #[error("{what}: size {actual_width}x{actual_height} disagrees with the expected {expected_width}x{expected_height}")]
    SizeMismatch {
        /// Which image (or pair of images) disagrees.
        what: &'static str,
        /// Width required, in pixels.
        expected_width: usize,
        /// Height required, in pixels.
        expected_height: usize,
        /// Width found, in pixels.
        actual_width: usize,
        /// Height found, in pixels.
        actual_height: usize,
    },
    /// An image with no pixels where one is needed.
    #[error("{what}: image is empty (0 pixels)")]
    Empty {
        /// Which image is empty.
        what: &'static str,
    },
    /// A value outside its allowed range (name of the field and why).
    #[error("invalid {field}: {reason}")]
    Invalid {
        /// Name of the offending field or argument.
        field: &'static str,
        /// Why its value is refused.
        reason: String,
    },
    /// One of the [`crate::Limits`] was exceeded.
    #[error(transparent)]
    Limit(#[from] crate::LimitExceeded),
}
