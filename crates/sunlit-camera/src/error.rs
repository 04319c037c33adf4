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
    Parse {
        format: &'static str,
        line: usize,
        reason: String,
    },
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
    CameraError::InvalidParameter {
        field: field.into(),
        reason: reason.into(),
    }
}

impl CameraError {
    /// The same error located in a file role: fields become `"{role}: {field}"` and parse errors name the role
    /// (e.g. `calib_color.yaml`) as their format.
    pub fn in_role(self, role: &'static str) -> Self {
        match self {
            Self::InvalidParameter { field, reason } => Self::InvalidParameter {
                field: format!("{role}: {field}"),
                reason,
            },
            Self::MissingField { field } => Self::MissingField {
                field: format!("{role}: {field}"),
            },
            Self::Parse { line, reason, .. } => Self::Parse {
                format: role,
                line,
                reason,
            },
            Self::ImageSize {
                what,
                expected_width,
                expected_height,
                actual_width,
                actual_height,
            } => Self::ImageSize {
                what: format!("{role}: {what}"),
                expected_width,
                expected_height,
                actual_width,
                actual_height,
            },
        }
    }

    /// Prefixes the field of an [`CameraError::InvalidParameter`] with `prefix.` (`camera` + `fx` → `camera.fx`).
    pub(crate) fn under_dot(self, prefix: &str) -> Self {
        match self {
            Self::InvalidParameter { field, reason } => Self::InvalidParameter {
                field: format!("{prefix}.{field}"),
                reason,
            },
            other => other,
        }
    }

    /// Prefixes the field of an [`CameraError::InvalidParameter`] / [`CameraError::MissingField`] with `prefix`
    /// (`"cameraMatrix"` + `"fx"` → `"cameraMatrix (fx)"`).
    pub(crate) fn under(self, prefix: &str) -> Self {
        match self {
            Self::InvalidParameter { field, reason } => Self::InvalidParameter {
                field: format!("{prefix} ({field})"),
                reason,
            },
            Self::MissingField { field } => Self::MissingField {
                field: format!("{prefix} ({field})"),
            },
            other => other,
        }
    }
}

pub(crate) fn missing(field: impl Into<String>) -> CameraError {
    CameraError::MissingField {
        field: field.into(),
    }
}
