use thiserror::Error;

/// Errors of the depth people detector: only contract violations (a spec out of range, an image that does not
/// match the camera). What the depth itself does not allow is a [`crate::DepthStatus`], never an error.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DepthError {
    /// An option outside its allowed range (field name and why), caught when the spec is built.
    #[error("invalid {field}: {reason}")]
    InvalidSpec {
        /// The option's name.
        field: &'static str,
        /// Why it was refused.
        reason: String,
    },
    /// The depth image disagrees with the camera the detector was built for.
    #[error("depth image is {actual_width}x{actual_height} but the camera is {expected_width}x{expected_height}")]
    ImageSize {
        /// The camera's width, pixels.
        expected_width: usize,
        /// The camera's height, pixels.
        expected_height: usize,
        /// The image's width, pixels.
        actual_width: usize,
        /// The image's height, pixels.
        actual_height: usize,
    },
    /// The camera cannot be used (its grid is too small for the sampling stride).
    #[error("camera: {reason}")]
    Camera {
        /// Why.
        reason: String,
    },
}

pub(crate) fn spec(field: &'static str, reason: impl Into<String>) -> DepthError {
    DepthError::InvalidSpec {
        field,
        reason: reason.into(),
    }
}

/// Checks that `value` is finite and inside `[lo, hi]`.
pub(crate) fn check_range(
    field: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
) -> Result<f64, DepthError> {
    if !value.is_finite() || value < lo || value > hi {
        return Err(spec(
            field,
            format!("must be finite and in [{lo}, {hi}], got {value}"),
        ));
    }
    Ok(value)
}
