use thiserror::Error;

/// Errors of parsing annotations and validating evaluation options. Lines are 1-based.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EvalError {
    #[error("line {line}: field `{field}`: {reason}")]
    Field {
        line: usize,
        field: &'static str,
        reason: String,
    },
    #[error("line {line}: expected {expected} comma-separated fields, found {found}")]
    FieldCount {
        line: usize,
        expected: usize,
        found: usize,
    },
    #[error("line {line}: negative or zero box size {w} x {h}")]
    NegativeSize { line: usize, w: f64, h: f64 },
    #[error("line {line}: not valid JSON: {reason}")]
    Json { line: usize, reason: String },
    #[error("line {line}: XML: {reason}")]
    Xml { line: usize, reason: String },
    #[error("line {line}: frame {frame} is not in the ground truth")]
    UnknownFrame { line: usize, frame: String },
    #[error("line {line}: frame {frame} appears twice")]
    DuplicateFrame { line: usize, frame: String },
    #[error("cannot tell the format: {reason}")]
    UnknownFormat { reason: String },
    #[error("option `{field}`: {reason}")]
    Spec { field: &'static str, reason: String },
    #[error("{what}: {reason}")]
    Render { what: &'static str, reason: String },
    /// A file that holds nothing usable.
    #[error("no {what} in the file (empty, or only comments?)")]
    Empty { what: &'static str },
    /// One of the [`sunlit_core::Limits`] was exceeded.
    #[error(transparent)]
    Limit(sunlit_core::LimitExceeded),
    /// A limit was exceeded by one frame.
    #[error("frame {frame}: {source}")]
    FrameLimit {
        frame: u64,
        source: sunlit_core::LimitExceeded,
    },
    /// A frame holds more boxes than the limit allows.
    #[error("line {line}: {source}")]
    LineLimit {
        line: usize,
        source: sunlit_core::LimitExceeded,
    },
}

impl EvalError {
    /// The 1-based line the error refers to, when it refers to one.
    pub fn line(&self) -> Option<usize> {
        match self {
            EvalError::Field { line, .. }
            | EvalError::FieldCount { line, .. }
            | EvalError::NegativeSize { line, .. }
            | EvalError::Json { line, .. }
            | EvalError::Xml { line, .. }
            | EvalError::UnknownFrame { line, .. }
            | EvalError::DuplicateFrame { line, .. }
            | EvalError::LineLimit { line, .. } => Some(*line),
            _ => None,
        }
    }
}
