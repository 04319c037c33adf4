//! Lighting-adaptive detection: analyse the frame, then do what its condition calls for before and after the
//! HOG detector (`sunlit_hog::Detector`, untouched). A well-lit, low-noise frame goes to the plain detector with
//! only its hit threshold changed; with `AdaptiveOptions::off` every frame goes to it unchanged (OpenCV's results).

use crate::adapt::{denoise_gray, denoise_gray8, remove_veil, smooth_rgb, tone_rgb, Tone};
use crate::analysis::{LightingCondition, LightingSpec, LightingStats};
use crate::error::{check_range, LightError};
use serde::Serialize;
use sunlit_core::{Detection, Gray8, Image, Rgb8};
use sunlit_hog::{Detector, DetectorSpec, Model};

/// Which adaptive measures run, and their settings. Each can be switched off alone, to measure it alone.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AdaptiveOptions {
    /// Dark: detect on luma smoothed by a binomial filter (radius 1 or 2 by the measured noise).
    pub denoise: bool,
    /// Normal and glare frames whose sensor noise ([`LightingStats::noise_floor`]) exceeds `smooth_noise` grey
    /// levels: every channel smoothed by [1 2 1]/4 before the detector ([`crate::adapt::smooth_rgb`]).
    pub smooth: bool,
    pub smooth_noise: f64,
    /// Tone mapping per condition: dark frames stretched with a shadow-lifting gamma; overexposed frames get
    /// their compressed highlights expanded when `over_gamma` ≠ 1.
    pub tone: bool,
    /// Glare: drop detections whose box lies mostly inside clipped glare regions.
    pub glare_mask: bool,
    /// Per-condition hit thresholds: `hit_offset[c]` is added to the detector's threshold for condition `c`
    /// (order: dark, normal, glare, overexposed).
    pub thresholds: bool,
    pub hit_offset: [f64; 4],
    /// A detection is dropped when more than this share of its person box is glare.
    pub max_glare_overlap: f64,
    /// A detection is dropped when its person box holds the centre of a glare region covering at least this
    /// share of the frame (> 1: never).
    pub min_source_share: f64,
    /// Gamma of the dark stretch (< 1 lifts shadows).
    pub dark_gamma: f64,
    /// Gamma of the overexposed highlight expansion (> 1; 1 leaves overexposed frames alone).
    pub over_gamma: f64,
    /// Glare: veiling-glare removal in linear light ([`crate::adapt::remove_veil`]) with this strength (0: off).
    pub veil_removal: f64,
}

impl Default for AdaptiveOptions {
    fn default() -> Self {
        Self {
            denoise: true,
            smooth: true,
            // Between a clean photograph's noise floor (the raw training-split scenes: 90 % read < 0.52) and a
            // sensor's shot noise at normal exposure (every simulated frame reads > 1.5).
            smooth_noise: 1.0,
            tone: true,
            glare_mask: true,
            thresholds: true,
            // Tuned on scenes from the training split (`lighting_valset --split train`, seed 0): OpenCV's hit
            // threshold 0 is conservative on every condition but overexposure (RESULTS.md has the grid). Glare
            // was −0.6 before smoothing: smoothed glare frames score higher, and their F1 is flat over −0.3..−0.4.
            hit_offset: [-0.2, -0.2, -0.3, 0.0],
            max_glare_overlap: 0.3,
            min_source_share: 0.0,
            dark_gamma: 0.7,
            // Measured: expanding highlights (1.6) and masking clipped cells both cost F1 on overexposed frames;
            // the plain detector does best there, so 1 (off) is the default.
            over_gamma: 1.0,
            // Measured: not robust (+0.03 / +0.05 F1 direct / backlit on 40 scenes, −0.03 / −0.02 on 102 with
            // another seed), and with the per-condition thresholds no better than without (RESULTS.md). Off.
            veil_removal: 0.0,
        }
    }
}

impl AdaptiveOptions {
    /// Every measure off: the plain detector (the analysis still runs and is reported).
    pub fn off() -> Self {
        Self {
            denoise: false,
            smooth: false,
            tone: false,
            glare_mask: false,
            thresholds: false,
            ..Self::default()
        }
    }
}

