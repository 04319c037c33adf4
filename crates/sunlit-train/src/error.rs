use thiserror::Error;

/// Errors of training and evaluation: every bad input is one of these, never a panic.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TrainError {
    /// An option outside its allowed range (name of the option and why).
    #[error("invalid {field}: {reason}")]
    Invalid {
        /// The option's name.
        field: &'static str,
        /// Why its value is refused.
        reason: String,
    },
    /// A set that must not be empty is.
    #[error("{what} is empty{hint}")]
    Empty {
        /// Which set.
        what: &'static str,
        /// What to check, with a leading space and in parentheses (may be empty).
        hint: String,
    },
    /// The training data holds only one class.
    #[error("training needs both classes: {positives} positive and {negatives} negative samples")]
    OneClass {
        /// Positive samples.
        positives: usize,
        /// Negative samples.
        negatives: usize,
    },
    /// A feature vector of the wrong length.
    #[error("{what}: feature vector has {actual} values, expected {expected}")]
    Dimension {
        /// Which vector.
        what: &'static str,
        /// Length the model or set needs.
        expected: usize,
        /// Length given.
        actual: usize,
    },
    /// An image too small for the detector window.
    #[error(
        "{what}: image {width}x{height} is smaller than the {window_width}x{window_height} window"
    )]
    TooSmall {
        /// Which image (its name).
        what: String,
        /// Image width, pixels.
        width: usize,
        /// Image height, pixels.
        height: usize,
        /// Window width, pixels.
        window_width: usize,
        /// Window height, pixels.
        window_height: usize,
    },
    /// A non-finite value in the data.
    #[error("{what}: non-finite value at index {index}")]
    NonFinite {
        /// Which data.
        what: &'static str,
        /// Position of the value.
        index: usize,
    },
    /// A model file that does not parse or does not describe a usable model.
    #[error("model: {field}: {reason}")]
    Model {
        /// The field of the model file.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// Features could not be computed (message from the feature extractor).
    #[error("features: {0}")]
    Features(String),
    /// An image size disagreement reported by sunlit-core.
    #[error(transparent)]
    Core(#[from] sunlit_core::CoreError),
}

/// Result alias for this crate.
pub type Result<T, E = TrainError> = std::result::Result<T, E>;
