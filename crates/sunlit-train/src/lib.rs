//! Training HOG + linear SVM people detectors, kept out of `sunlit-hog` so the detector stays lean.
//!
//! Code map:
//! - [`train`]: the training run (split, positives, random negatives, hard-negative mining, validation).
//! - [`svm`]: linear SVM by dual coordinate descent (liblinear's solver), hinge and squared hinge.
//! - [`features`]: the [`features::WindowFeatures`] trait training needs; [`hog`] implements it with `sunlit-hog`.
//! - [`data`]: positive / random negative windows; [`split`]: train/validation split by source image.
//! - [`metrics`]: DET curve, miss rate at a FPPW, F1 on whole images; [`scenes`]: validation scenes.
//! - [`model`]: Sunlit's JSON model file (OpenCV YAML export via `sunlit_hog::Model`).
//! - [`augment`]: transformed copies of an image set (the hook of `sunlit train --augment lighting`).
//! - [`rng`]: the seeded generator every random choice goes through (same seed, same model bytes).
//!
//! No IO, nothing printed: images come in decoded, progress goes out through a callback.

pub mod augment;
pub mod data;
mod error;
pub mod features;
pub mod hog;
pub mod metrics;
pub mod model;
pub mod rng;
pub mod scenes;
pub mod split;
pub mod svm;
pub mod train;

pub use error::{Result, TrainError};