/// What the adaptive detector found in a frame and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AdaptiveResult {
    pub detections: Vec<Detection>,
    pub stats: LightingStats,
    pub condition: LightingCondition,
    /// The measures that ran on this frame (`denoise`, `smooth`, `tone`, `veil`, `glare_mask`, `threshold`).
    pub applied: Vec<&'static str>,
    /// Detections dropped by the glare mask.
    pub masked: usize,
}

/// A HOG detector with lighting adaptation around it.
///
/// ```
/// use sunlit_core::{Image, Rgb8};
/// use sunlit_hog::{DetectorSpec, Model};
/// use sunlit_light::{AdaptiveDetector, AdaptiveOptions, LightingCondition, LightingSpec};
/// let det = AdaptiveDetector::new(Model::builtin("opencv-default").unwrap(), DetectorSpec::default(),
///     LightingSpec::default(), AdaptiveOptions::default()).unwrap();
/// let black = Image::<Rgb8>::filled(320, 240, 0);
/// let r = det.detect_rgb(&black).unwrap();
/// assert_eq!((r.condition, r.detections.len()), (LightingCondition::Dark, 0));
/// ```
#[derive(Debug, Clone)]
pub struct AdaptiveDetector {
    /// One detector per condition (they differ only in hit threshold).
    detectors: Vec<Detector>,
    lighting: LightingSpec,
    o: AdaptiveOptions,
}

fn with_threshold(s: &DetectorSpec, t: f64) -> Result<DetectorSpec, LightError> {
    Ok(DetectorSpec::builder()
        .scale(s.scale())
        .max_levels(s.max_levels())
        .win_stride(s.win_stride().0, s.win_stride().1)
        .padding(s.padding().0, s.padding().1)
        .hit_threshold(t)
        .upscale(s.upscale())
        .roi(s.roi())
        .grouping(s.grouping())
        .build()?)
}

/// True when a person box in a glare frame is the glare itself: mostly clipped cells, or around a light source —
/// a source cannot shine through a person, so a box holding a glare region's centre is the bloom, its streaks
/// and halo, not someone standing in front of it.
fn is_glare(stats: &LightingStats, person: &sunlit_core::BBox, o: &AdaptiveOptions) -> bool {
    stats.glare_overlap(person) > o.max_glare_overlap
        || stats
            .glare_regions
            .iter()
            .filter(|r| r.share >= o.min_source_share)
            .any(|r| {
                let (x, y) = r.bbox.center();
                person.contains(x, y)
            })
}

impl AdaptiveDetector {
    pub fn new(
        model: Model,
        spec: DetectorSpec,
        lighting: LightingSpec,
        o: AdaptiveOptions,
    ) -> Result<Self, LightError> {
        for v in o.hit_offset {
            check_range("hit_offset", v, -5.0, 5.0)?;
        }
        check_range("max_glare_overlap", o.max_glare_overlap, 0.0, 1.0)?;
        check_range("min_source_share", o.min_source_share, 0.0, 2.0)?;
        check_range("dark_gamma", o.dark_gamma, 0.1, 10.0)?;
        check_range("over_gamma", o.over_gamma, 0.1, 10.0)?;
        check_range("veil_removal", o.veil_removal, 0.0, 1.0)?;
        check_range("smooth_noise", o.smooth_noise, 0.0, 255.0)?;
        let mut detectors = Vec::with_capacity(4);
        for c in LightingCondition::ALL {
            let off = if o.thresholds {
                o.hit_offset[c.index()]
            } else {
                0.0
            };
            let s = if off == 0.0 {
                spec.clone()
            } else {
                with_threshold(&spec, spec.hit_threshold() + off)?
            };
            detectors.push(Detector::new(model.clone(), s)?);
        }
        Ok(Self {
            detectors,
            lighting,
            o,
        })
    }

    pub fn options(&self) -> &AdaptiveOptions {
        &self.o
    }
    pub fn lighting(&self) -> &LightingSpec {
        &self.lighting
    }
    /// The plain detector (normal condition).
    pub fn plain(&self) -> &Detector {
        &self.detectors[LightingCondition::Normal.index()]
    }

    fn detector(&self, c: LightingCondition, applied: &mut Vec<&'static str>) -> &Detector {
        if self.o.thresholds && self.o.hit_offset[c.index()] != 0.0 {
            applied.push("threshold");
        }
        &self.detectors[c.index()]
    }

