//! Training HOG + linear SVM people detectors, kept out of `sunlit-hog` so the detector stays lean.
//!
//! Code map:
//! - [`svm`]: linear SVM by dual coordinate descent (liblinear's solver), hinge and squared hinge.
//! - [`split`]: train/validation split by source image.
//! - [`rng`]: the seeded generator every random choice goes through (same seed, same model bytes).
//!
//! No IO, nothing printed: images come in decoded, progress goes out through a callback.

mod error;
pub mod rng;
pub mod split;
pub mod svm;

pub use error::{Result, TrainError};
