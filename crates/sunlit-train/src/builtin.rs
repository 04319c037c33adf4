//! Models trained by Sunlit and shipped with it.

use crate::model::SunlitModel;
use crate::Result;

/// Names of the models shipped here.
pub const NAMES: [&str; 0] = [];

/// A shipped model by name; `Ok(None)` for names this crate does not ship.
pub fn model(name: &str) -> Result<Option<SunlitModel>> {
    let _ = name;
    Ok(None)
}
