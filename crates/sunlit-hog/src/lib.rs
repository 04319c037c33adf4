//! OpenCV-compatible HOG descriptor, linear SVM models, multi-scale detection, grouping and IR mapping.
//!
//! Code map:
//! - `params`: [`HogParams`] (OpenCV's `HOGDescriptor` fields) validated into [`HogSpec`].
//! - `features`: gradients, binning and normalised block histograms for a whole level ([`BlockMap`]).
//! - `descriptor`: descriptor entry points (`compute_gray`, `block_map_rgb`, ...).
//! - `simd`: runtime AVX2 dispatch of the hot loops.
//!
//! Algorithm crate: no IO, prints nothing; every bad input is a [`HogError`].

mod descriptor;
mod error;
mod features;
mod params;
mod simd;

pub use error::{HogError, Result};
pub use features::BlockMap;
pub use params::{HogParams, HogSpec};
