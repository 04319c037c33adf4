use crate::{DepthMm, Image, Ir16, Rgb8};
use serde::{Deserialize, Serialize};

/// Which sensor an image or detection comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Modality {
    /// The RGB camera.
    Color,
    /// The ToF camera's infrared amplitude image (same grid as its depth).
    Ir,
}

impl Modality {
    /// The lowercase name used in files and on the command line (`"color"`, `"ir"`), as serde writes it.
    pub fn as_str(&self) -> &'static str {
        match self {
            Modality::Color => "color",
            Modality::Ir => "ir",
        }
    }
}

/// One RGB-D(-IR) frame: the streams that were paired at `timestamp_ns`.
///
/// Depth and IR share the ToF camera's pixel grid; colour has its own.
#[derive(Debug, Clone, Default)]
pub struct Frame {
    /// Index of the frame in its recording (0-based).
    pub index: usize,
    /// Capture time in nanoseconds (of the reference stream).
    pub timestamp_ns: u64,
    /// The colour image, on the colour camera's grid; `None` when the recording has no colour stream.
    pub color: Option<Image<Rgb8>>,
    /// The depth image in millimetres on the ToF grid (0 = no measurement); `None` without a depth stream.
    pub depth_mm: Option<Image<DepthMm>>,
    /// The ToF infrared amplitude image on the depth grid; `None` without an IR stream.
    pub ir: Option<Image<Ir16>>,
}