    /// The dark-frame stretch: 1st..99.5th-ish percentile to the full range.
    fn dark_tone(&self, s: &LightingStats) -> Tone {
        let lo = s.p01.min(250.0);
        let hi = s.p99.max(lo + 8.0).min(255.0);
        Tone::stretch(lo, hi, self.o.dark_gamma).unwrap_or_else(|_| Tone::identity())
    }

    fn over_tone(&self, s: &LightingStats) -> Tone {
        Tone::stretch(s.p01.min(200.0), 255.0, self.o.over_gamma)
            .unwrap_or_else(|_| Tone::identity())
    }

    /// Normal and glare frames are smoothed when their sensor noise is high enough to matter.
    fn smooths(&self, s: &LightingStats) -> bool {
        self.o.smooth && s.noise_floor > self.o.smooth_noise
    }

    fn dark_radius(s: &LightingStats) -> usize {
        // Noise relative to the frame's range decides: a −4-stop frame needs the wider filter.
        let range = (s.p99 - s.p01).max(1.0);
        if s.noise_sigma / range > 0.04 {
            2
        } else {
            1
        }
    }

    /// People in a colour frame.
    pub fn detect_rgb(&self, img: &Image<Rgb8>) -> Result<AdaptiveResult, LightError> {
        self.detect_rgb_measured(img, LightingStats::measure(img)?)
    }

    /// [`Self::detect_rgb`] with the frame's lighting already measured (`LightingStats::measure(img)`), so a
    /// caller that needs the measure too computes it once.
    pub fn detect_rgb_measured(
        &self,
        img: &Image<Rgb8>,
        stats: LightingStats,
    ) -> Result<AdaptiveResult, LightError> {
        let condition = self.lighting.classify(&stats);
        let mut applied = Vec::new();
        let o = &self.o;
        let detections = match condition {
            LightingCondition::Normal | LightingCondition::Glare => {
                let d = self.detector(condition, &mut applied);
                let mut frame = std::borrow::Cow::Borrowed(img);
                if condition == LightingCondition::Glare && o.tone && o.veil_removal > 0.0 {
                    applied.push("veil");
                    frame = std::borrow::Cow::Owned(remove_veil(img, o.veil_removal));
                }
                if self.smooths(&stats) {
                    applied.push("smooth");
                    frame = std::borrow::Cow::Owned(smooth_rgb(&frame));
                }
                d.detect_rgb(&frame)?
            }
            LightingCondition::Dark if o.denoise || o.tone => {
                let radius = if o.denoise {
                    applied.push("denoise");
                    Self::dark_radius(&stats)
                } else {
                    0
                };
                let tone = if o.tone {
                    applied.push("tone");
                    self.dark_tone(&stats)
                } else {
                    Tone::identity()
                };
                let g = denoise_gray(img, radius, &tone);
                self.detector(condition, &mut applied).detect_gray(&g)?
            }
            LightingCondition::Dark => self.detector(condition, &mut applied).detect_rgb(img)?,
            LightingCondition::Overexposed => {
                let d = self.detector(condition, &mut applied);
                if o.tone && o.over_gamma != 1.0 {
                    applied.push("tone");
                    d.detect_rgb(&tone_rgb(img, &self.over_tone(&stats)))?
                } else {
                    d.detect_rgb(img)?
                }
            }
        };
        Ok(self.finish(detections, stats, condition, applied))
    }

    /// People in a grey frame (colour camera in grey, or IR already mapped to 8 bits).
    pub fn detect_gray(&self, img: &Image<Gray8>) -> Result<AdaptiveResult, LightError> {
        let stats = LightingStats::measure_gray(img)?;
        let condition = self.lighting.classify(&stats);
        let mut applied = Vec::new();
        let o = &self.o;
        let (radius, tone) = match condition {
            LightingCondition::Normal | LightingCondition::Glare => {
                (usize::from(self.smooths(&stats)), Tone::identity())
            }
            LightingCondition::Dark => (
                if o.denoise {
                    Self::dark_radius(&stats)
                } else {
                    0
                },
                if o.tone {
                    self.dark_tone(&stats)
                } else {
                    Tone::identity()
                },
            ),
            LightingCondition::Overexposed if o.tone && o.over_gamma != 1.0 => {
                (0, self.over_tone(&stats))
            }
            LightingCondition::Overexposed => (0, Tone::identity()),
        };
        if radius > 0 {
            applied.push(if condition == LightingCondition::Dark {
                "denoise"
            } else {
                "smooth"
            });
        }
        let toned = o.tone
            && match condition {
                LightingCondition::Dark => true,
                LightingCondition::Overexposed => o.over_gamma != 1.0,
                _ => false,
            };
        if toned {
            applied.push("tone");
        }
        let d = self.detector(condition, &mut applied);
        let detections = if radius > 0 || toned {
            d.detect_gray(&denoise_gray8(img, radius, &tone))?
        } else {
            d.detect_gray(img)?
        };
        Ok(self.finish(detections, stats, condition, applied))
    }

