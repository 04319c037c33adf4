//! The simulation's generator: Sunlit's one seeded generator, so a seed names an image.

use sunlit_core::rng::SplitMix64;

/// The stream of `seed` for use `tag` (the simulation's own tag mixing, so its images stay what they were).
pub(crate) fn rng(seed: u64, tag: u64) -> SplitMix64 {
    SplitMix64::derive_with(seed, tag, 0x9E37_79B9_7F4A_7C15)
}
