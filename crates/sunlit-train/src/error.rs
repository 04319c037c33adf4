use thiserror::Error;

/// Errors of training and evaluation: every bad input is one of these, never a panic.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TrainError {
    /// An option outside its allowed range (name of the option and why).
    #[error("invalid {field}: {reason}")]
    Invalid { field: &'static str, reason: String },
    /// A set that must not be empty is.
    #[error("{what} is empty{hint}")]
    Empty { what: &'static str, hint: String },
    /// The training data holds only one class.
    #[error("training needs both classes: {positives} positive and {negatives} negative samples")]
    OneClass { positives: usize, negatives: usize },
    /// A feature vector of the wrong length.
    #[error("{what}: feature vector has {actual} values, expected {expected}")]
    Dimension {
        what: &'static str,
        expected: usize,
        actual: usize,
    },
    /// An image too small for the detector window.
    #[error(
        "{what}: image {width}x{height} is smaller than the {window_width}x{window_height} window"
    )]
    TooSmall {
        what: String,
        width: usize,
        height: usize,
        window_width: usize,
        window_height: usize,
    },
    /// A non-finite value in the data.
    #[error("{what}: non-finite value at index {index}")]
    NonFinite { what: &'static str, index: usize },
    /// A model file that does not parse or does not describe a usable model.
    #[error("model: {field}: {reason}")]
    Model { field: String, reason: String },
    /// Features could not be computed (message from the feature extractor).
    #[error("features: {0}")]
    Features(String),
    /// An image size disagreement reported by sunlit-core.
    #[error(transparent)]
    Core(#[from] sunlit_core::CoreError),
}

/// Result alias for this crate.
pub type Result<T, E = TrainError> = std::result::Result<T, E>;
