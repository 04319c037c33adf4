use thiserror::Error;

/// Every way the HOG crate can refuse its input. Parsers name the field (and line where one exists).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum HogError {
    /// A parameter outside its allowed range.
    #[error("invalid {field}: {reason}")]
    InvalidParam { field: &'static str, reason: String },
    /// The image cannot hold one detection window.
    #[error("{what}: image {width}x{height} is smaller than the {win_width}x{win_height} window")]
    ImageTooSmall {
        what: &'static str,
        width: usize,
        height: usize,
        win_width: usize,
        win_height: usize,
    },
    /// An image with no pixels.
    #[error("{what}: image is empty")]
    EmptyImage { what: &'static str },
    /// The model's weight count does not fit its window geometry.
    #[error("model has {actual} weights but the {win_width}x{win_height} window geometry needs {expected} (or {expected} + 1 with the bias)")]
    ModelLength {
        actual: usize,
        expected: usize,
        win_width: usize,
        win_height: usize,
    },
    /// A non-finite number in a model.
    #[error("model value {index} ({field}) is not finite: {value}")]
    NonFinite {
        field: &'static str,
        index: usize,
        value: f32,
    },
    /// A text model file that cannot be read.
    #[error("model parse error at line {line}, {field}: {reason}")]
    Parse {
        line: usize,
        field: String,
        reason: String,
    },
    /// A requested field is missing from a model file.
    #[error("model file lacks the field `{field}`")]
    MissingField { field: &'static str },
    /// A built-in model name that does not exist.
    #[error("unknown built-in model `{name}` (known: {known})")]
    UnknownModel { name: String, known: String },
    /// A window position that is not on the block grid of a feature map.
    #[error(
        "window at ({x}, {y}) is not inside the feature map or not on its {step_x}x{step_y} grid"
    )]
    WindowOutside {
        x: usize,
        y: usize,
        step_x: usize,
        step_y: usize,
    },
}

/// Result alias for this crate.
pub type Result<T, E = HogError> = std::result::Result<T, E>;
