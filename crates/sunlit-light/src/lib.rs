//! Lighting: simulate it, measure it, adapt to it.
//!
//! The paper's question was how people detection survives outdoor light: darkness kills colour recall, light
//! aimed into the lens multiplies false positives, infrared holds up. This crate makes that measurable for any
//! camera and acts on it. No IO, nothing printed.
//!
//! Code map:
//! - [`simulate`](simulate()) / [`apply`] / [`Degradation`]: a clean image under [`SimCondition`]s (dark, dusk,
//!   diffuse, direct light into the lens, overexposed, backlit), seeded; [`render_ir`] for the IR path. This is
//!   degradation model A.
//! - [`capture`] / [`CameraShot`]: model B, written apart from A: the same conditions through a camera's lens,
//!   auto-exposure, Bayer sensor and ISP, down to JPEG. [`SimModel`] picks one; tune on one, score on the other.
//! - [`LightingStats::measure`]: exposure, noise, clipped / crushed shares, glare regions; [`LightingSpec`]
//!   turns them into a [`LightingCondition`] and [`ModalityWeights`] (the measure `sunlit-people` fuses by).
//! - [`adapt`](mod@adapt): integer denoising to 12-bit luma, tone curves ([`Tone`]).
//! - [`AdaptiveDetector`] (feature `detector`, on by default): the analysis, then what it calls for around
//!   `sunlit_hog::Detector`, each measure switchable in [`AdaptiveOptions`].
//!
//! ```
//! use sunlit_core::{Image, Rgb8};
//! use sunlit_light::{simulate, LightingSpec, LightingStats, LightingCondition, SimCondition};
//! let scene = Image::<Rgb8>::from_vec(64, 48, (0..64 * 48 * 3).map(|i| (i % 200) as u8 + 30).collect()).unwrap();
//! let night = simulate(&scene, SimCondition::Dark, 1).unwrap();
//! let s = LightingStats::measure(&night).unwrap();
//! assert_eq!(LightingSpec::default().classify(&s), LightingCondition::Dark);
//! ```

pub mod adapt;
mod analysis;
mod camera;
mod color;
#[cfg(feature = "detector")]
mod detect;
mod error;
mod jpeg;
mod rng;
mod simulate;

pub use adapt::Tone;
pub use analysis::{
    GlareRegion, LightingCondition, LightingOptions, LightingSpec, LightingStats, ModalityWeights,
};
pub use camera::{capture, capture_with, CameraShot, Ghost, LightSource, SimModel, Sky};
#[cfg(feature = "detector")]
pub use detect::{AdaptiveDetector, AdaptiveOptions, AdaptiveResult};
pub use error::LightError;
pub use simulate::{
    apply, apply_with_subjects, render_ir, simulate, simulate_with_subjects, Degradation,
    SimCondition, Sun,
};
