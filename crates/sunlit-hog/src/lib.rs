//! OpenCV-compatible HOG descriptor, linear SVM models, multi-scale detection, grouping and IR mapping.
//!
//! Code map:
//! - `params`: [`HogParams`] (OpenCV's `HOGDescriptor` fields) validated into [`HogSpec`].
//! - `features`: gradients, binning and normalised block histograms for a whole level ([`BlockMap`]).
//! - `descriptor`: descriptor entry points (`compute_gray`, `block_map_rgb`, ...).
//! - `model`: [`Model`] (weights, bias, window, person box); OpenCV YAML/XML and plain text; built-ins.
//! - `storage`: tolerant OpenCV FileStorage YAML/XML leaf reader.
//! - `simd`: runtime AVX2 dispatch of the hot loops.
//!
//! Algorithm crate: no IO, prints nothing; every bad input is a [`HogError`].

mod descriptor;
mod error;
mod features;
mod model;
mod params;
mod simd;
mod storage;

pub use error::{HogError, Result};
pub use features::BlockMap;
pub use model::{default_person_box, Model};
pub use params::{HogParams, HogSpec};
