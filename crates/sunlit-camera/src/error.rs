use thiserror::Error;

/// Errors of camera models and calibration parsing. `field` names the offending key, e.g. `calib_color.yaml: cameraMatrix`.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CameraError {
    /// A parameter has a value no camera can have (zero focal length, NaN, non-orthonormal rotation, ...).
    #[error("invalid calibration field `{field}`: {reason}")]
    InvalidParameter {
        /// The offending key (prefixed with the file's role by [`CameraError::in_role`]).
        field: String,
        /// Why the value is refused.
        reason: String,
    },
    /// A required key is absent.
    #[error("missing calibration field `{field}`")]
    MissingField {
        /// The absent key (prefixed with the file's role by [`CameraError::in_role`]).
        field: String,
    },
    /// The text could not be parsed.
    #[error("cannot parse {format} at line {line}: {reason}")]
    Parse {
        /// The format or file role being read (`YAML`, `XML`, `CameraInfo`, `calib_color.yaml`, ...).
        format: &'static str,
        /// 1-based line of the error (0 when no line applies).
        line: usize,
        /// The parser's message.
        reason: String,
    },
    /// An image disagrees with the size the calibration was made for.
    #[error("{what}: image is {actual_width}x{actual_height} but the calibration is for {expected_width}x{expected_height}")]
    ImageSize {
        /// Which image.
        what: String,
        /// Width the calibration is for, pixels.
        expected_width: usize,
        /// Height the calibration is for, pixels.
        expected_height: usize,
        /// Width of the image, pixels.
        actual_width: usize,
        /// Height of the image, pixels.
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
