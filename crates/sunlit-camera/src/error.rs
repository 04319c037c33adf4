use thiserror::Error;

/// Errors of camera models and calibration parsing. `field` names the offending key, e.g. `calib_color.yaml: cameraMatrix`.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CameraError {
    /// A parameter has a value no camera can have (zero focal length, NaN, non-orthonormal rotation, ...).
    #[error("invalid calibration field `{field}`: {reason}")]
    InvalidParameter { field: String, reason: String },
    /// A required key is absent.
    #[error("missing calibration field `{field}`")]
    MissingField { field: String },
    /// The text could not be parsed.
    #[error("cannot parse {format} at line {line}: {reason}")]
    Parse { format: &'static str, line: usize, reason: String },
    /// An image disagrees with the size the calibration was made for.
    #[error("{what}: image is {actual_width}x{actual_height} but the calibration is for {expected_width}x{expected_height}")]
    ImageSize {
        what: String,
        expected_width: usize,
        expected_height: usize,
        actual_width: usize,
        actual_height: usize,
    },
}

pub(crate) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> CameraError {
    CameraError::InvalidParameter { field: field.into(), reason: reason.into() }
}
