use sunlit_camera::CameraError;
use sunlit_core::CoreError;
use thiserror::Error;

/// Errors of registration, denoising, point clouds and the scene renderer. Bad input is one of these, never a panic.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum RegisterError {
    /// The calibration is unusable (zero focal length, non-finite value, non-orthonormal rotation, image size ...).
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// An image buffer or size disagreement.
    #[error(transparent)]
    Image(#[from] CoreError),
    /// An option outside its allowed range.
    #[error("invalid option `{field}`: {reason}")]
    InvalidOption {
        /// The option's name.
        field: &'static str,
        /// Why its value is refused.
        reason: String,
    },
    /// A scene object with impossible geometry.
    #[error("invalid scene object {index} (`{field}`): {reason}")]
    InvalidScene {
        /// Index of the object in the scene.
        index: usize,
        /// The offending parameter of the object.
        field: &'static str,
        /// Why it is refused.
        reason: String,
    },
    /// Joint-bilateral upsampling was asked for without the colour image that guides it.
    #[error("joint-bilateral upsampling needs the colour image as a guide")]
    MissingGuide,
    /// The writer given to a point-cloud encoder failed.
    #[error("writing {format}: {message}")]
    Write {
        /// The encoding being written (`PLY`, `PCD`).
        format: &'static str,
        /// The writer's error message.
        message: String,
    },
}

pub(crate) fn option(field: &'static str, reason: impl Into<String>) -> RegisterError {
    RegisterError::InvalidOption {
        field,
        reason: reason.into(),
    }
}