    fn finish(
        &self,
        mut detections: Vec<Detection>,
        stats: LightingStats,
        condition: LightingCondition,
        mut applied: Vec<&'static str>,
    ) -> AdaptiveResult {
        let mut masked = 0;
        // Only for glare: in an overexposed frame the people themselves are often clipped (measured: masking
        // there costs most of the recall).
        if self.o.glare_mask && condition == LightingCondition::Glare {
            applied.push("glare_mask");
            let before = detections.len();
            detections.retain(|d| !is_glare(&stats, &d.person, &self.o));
            masked = before - detections.len();
        }
        AdaptiveResult {
            detections,
            stats,
            condition,
            applied,
            masked,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sunlit_core::BBox;

    #[test]
    fn only_noisy_frames_are_smoothed() {
        let det = |o: AdaptiveOptions| {
            AdaptiveDetector::new(
                Model::builtin("opencv-default").unwrap(),
                DetectorSpec::default(),
                LightingSpec::default(),
                o,
            )
            .unwrap()
        };
        let mut s = 7u64;
        let noisy = Image::<Rgb8>::from_vec(
            160,
            160,
            (0..160 * 160 * 3)
                .map(|_| {
                    s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
                    110 + (s >> 61) as u8 // uniform 0..8 added: σ ≈ 2.3
                })
                .collect(),
        )
        .unwrap();
        let clean = Image::<Rgb8>::filled(160, 160, 110);
        let auto = det(AdaptiveOptions::default());
        let r = auto.detect_rgb(&noisy).unwrap();
        assert_eq!(r.condition, LightingCondition::Normal);
        assert!(r.stats.noise_floor > 1.5, "{}", r.stats.noise_floor);
        assert!(r.applied.contains(&"smooth"), "{:?}", r.applied);
        assert!(!auto.detect_rgb(&clean).unwrap().applied.contains(&"smooth"));
        let g = auto.detect_gray(&noisy.to_gray()).unwrap();
        assert!(g.applied.contains(&"smooth"), "{:?}", g.applied);
        let off = det(AdaptiveOptions {
            smooth: false,
            ..AdaptiveOptions::default()
        });
        assert!(!off.detect_rgb(&noisy).unwrap().applied.contains(&"smooth"));
    }

    #[test]
    fn boxes_around_a_light_source_or_on_clipped_cells_are_glare() {
        // Grey frame with a clipped 48x48 "sun" centred at (400, 120).
        let mut img = Image::<Rgb8>::filled(640, 480, 90);
        for y in 96..144 {
            if let Some(row) = img.row_mut(y) {
                row[376 * 3..424 * 3].fill(255);
            }
        }
        let stats = LightingStats::measure(&img).unwrap();
        assert!(!stats.glare_regions.is_empty());
        let o = AdaptiveOptions::default();
        // A tall box whose middle holds the sun, only ~10 % clipped: glare by the source rule alone.
        let around = BBox::new(360.0, 20.0, 90.0, 200.0);
        assert!(stats.glare_overlap(&around) <= o.max_glare_overlap);
        assert!(is_glare(&stats, &around, &o));
        let off = AdaptiveOptions {
            min_source_share: 2.0,
            ..o
        };
        assert!(!is_glare(&stats, &around, &off));
        // Beside the sun, and far away: people.
        assert!(!is_glare(&stats, &BBox::new(440.0, 60.0, 60.0, 150.0), &o));
        assert!(!is_glare(&stats, &BBox::new(50.0, 200.0, 80.0, 200.0), &o));
        // Mostly on the clipped block: glare by the overlap rule.
        assert!(is_glare(&stats, &BBox::new(378.0, 98.0, 40.0, 40.0), &off));
    }
}
