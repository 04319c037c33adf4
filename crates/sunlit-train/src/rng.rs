//! Training's generator: Sunlit's one seeded generator (SplitMix64), so the same seed gives the same model bytes on
//! every platform.

pub use sunlit_core::rng::SplitMix64;
