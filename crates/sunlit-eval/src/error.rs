use thiserror::Error;

/// Errors of parsing annotations and validating evaluation options. Lines are 1-based.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EvalError {
    /// A field whose value cannot be used.
    #[error("line {line}: field `{field}`: {reason}")]
    Field {
        /// 1-based line.
        line: usize,
        /// The field's name.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A comma-separated line with too few fields.
    #[error("line {line}: expected {expected} comma-separated fields, found {found}")]
    FieldCount {
        /// 1-based line.
        line: usize,
        /// Fields the format needs.
        expected: usize,
        /// Fields the line has.
        found: usize,
    },
    /// A box of zero or negative width or height.
    #[error("line {line}: negative or zero box size {w} x {h}")]
    NegativeSize {
        /// 1-based line.
        line: usize,
        /// The box's width, pixels.
        w: f64,
        /// The box's height, pixels.
        h: f64,
    },
    /// A JSON line that does not parse (or does not fit the record).
    #[error("line {line}: not valid JSON: {reason}")]
    Json {
        /// 1-based line.
        line: usize,
        /// The JSON parser's message.
        reason: String,
    },
    /// Malformed CVML XML.
    #[error("line {line}: XML: {reason}")]
    Xml {
        /// 1-based line.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A prediction frame that no ground-truth frame matches.
    #[error("line {line}: frame {frame} is not in the ground truth")]
    UnknownFrame {
        /// 1-based line of the prediction frame.
        line: usize,
        /// The frame as the file names it (number and/or image).
        frame: String,
    },
    /// Two frames with the same number or image.
    #[error("line {line}: frame {frame} appears twice")]
    DuplicateFrame {
        /// 1-based line of the second one.
        line: usize,
        /// The frame as the file names it.
        frame: String,
    },
    /// Text in none of the formats.
    #[error("cannot tell the format: {reason}")]
    UnknownFormat {
        /// What the first lines looked like.
        reason: String,
    },
    /// An evaluation option outside its range.
    #[error("option `{field}`: {reason}")]
    Spec {
        /// The option's name.
        field: &'static str,
        /// Why its value is refused.
        reason: String,
    },
    /// A plot could not be drawn.
    #[error("{what}: {reason}")]
    Render {
        /// What was being drawn.
        what: &'static str,
        /// The plotting library's message.
        reason: String,
    },
    /// A file that holds nothing usable.
    #[error("no {what} in the file (empty, or only comments?)")]
    Empty {
        /// What was looked for (`frames`, `conditions`, ...).
        what: &'static str,
    },
    /// One of the [`sunlit_core::Limits`] was exceeded.
    #[error(transparent)]
    Limit(sunlit_core::LimitExceeded),
    /// A limit was exceeded by one frame.
    #[error("frame {frame}: {source}")]
    FrameLimit {
        /// The frame number.
        frame: u64,
        /// Which limit, and by how much.
        source: sunlit_core::LimitExceeded,
    },
    /// A frame holds more boxes than the limit allows.
    #[error("line {line}: {source}")]
    LineLimit {
        /// 1-based line.
        line: usize,
        /// Which limit, and by how much.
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
