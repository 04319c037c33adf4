//! How well lit the colour image is, and how much to trust colour detections because of it.
//!
//! Cheap by design: at most ~65k pixels are sampled on a regular grid (every 6th pixel of a 1920x1080 frame), and
//! the noise estimate uses every other sample in both directions.

use crate::error::{check_range, input, spec};
use crate::PeopleError;
use serde::{Deserialize, Serialize};
use sunlit_core::{Image, Rgb8};

/// Luminance statistics of one colour frame. Luminance is BT.601 luma (0..=255).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LightingStats {
    pub mean_luminance: f64,
    /// Share of sampled pixels with luma ≥ 250 (clipped highlights).
    pub saturated_share: f64,
    /// Share of sampled pixels with luma ≤ 5.
    pub dark_share: f64,
    /// Noise σ of the luma (Immerkær's Laplacian-difference estimate, grey levels).
    pub noise_sigma: f64,
    /// Pixels sampled.
    pub samples: usize,
}

const MAX_SAMPLES: usize = 65_536;

fn luma(p: &[u8]) -> i32 {
    ((299 * p[0] as u32 + 587 * p[1] as u32 + 114 * p[2] as u32 + 500) / 1000) as i32
}

impl LightingStats {
    /// Measures `image` (errors only for an image with no pixels).
    ///
    /// ```
    /// use sunlit_core::{Image, Rgb8};
    /// use sunlit_people::{LightingCondition, LightingSpec, LightingStats};
    /// let night = Image::<Rgb8>::filled(640, 480, 3);
    /// let s = LightingStats::measure(&night).unwrap();
    /// assert_eq!((s.mean_luminance, s.dark_share), (3.0, 1.0));
    /// assert_eq!(LightingSpec::default().classify(&s), LightingCondition::Dark);
    /// ```
    pub fn measure(image: &Image<Rgb8>) -> Result<Self, PeopleError> {
        let (w, h) = image.size();
        if w == 0 || h == 0 {
            return Err(input("colour image for lighting", "image has no pixels"));
        }
        let stride = ((w * h) as f64 / MAX_SAMPLES as f64).sqrt().ceil().max(1.0) as usize;
        let data = image.as_slice();
        let at = |x: usize, y: usize| luma(&data[(y * w + x) * 3..(y * w + x) * 3 + 3]);
        let (mut n, mut sum, mut sat, mut dark) = (0usize, 0u64, 0usize, 0usize);
        let (mut lap_sum, mut lap_n) = (0u64, 0usize);
        for (iy, y) in (stride / 2..h).step_by(stride).enumerate() {
            for (ix, x) in (stride / 2..w).step_by(stride).enumerate() {
                let l = at(x, y);
                n += 1;
                sum += l as u64;
                sat += usize::from(l >= 250);
                dark += usize::from(l <= 5);
                // The noise estimate needs 9 pixels per sample: a quarter of the samples is plenty.
                if ix % 2 == 0 && iy % 2 == 0 && x >= 1 && y >= 1 && x + 1 < w && y + 1 < h {
                    // Immerkær's mask [1 -2 1; -2 4 -2; 1 -2 1]: blind to linear gradients, so it sees noise.
                    let v = at(x - 1, y - 1) - 2 * at(x, y - 1) + at(x + 1, y - 1)
                        - 2 * at(x - 1, y)
                        + 4 * l
                        - 2 * at(x + 1, y)
                        + at(x - 1, y + 1)
                        - 2 * at(x, y + 1)
                        + at(x + 1, y + 1);
                    lap_sum += v.unsigned_abs() as u64;
                    lap_n += 1;
                }
            }
        }
        let nf = n.max(1) as f64;
        let noise_sigma = if lap_n == 0 {
            0.0
        } else {
            (std::f64::consts::PI / 2.0).sqrt() / 6.0 * lap_sum as f64 / lap_n as f64
        };
        Ok(Self {
            mean_luminance: sum as f64 / nf,
            saturated_share: sat as f64 / nf,
            dark_share: dark as f64 / nf,
            noise_sigma,
            samples: n,
        })
    }
}

/// What the light does to the colour camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LightingCondition {
    /// Too little light: colour HOG sees noise.
    Dark,
    Normal,
    /// Some clipped highlights (sun in view, reflections): colour still usable, trusted less.
    Glare,
    /// Much of the image clipped: colour detections are not trusted.
    Overexposed,
}

/// How much each modality counts in a frame (0 = ignore, and no need to run its detector).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ModalityWeights {
    pub color: f64,
    pub ir: f64,
}

/// Thresholds for [`LightingCondition`] and the colour weight per condition (IR, actively lit, always weighs 1), as
/// read from a config file; validate with [`LightingSpec::new`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LightingOptions {
    /// Dark when the mean luma is below this ...
    pub dark_mean: f64,
    /// ... or more than this share is near-black.
    pub dark_share: f64,
    /// Overexposed when more than this share is clipped ...
    pub overexposed_share: f64,
    /// ... or the mean luma is above this.
    pub overexposed_mean: f64,
    /// Glare when more than this share is clipped.
    pub glare_share: f64,
    pub color_weight_dark: f64,
    pub color_weight_glare: f64,
    pub color_weight_overexposed: f64,
}

