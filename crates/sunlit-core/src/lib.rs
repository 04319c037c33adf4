//! Sunlit's vocabulary: typed images (owned, and borrowed as [`ImageView`]), boxes, detections and frames.
//!
//! Every other crate speaks these types. This crate does no IO, prints nothing and
//! depends on nothing heavier than `serde` and `thiserror`. It also holds what every crate shares: the seeded
//! generator ([`rng`]), the SIMD dispatch ([`simd`]) and [`Limits`] (the caps on what one input may cost).
//!
//! ```
//! use sunlit_core::{Image, DepthMm};
//! let depth = Image::<DepthMm>::from_vec(2, 1, vec![1500, 0]).unwrap();
//! assert_eq!(depth.get(0, 0), Some(1500));
//! assert!(Image::<DepthMm>::from_vec(2, 2, vec![1, 2, 3]).is_err());
//! ```

mod assignment;
mod error;
mod frame;
mod geometry;
mod image;
pub mod limits;
pub mod rng;
pub mod simd;
mod view;

pub use assignment::{assign, assign_sparse};
pub use error::CoreError;
pub use frame::{Frame, Modality};
pub use geometry::{BBox, Detection};
pub use image::{DepthM, DepthMm, Gray8, GrayF32, Image, Ir16, Pixel, Rgb8};
pub use limits::{Limit, LimitExceeded, Limits};
pub use view::ImageView;

/// Result alias for this crate.
pub type Result<T, E = CoreError> = std::result::Result<T, E>;
