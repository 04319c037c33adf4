use thiserror::Error;

/// Every way the HOG crate can refuse its input. Parsers name the field (and line where one exists).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum HogError {
    /// A parameter outside its allowed range.
    #[error("invalid {field}: {reason}")]
    InvalidParam {
        /// The parameter's name.
        field: &'static str,
        /// Why its value is refused.
        reason: String,
    },
    /// The image cannot hold one detection window.
    #[error("{what}: image {width}x{height} is smaller than the {win_width}x{win_height} window")]
    ImageTooSmall {
        /// Which image.
        what: &'static str,
        /// Image width, pixels.
        width: usize,
        /// Image height, pixels.
        height: usize,
        /// Window width, pixels.
        win_width: usize,
        /// Window height, pixels.
        win_height: usize,
    },
    /// An image with no pixels.
    #[error("{what}: image is empty")]
    EmptyImage {
        /// Which image.
        what: &'static str,
    },
    /// The model's weight count does not fit its window geometry.
    #[error("model has {actual} weights but the {win_width}x{win_height} window geometry needs {expected} (or {expected} + 1 with the bias)")]
    ModelLength {
        /// Weights given.
        actual: usize,
        /// Descriptor length of the window geometry.
        expected: usize,
        /// Window width, pixels.
        win_width: usize,
        /// Window height, pixels.
        win_height: usize,
    },
    /// A non-finite number in a model.
    #[error("model value {index} ({field}) is not finite: {value}")]
    NonFinite {
        /// `weight` or `bias`.
        field: &'static str,
        /// Position of the value in the model's vector (the bias comes after the weights).
        index: usize,
        /// The value (NaN or infinite).
        value: f32,
    },
    /// A text model file that cannot be read.
    #[error("model parse error at line {line}, {field}: {reason}")]
    Parse {
        /// 1-based line (0 when the format has no lines to point at).
        line: usize,
        /// The field being read.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A requested field is missing from a model file.
    #[error("model file lacks the field `{field}`")]
    MissingField {
        /// The field's name.
        field: &'static str,
    },
    /// A built-in model name that does not exist.
    #[error("unknown built-in model `{name}` (known: {known})")]
    UnknownModel {
        /// The name asked for.
        name: String,
        /// The built-in names, comma-separated.
        known: String,
    },
    /// A window position that is not on the block grid of a feature map.
    #[error(
        "window at ({x}, {y}) is not inside the feature map or not on its {step_x}x{step_y} grid"
    )]
    WindowOutside {
        /// Window left edge in the feature map's image, pixels.
        x: usize,
        /// Window top edge, pixels.
        y: usize,
        /// The map's horizontal grid step, pixels.
        step_x: usize,
        /// The map's vertical grid step, pixels.
        step_y: usize,
    },
}

/// Result alias for this crate.
pub type Result<T, E = HogError> = std::result::Result<T, E>;
