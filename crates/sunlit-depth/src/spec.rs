//! The detector's options and their checks, in one place.

use serde::{Deserialize, Serialize};
use sunlit_people::{DepthNoise, GroundFitSpec};

use crate::error::{check_range, spec};
use crate::DepthError;

/// Options as a user gives them (every field has a default; unknown keys are an error when read from a file).
/// Validate once with [`DepthDetectorSpec::new`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DepthDetectorOptions {
    /// Use every `stride`-th pixel in both directions (1–8; 2 on a 512x424 ToF frame).
    pub stride: usize,
    /// Depths nearer than this are the robot's own parts or something on the lens, never people (metres).
    pub min_range_m: f64,
    /// Depths beyond this are ignored (metres).
    pub max_range_m: f64,
    /// Standing height of the people to find (metres; children from 0.9).
    pub min_height_m: f64,
    /// Tallest standing height accepted (metres).
    pub max_height_m: f64,
    /// Width across the line of sight of what is seen of a person (metres).
    pub min_width_m: f64,
    /// Widest accepted (metres).
    pub max_width_m: f64,
    /// Points up to this high (plus twice the depth noise there) are ground (metres).
    pub ground_band_m: f64,
    /// Side of the ground grid's cells (metres).
    pub cell_m: f64,
    /// Two heads closer than this on the ground are one person (metres).
    pub head_separation_m: f64,
    /// Points farther than this from every head, on the ground, belong to no one (metres).
    pub body_radius_m: f64,
    /// Straight, flat, upright surfaces at least this long are walls, and removed before people are looked for.
    pub min_wall_m: f64,
    /// Candidates below this confidence are not reported.
    pub min_confidence: f64,
    /// The sensor's per-pixel depth noise.
    pub noise: DepthNoise,
    /// Refit a given ground plane to the floor it finds in each frame (PCL does the same).
    pub refine_ground: bool,
    /// RANSAC when no plane is given or the given one disagrees with the depth.
    pub ground_fit: GroundFitSpec,
}

impl Default for DepthDetectorOptions {
    fn default() -> Self {
        Self {
            stride: 2,
            min_range_m: 0.45,
            max_range_m: 8.5,
            min_height_m: 0.9,
            max_height_m: 2.3,
            min_width_m: 0.14,
            max_width_m: 1.2,
            ground_band_m: 0.1,
            cell_m: 0.05,
            head_separation_m: 0.3,
            body_radius_m: 0.45,
            min_wall_m: 1.8,
            min_confidence: 0.3,
            noise: DepthNoise::new(0.003, 0.0015, 3.0).unwrap_or_default(),
            refine_ground: true,
            ground_fit: GroundFitSpec::default(),
        }
    }
}

/// Validated [`DepthDetectorOptions`]: a spec cannot hold a NaN, an inverted range or a zero stride.
///
/// ```
/// use sunlit_depth::{DepthDetectorOptions, DepthDetectorSpec};
/// let spec = DepthDetectorSpec::new(DepthDetectorOptions { min_height_m: 1.0, ..Default::default() }).unwrap();
/// assert_eq!(spec.options().min_height_m, 1.0);
/// assert!(DepthDetectorSpec::new(DepthDetectorOptions { stride: 0, ..Default::default() }).is_err());
/// assert!(DepthDetectorSpec::new(DepthDetectorOptions { max_height_m: 0.5, ..Default::default() }).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct DepthDetectorSpec(DepthDetectorOptions);

impl DepthDetectorSpec {
    /// Validates `o`: every option finite and in its range, the ranges ordered; errors name the field.
    pub fn new(o: DepthDetectorOptions) -> Result<Self, DepthError> {
        if !(1..=8).contains(&o.stride) {
            return Err(spec("stride", format!("{} must be in 1..=8", o.stride)));
        }
        check_range("min_range_m", o.min_range_m, 0.0, 5.0)?;
        check_range("max_range_m", o.max_range_m, 0.5, 50.0)?;
        if o.max_range_m <= o.min_range_m + 0.5 {
            return Err(spec(
                "max_range_m",
                "must exceed min_range_m by at least 0.5 m",
            ));
        }
        check_range("min_height_m", o.min_height_m, 0.3, 2.5)?;
        check_range("max_height_m", o.max_height_m, 0.5, 3.5)?;
        if o.max_height_m <= o.min_height_m {
            return Err(spec("max_height_m", "must exceed min_height_m"));
        }
        check_range("min_width_m", o.min_width_m, 0.02, 1.0)?;
        check_range("max_width_m", o.max_width_m, 0.1, 5.0)?;
        if o.max_width_m <= o.min_width_m {
            return Err(spec("max_width_m", "must exceed min_width_m"));
        }
        check_range("ground_band_m", o.ground_band_m, 0.01, 0.5)?;
        check_range("cell_m", o.cell_m, 0.01, 0.3)?;
        check_range("head_separation_m", o.head_separation_m, 0.05, 2.0)?;
        check_range("body_radius_m", o.body_radius_m, 0.1, 2.0)?;
        check_range("min_wall_m", o.min_wall_m, 0.3, 50.0)?;
        check_range("min_confidence", o.min_confidence, 0.0, 1.0)?;
        // Re-check a deserialised noise model (its fields bypass `DepthNoise::new`).
        let n = o.noise;
        DepthNoise::new(
            n.sigma_z(0.0),
            n.sigma_z(1.0) - n.sigma_z(0.0),
            n.pixel_sigma(),
        )
        .map_err(|e| spec("noise", e.to_string()))?;
        let g = o.ground_fit;
        if g.stride == 0 || g.iterations == 0 {
            return Err(spec("ground_fit", "stride and iterations must be > 0"));
        }
        Ok(Self(o))
    }
    /// The validated options.
    pub fn options(&self) -> &DepthDetectorOptions {
        &self.0
    }
}