impl Default for LightingOptions {
    fn default() -> Self {
        Self {
            dark_mean: 35.0,
            dark_share: 0.5,
            overexposed_share: 0.3,
            overexposed_mean: 220.0,
            glare_share: 0.03,
            color_weight_dark: 0.0,
            color_weight_glare: 0.5,
            color_weight_overexposed: 0.0,
        }
    }
}

/// A validated lighting configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct LightingSpec {
    o: LightingOptions,
}

impl LightingSpec {
    /// Checks every threshold (luma in 0..=255, shares and weights in 0..=1, glare below overexposed).
    pub fn new(o: LightingOptions) -> Result<Self, PeopleError> {
        check_range("dark_mean", o.dark_mean, 0.0, 255.0)?;
        check_range("overexposed_mean", o.overexposed_mean, 0.0, 255.0)?;
        for (f, v) in [
            ("dark_share", o.dark_share),
            ("overexposed_share", o.overexposed_share),
            ("glare_share", o.glare_share),
            ("color_weight_dark", o.color_weight_dark),
            ("color_weight_glare", o.color_weight_glare),
            ("color_weight_overexposed", o.color_weight_overexposed),
        ] {
            check_range(f, v, 0.0, 1.0)?;
        }
        if o.glare_share > o.overexposed_share {
            return Err(spec("glare_share", "must not exceed overexposed_share"));
        }
        Ok(Self { o })
    }

    pub fn options(&self) -> &LightingOptions {
        &self.o
    }

    /// The condition of a frame with statistics `s`.
    pub fn classify(&self, s: &LightingStats) -> LightingCondition {
        let o = &self.o;
        if s.mean_luminance < o.dark_mean || s.dark_share > o.dark_share {
            LightingCondition::Dark
        } else if s.saturated_share > o.overexposed_share || s.mean_luminance > o.overexposed_mean {
            LightingCondition::Overexposed
        } else if s.saturated_share > o.glare_share {
            LightingCondition::Glare
        } else {
            LightingCondition::Normal
        }
    }

    /// Modality weights for condition `c`.
    pub fn weights(&self, c: LightingCondition) -> ModalityWeights {
        let o = &self.o;
        let color = match c {
            LightingCondition::Dark => o.color_weight_dark,
            LightingCondition::Normal => 1.0,
            LightingCondition::Glare => o.color_weight_glare,
            LightingCondition::Overexposed => o.color_weight_overexposed,
        };
        ModalityWeights { color, ir: 1.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg_noise(w: usize, h: usize, base: f64, sigma: f64) -> Image<Rgb8> {
        // Sum of 12 uniforms ≈ normal; seeded LCG keeps the test deterministic.
        let mut s = 12345u64;
        let mut u = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut data = Vec::with_capacity(w * h * 3);
        for _ in 0..w * h {
            let g: f64 = (0..12).map(|_| u()).sum::<f64>() - 6.0;
            let v = (base + sigma * g).round().clamp(0.0, 255.0) as u8;
            data.extend_from_slice(&[v, v, v]);
        }
        Image::from_vec(w, h, data).unwrap()
    }

    #[test]
    fn noise_estimate_is_close() {
        for sigma in [2.0, 8.0] {
            let s = LightingStats::measure(&lcg_noise(320, 240, 120.0, sigma)).unwrap();
            assert!(
                (s.noise_sigma - sigma).abs() < 0.15 * sigma + 0.3,
                "{sigma}: {s:?}"
            );
            assert!((s.mean_luminance - 120.0).abs() < 1.0);
        }
        // A smooth ramp has (almost) no noise.
        let ramp = Image::<Rgb8>::from_vec(
            256,
            8,
            (0..256 * 8).flat_map(|i| [(i % 256) as u8; 3]).collect(),
        )
        .unwrap();
        assert!(LightingStats::measure(&ramp).unwrap().noise_sigma < 0.5);
    }

    #[test]
    fn conditions_and_weights() {
        let spec = LightingSpec::default();
        // Half the frame blown out by the sun, half normal.
        let half = Image::<Rgb8>::from_vec(
            200,
            100,
            (0..200 * 100)
                .flat_map(|i| if i % 200 < 100 { [255u8; 3] } else { [90; 3] })
                .collect(),
        )
        .unwrap();
        let s = LightingStats::measure(&half).unwrap();
        assert!((s.saturated_share - 0.5).abs() < 0.02, "{s:?}");
        assert_eq!(spec.classify(&s), LightingCondition::Overexposed);
        assert_eq!(spec.weights(LightingCondition::Overexposed).color, 0.0);
        let some = Image::<Rgb8>::from_vec(
            200,
            100,
            (0..200 * 100)
                .flat_map(|i| if i % 200 < 10 { [255u8; 3] } else { [90; 3] })
                .collect(),
        )
        .unwrap();
        assert_eq!(
            spec.classify(&LightingStats::measure(&some).unwrap()),
            LightingCondition::Glare
        );
        assert_eq!(
            spec.classify(&LightingStats::measure(&Image::filled(50, 50, 128)).unwrap()),
            LightingCondition::Normal
        );
        assert!(LightingStats::measure(&Image::new(0, 0)).is_err());
        let defaults = LightingOptions::default();
        assert!(LightingSpec::new(LightingOptions {
            glare_share: 0.5,
            ..defaults
        })
        .is_err());
        assert!(LightingSpec::new(LightingOptions {
            dark_mean: f64::NAN,
            ..defaults
        })
        .is_err());
    }
}
