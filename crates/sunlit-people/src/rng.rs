//! RANSAC's generator: Sunlit's one seeded generator, so a seed gives the same plane everywhere.

pub(crate) use sunlit_core::rng::SplitMix64;
