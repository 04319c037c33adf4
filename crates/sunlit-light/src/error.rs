use thiserror::Error;

/// Errors of the lighting crate: bad options (caught when a spec is built) and unusable images.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LightError {
    /// An option outside its allowed range.
    #[error("invalid {field}: {reason}")]
    InvalidSpec {
        /// The option's name.
        field: &'static str,
        /// Why its value is refused.
        reason: String,
    },
    /// An image that cannot be used (no pixels, sizes that disagree).
    #[error("{what}: {reason}")]
    InvalidImage {
        /// Which image.
        what: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// An unknown condition name.
    #[error("unknown lighting condition `{name}` (known: {known})")]
    UnknownCondition {
        /// The name given.
        name: String,
        /// The names known, comma-separated.
        known: String,
    },
    /// The detector refused the image or its options.
    #[cfg(feature = "detector")]
    #[error(transparent)]
    Hog(#[from] sunlit_hog::HogError),
}

pub(crate) fn check_range(field: &'static str, v: f64, lo: f64, hi: f64) -> Result<(), LightError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(LightError::InvalidSpec {
            field,
            reason: format!("{v} is not in {lo}..={hi}"),
        })
    }
}

pub(crate) fn nonempty(what: &'static str, w: usize, h: usize) -> Result<(), LightError> {
    if w == 0 || h == 0 {
        Err(LightError::InvalidImage {
            what,
            reason: "image has no pixels".into(),
        })
    } else {
        Ok(())
    }
}
