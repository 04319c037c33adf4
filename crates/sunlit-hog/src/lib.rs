//! OpenCV-compatible HOG descriptor, linear SVM models, multi-scale detection, grouping and IR mapping.
//!
//! Code map:
//! - `params`: [`HogParams`] (OpenCV's `HOGDescriptor` fields) validated into [`HogSpec`].
//! - `features`: gradients, binning and normalised block histograms for a whole level ([`BlockMap`]).
//! - `descriptor`: descriptor entry points (`compute_gray`, `block_map_rgb`, ...).
//! - `model`: [`Model`] (weights, bias, window, person box); OpenCV YAML/XML and plain text; built-ins.
//! - [`model_file`]: Sunlit's JSON model file ([`ModelFile`]), which `sunlit train` writes.
//! - `storage`: tolerant OpenCV FileStorage YAML/XML leaf reader.
//! - `resize`: OpenCV `INTER_LINEAR_EXACT` fixed-point bilinear resize (pyramid levels).
//! - `detect`: [`DetectorSpec`], [`Detector`]: pyramid, per-level block maps, dense SVM correlation; scoring only
//!   around a known person box at its scale ([`Detector::score_around_rgb`], [`AroundSpec`]).
//! - `group`: groupRectangles, mean-shift, NMS.
//! - `ir`: [`IrMapping`] and [`ir_to_gray8`]: 16-bit infrared to 8-bit grey (percentiles + gamma).
//! - `simd`: runtime dispatch of the hot loops (AVX-512, AVX2+FMA, portable); `SUNLIT_SIMD=avx2|scalar` caps the
//!   level so the narrower paths can be tested and timed on a CPU that has more (`scripts/test.sh` does).
//!
//! Algorithm crate: no IO, prints nothing; every bad input is a [`HogError`].
//!
//! ```
//! use sunlit_core::{Image, Ir16};
//! use sunlit_hog::{ir_to_gray8, Detector, DetectorSpec, Grouping, IrMapping, Model};
//!
//! let model = Model::builtin("opencv-default").unwrap(); // or Model::from_opencv(&yaml_or_xml_text)
//! let spec = DetectorSpec::builder().hit_threshold(0.0).upscale(1.0).grouping(Grouping::default()).build().unwrap();
//! let det = Detector::new(model, spec).unwrap();
//! let ir = Image::<Ir16>::from_fn(512, 424, |x, y| ((x * 37 + y * 11) % 4000) as u16);
//! let people = det.detect_gray(&ir_to_gray8(&ir, &IrMapping::default())).unwrap();
//! for p in &people {
//!     assert!(p.score.is_finite() && p.window.w > 0.0); // boxes in input-image pixels
//! }
//! ```

mod descriptor;
mod detect;
mod error;
mod features;
mod group;
mod ir;
mod model;
pub mod model_file;
mod params;
mod resize;
mod simd;
mod storage;

pub use descriptor::{resize_linear_exact_gray, resize_linear_exact_rgb};
pub use detect::{
    pyramid_levels, AroundLevel, AroundScores, AroundSpec, Detector, DetectorSpec,
    DetectorSpecBuilder, Grouping, Level, RawHit, Roi, ScoreMap,
};
pub use error::{HogError, Result};
pub use features::BlockMap;
pub use ir::{ir_to_gray8, ir_to_gray8_view, IrMapping, IrRange};
pub use model::{default_person_box, Model};
pub use model_file::ModelFile;
pub use params::{HogParams, HogSpec};
