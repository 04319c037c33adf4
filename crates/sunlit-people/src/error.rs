use thiserror::Error;

/// Errors of the people stage. Bad input is reported here, never by a panic.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PeopleError {
    /// An option outside its allowed range (field name and why), caught when a spec is built.
    #[error("invalid {field}: {reason}")]
    InvalidSpec {
        /// The option's name.
        field: &'static str,
        /// Why its value is refused.
        reason: String,
    },
    /// An image disagrees with the camera it is used with.
    #[error("{what}: image is {actual_width}x{actual_height} but the camera is {expected_width}x{expected_height}")]
    ImageSize {
        /// Which image.
        what: &'static str,
        /// The camera's width, pixels.
        expected_width: usize,
        /// The camera's height, pixels.
        expected_height: usize,
        /// The image's width, pixels.
        actual_width: usize,
        /// The image's height, pixels.
        actual_height: usize,
    },
    /// An input value that no caller should pass (NaN position, non-positive covariance, ...).
    #[error("invalid input {field}: {reason}")]
    InvalidInput {
        /// The offending input.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// Frames must arrive in time order.
    #[error("timestamp {timestamp_ns} ns is before the previous update at {previous_ns} ns")]
    TimestampBackwards {
        /// Time of the previous update, nanoseconds.
        previous_ns: u64,
        /// Time of this one, nanoseconds (earlier).
        timestamp_ns: u64,
    },
    /// Not enough usable depth to estimate the ground plane.
    #[error("ground plane: {reason}")]
    NoGroundPlane {
        /// Why no plane qualified (too few points, too few inliers, ...).
        reason: String,
    },
}

impl From<sunlit_core::CoreError> for PeopleError {
    fn from(e: sunlit_core::CoreError) -> Self {
        match e {
            sunlit_core::CoreError::Invalid { field, reason } => {
                PeopleError::InvalidInput { field, reason }
            }
            other => PeopleError::InvalidInput {
                field: "input",
                reason: other.to_string(),
            },
        }
    }
}

pub(crate) fn spec(field: &'static str, reason: impl Into<String>) -> PeopleError {
    PeopleError::InvalidSpec {
        field,
        reason: reason.into(),
    }
}

pub(crate) fn input(field: &'static str, reason: impl Into<String>) -> PeopleError {
    PeopleError::InvalidInput {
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
) -> Result<f64, PeopleError> {
    if !value.is_finite() || value < lo || value > hi {
        return Err(spec(
            field,
            format!("must be finite and in [{lo}, {hi}], got {value}"),
        ));
    }
    Ok(value)
}

pub(crate) fn check_image<P: sunlit_core::Pixel>(
    what: &'static str,
    image: &sunlit_core::Image<P>,
    width: usize,
    height: usize,
) -> Result<(), PeopleError> {
    if image.width() != width || image.height() != height {
        return Err(PeopleError::ImageSize {
            what,
            expected_width: width,
            expected_height: height,
            actual_width: image.width(),
            actual_height: image.height(),
        });
    }
    Ok(())
}
