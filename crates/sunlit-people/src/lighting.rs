//! The lighting measure fusion weighs colour against IR by: `sunlit-light`'s per-frame analysis (exposure,
//! noise, clipped / crushed shares, glare regions → condition → weights), re-exported so the people stage keeps
//! one name for it. There is no second lighting measure.

pub use sunlit_light::{
    GlareRegion, LightError, LightingCondition, LightingOptions, LightingSpec, LightingStats,
    ModalityWeights,
};
