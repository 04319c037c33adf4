//! Lighting-adaptive detection: analyse the frame, then do what its measured degradation calls for before and after
//! the HOG detector (`sunlit_hog::Detector`, untouched). Each measure answers a measurement: sensor noise is
//! smoothed, a photon-starved frame is denoised (and stretched when it is dim), windows are down-weighted by the
//! clipped pixels they hold, and the hit threshold is lowered only where a degradation was measured. A clean,
//! well-lit frame, and any frame the analysis is not sure about, goes to the plain detector unchanged: OpenCV's
//! results. With `AdaptiveOptions::off` every frame does.

use crate::adapt::{denoise_gray, denoise_gray8, remove_veil, smooth_rgb, tone_rgb, Tone};
use crate::analysis::{LightingCondition, LightingSpec, LightingStats};
use crate::error::{check_range, LightError};
use serde::Serialize;
use sunlit_core::{BBox, Detection, Gray8, Image, Rgb8};
use sunlit_hog::{Detector, DetectorSpec, Model};

/// Which adaptive measures run, and their settings. Each can be switched off alone, to measure it alone.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AdaptiveOptions {
    /// Dark frames (too little light: dim, or brightened by the camera's gain and as noisy as dim): detect on
    /// luma smoothed by a binomial filter of radius `dark_radius` (0: 1 or 2 by the measured noise).
    pub denoise: bool,
    /// Radius of the dark path's binomial filter, 0..=2 (0: chosen from the measured noise).
    pub dark_radius: usize,
    /// Normal and glare frames whose sensor noise ([`LightingStats::noise_floor`]) exceeds `smooth_noise` grey
    /// levels: every channel smoothed by [1 2 1]/4 before the detector ([`crate::adapt::smooth_rgb`]).
    pub smooth: bool,
    /// Sensor noise (grey levels, 0..=255) above which `smooth` filters a frame.
    pub smooth_noise: f64,
    /// Tone mapping per condition: dim dark frames ([`LightingSpec::dim`]) stretched with a shadow-lifting gamma;
    /// overexposed frames get their compressed highlights expanded when `over_gamma` ≠ 1.
    pub tone: bool,
    /// Glare and overexposed frames: each detection's score is lowered by `clip_penalty` times the share of
    /// clipped pixels (a channel ≥ 250) in its person box, and it is kept while it still reaches the threshold.
    /// Mostly-clipped windows are what washed-out frames turn into false people (the few gradients left in a
    /// white area are normalised to full strength); a person beside or partly inside a bloom keeps most of
    /// their score.
    pub glare_mask: bool,
    /// Score lowered per unit share of clipped pixels in the person box (0..=100).
    pub clip_penalty: f64,
    /// Per-condition hit thresholds: `hit_offset[c]` is added to the detector's threshold for condition `c`
    /// (order: dark, normal, glare, overexposed) where noise was measured and filtered (smoothing, the dark
    /// path) or the frame is overexposed; elsewhere OpenCV's threshold stands. Lowering it without removing the
    /// noise that cost people their score only adds false detections.
    pub thresholds: bool,
    /// Threshold offset per condition, in [`LightingCondition::ALL`] order (each in −5..=5).
    pub hit_offset: [f64; 4],
    /// Dark frames: the threshold drops further by `dark_blotch_slope` per unit of
    /// [`LightingStats::blotch_noise`] above `dark_blotch_knee`, by at most `dark_blotch_max`. Blotches survive the
    /// dark path's smoothing and lower people's scores; white noise does not, and leaves the threshold alone.
    pub dark_blotch_knee: f64,
    /// See `dark_blotch_knee` (threshold units per unit of blotch noise; 0: off).
    pub dark_blotch_slope: f64,
    /// See `dark_blotch_knee` (threshold units).
    pub dark_blotch_max: f64,
    /// Frames the analysis is less sure of ([`LightingSpec::confidence`]) go to the plain detector unchanged.
    pub min_confidence: f64,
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
            // Radius 2 on the training scenes of both models (dark F1, first 60 scenes: model A 0.892 vs 0.866
            // by the noise, model B 0.780 vs 0.746).
            dark_radius: 2,
            smooth: true,
            // Between a clean photograph's noise floor (the raw training-split scenes: 90 % read < 0.52) and a
            // sensor's shot noise at normal exposure (model A's frames read > 1.5).
            smooth_noise: 1.0,
            tone: true,
            glare_mask: true,
            // Best on the training scenes of both models (overexposed F1 0.867 / 0.891 at 1.5; 0.822 / 0.837
            // without the penalty).
            clip_penalty: 1.5,
            thresholds: true,
            // Chosen on model A's training scenes (normal and glare where smoothed, dark); model B's agree for
            // dark within 0.003. Overexposed keeps OpenCV's threshold.
            hit_offset: [-0.2, -0.2, -0.3, 0.0],
            // Model B's tuning split (dark F1: 0.772 without, 0.801 at slope 16 / at most 0.4, 0.812 here, 0.799 at
            // 32 / 0.8); model A's frames read ≈ 0 and are unchanged.
            dark_blotch_knee: 0.015,
            dark_blotch_slope: 24.0,
            dark_blotch_max: 0.6,
            // A tenth of a stop, 1.6 grey levels or 7 % of a share from a threshold: too close to call.
            min_confidence: 0.1,
            dark_gamma: 0.7,
            // Measured: expanding highlights costs F1 on overexposed frames; 1 (off) is the default.
            over_gamma: 1.0,
            // Measured: not robust, and with the per-condition thresholds no better than without. Off.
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
    /// The people found, in the input image's pixels.
    pub detections: Vec<Detection>,
    /// The frame's lighting analysis.
    pub stats: LightingStats,
    /// The condition the analysis chose.
    pub condition: LightingCondition,
    /// [`LightingSpec::confidence`] of the condition; below `min_confidence` nothing was changed.
    pub confidence: f64,
    /// The measures that ran on this frame (`denoise`, `smooth`, `tone`, `veil`, `glare_mask`, `threshold`,
    /// `blotch_threshold`).
    pub applied: Vec<&'static str>,
    /// Detections the clipped-pixel penalty took below the threshold.
    pub masked: usize,
}

impl AdaptiveResult {
    /// The plain detector's `detections`, with the analysis (`stats`, classified by `lighting`) that nothing
    /// acted on.
    pub fn unadapted(
        lighting: &LightingSpec,
        stats: LightingStats,
        detections: Vec<Detection>,
    ) -> Self {
        Self {
            condition: lighting.classify(&stats),
            confidence: lighting.confidence(&stats),
            stats,
            detections,
            applied: Vec::new(),
            masked: 0,
        }
    }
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
    /// One detector per condition (they differ only in hit threshold), and the plain one.
    detectors: Vec<Detector>,
    plain: Detector,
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

/// Clipped pixels (a channel ≥ 250) of a frame, counted down each column: the count in a box is one subtraction
/// per column of it. Built in one pass that vectorises (a summed-area table's running row sum does not, and cost
/// model B's overexposed frames a tenth of the detection time); exact, as the table was.
struct ClipMap {
    w: usize,
    h: usize,
    /// `cols[y * w + x]`: clipped pixels of column `x` in rows `0..y` (`h + 1` rows).
    cols: Vec<u32>,
}

impl ClipMap {
    fn new(w: usize, h: usize, clipped_row: impl Fn(usize, &mut [u32], &[u32])) -> Self {
        let mut cols = vec![0u32; w * (h + 1)];
        for y in 0..h {
            let (above, below) = cols.split_at_mut((y + 1) * w);
            clipped_row(y, &mut below[..w], &above[y * w..]);
        }
        Self { w, h, cols }
    }
    fn rgb(img: &Image<Rgb8>) -> Self {
        let (w, d) = (img.width(), img.as_slice());
        Self::new(w, img.height(), |y, out, prev| {
            let px = d[y * w * 3..(y + 1) * w * 3].chunks_exact(3);
            for ((o, &p), c) in out.iter_mut().zip(prev).zip(px) {
                *o = p + u32::from(c[0].max(c[1]).max(c[2]) >= CLIP);
            }
        })
    }
    fn gray(img: &Image<Gray8>) -> Self {
        let (w, d) = (img.width(), img.as_slice());
        Self::new(w, img.height(), |y, out, prev| {
            for ((o, &p), &v) in out.iter_mut().zip(prev).zip(&d[y * w..(y + 1) * w]) {
                *o = p + u32::from(v >= CLIP);
            }
        })
    }
    /// Share of the pixels of `b` (clipped to the frame) that are clipped; 0 for a box outside it.
    fn share(&self, b: &BBox) -> f64 {
        let cl = |v: f64, n: usize| (v.round().max(0.0) as usize).min(n);
        let (x0, x1) = (cl(b.x, self.w), cl(b.right(), self.w));
        let (y0, y1) = (cl(b.y, self.h), cl(b.bottom(), self.h));
        if x1 <= x0 || y1 <= y0 {
            return 0.0;
        }
        let top = &self.cols[y0 * self.w + x0..y0 * self.w + x1];
        let bottom = &self.cols[y1 * self.w + x0..y1 * self.w + x1];
        let k: u64 = bottom
            .iter()
            .zip(top)
            .map(|(&b, &t)| u64::from(b - t))
            .sum();
        k as f64 / ((x1 - x0) * (y1 - y0)) as f64
    }
}

const CLIP: u8 = 250;

impl AdaptiveDetector {
    /// One detector per condition (the threshold moved by its `hit_offset`) plus the plain one; fails with
    /// [`LightError::InvalidSpec`] for an option out of range, or the detector's error.
    pub fn new(
        model: Model,
        spec: DetectorSpec,
        lighting: LightingSpec,
        o: AdaptiveOptions,
    ) -> Result<Self, LightError> {
        for v in o.hit_offset {
            check_range("hit_offset", v, -5.0, 5.0)?;
        }
        check_range("clip_penalty", o.clip_penalty, 0.0, 100.0)?;
        check_range("min_confidence", o.min_confidence, 0.0, 100.0)?;
        check_range("dark_radius", o.dark_radius as f64, 0.0, 2.0)?;
        check_range("dark_gamma", o.dark_gamma, 0.1, 10.0)?;
        check_range("over_gamma", o.over_gamma, 0.1, 10.0)?;
        check_range("veil_removal", o.veil_removal, 0.0, 1.0)?;
        check_range("smooth_noise", o.smooth_noise, 0.0, 255.0)?;
        check_range("dark_blotch_knee", o.dark_blotch_knee, 0.0, 1.0)?;
        check_range("dark_blotch_slope", o.dark_blotch_slope, 0.0, 1000.0)?;
        check_range("dark_blotch_max", o.dark_blotch_max, 0.0, 5.0)?;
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
            plain: Detector::new(model, spec)?,
            lighting,
            o,
        })
    }

    /// The adaptive measures and their settings.
    pub fn options(&self) -> &AdaptiveOptions {
        &self.o
    }
    /// The lighting analysis's thresholds.
    pub fn lighting(&self) -> &LightingSpec {
        &self.lighting
    }
    /// The plain detector (OpenCV's threshold).
    pub fn plain(&self) -> &Detector {
        &self.plain
    }

    /// The detector for a frame of condition `c`: its own threshold where a degradation was measured.
    fn detector(
        &self,
        c: LightingCondition,
        degraded: bool,
        applied: &mut Vec<&'static str>,
    ) -> &Detector {
        if !degraded {
            return &self.plain;
        }
        if self.o.thresholds && self.o.hit_offset[c.index()] != 0.0 {
            applied.push("threshold");
        }
        &self.detectors[c.index()]
    }

    /// The dark path's detector: the dark threshold, lowered further on blotchy frames (`dark_blotch_*`).
    fn dark_detector(
        &self,
        s: &LightingStats,
        applied: &mut Vec<&'static str>,
    ) -> Result<std::borrow::Cow<'_, Detector>, LightError> {
        let d = self.detector(LightingCondition::Dark, true, applied);
        let o = &self.o;
        let extra = (o.dark_blotch_slope * (s.blotch_noise() - o.dark_blotch_knee))
            .clamp(0.0, o.dark_blotch_max);
        if !o.thresholds || extra == 0.0 {
            return Ok(std::borrow::Cow::Borrowed(d));
        }
        applied.push("blotch_threshold");
        let spec = with_threshold(d.spec(), d.spec().hit_threshold() - extra)?;
        Ok(std::borrow::Cow::Owned(Detector::new(
            d.model().clone(),
            spec,
        )?))
    }

    /// The dark-frame stretch: 1st..99th percentile to the full range.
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

    fn dark_radius(&self, s: &LightingStats) -> usize {
        if self.o.dark_radius > 0 {
            return self.o.dark_radius;
        }
        // Noise relative to the frame's range decides: a −4-stop frame needs the wider filter.
        let range = (s.p99 - s.p01).max(1.0);
        if s.noise_sigma.max(s.noise_coarse) / range > 0.04 {
            2
        } else {
            1
        }
    }

    /// The dark path's luma filter radius and tone curve, with what they add to `applied`.
    fn dark_plan(&self, s: &LightingStats, applied: &mut Vec<&'static str>) -> (usize, Tone) {
        let radius = if self.o.denoise {
            applied.push("denoise");
            self.dark_radius(s)
        } else {
            0
        };
        let tone = if self.o.tone && self.lighting.dim(s) {
            applied.push("tone");
            self.dark_tone(s)
        } else {
            Tone::identity()
        };
        (radius, tone)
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
        let confidence = self.lighting.confidence(&stats);
        let mut applied = Vec::new();
        let o = &self.o;
        if confidence < o.min_confidence {
            let detections = self.plain.detect_rgb(img)?;
            return Ok(AdaptiveResult::unadapted(&self.lighting, stats, detections));
        }
        let (detections, thr) = match condition {
            LightingCondition::Normal | LightingCondition::Glare => {
                let smooth = self.smooths(&stats);
                let d = self.detector(condition, smooth, &mut applied);
                let mut frame = std::borrow::Cow::Borrowed(img);
                if condition == LightingCondition::Glare && o.tone && o.veil_removal > 0.0 {
                    applied.push("veil");
                    frame = std::borrow::Cow::Owned(remove_veil(img, o.veil_removal));
                }
                if smooth {
                    applied.push("smooth");
                    frame = std::borrow::Cow::Owned(smooth_rgb(&frame));
                }
                (d.detect_rgb(&frame)?, d.spec().hit_threshold())
            }
            LightingCondition::Dark if o.denoise || o.tone => {
                let (radius, tone) = self.dark_plan(&stats, &mut applied);
                let d = self.dark_detector(&stats, &mut applied)?;
                let g = denoise_gray(img, radius, &tone);
                (d.detect_gray(&g)?, d.spec().hit_threshold())
            }
            LightingCondition::Dark => {
                let d = self.dark_detector(&stats, &mut applied)?;
                (d.detect_rgb(img)?, d.spec().hit_threshold())
            }
            LightingCondition::Overexposed => {
                let d = self.detector(condition, true, &mut applied);
                let found = if o.tone && o.over_gamma != 1.0 {
                    applied.push("tone");
                    d.detect_rgb(&tone_rgb(img, &self.over_tone(&stats)))?
                } else {
                    d.detect_rgb(img)?
                };
                (found, d.spec().hit_threshold())
            }
        };
        let clip = || ClipMap::rgb(img);
        Ok(self.finish(detections, thr, clip, stats, condition, confidence, applied))
    }

    /// People in a grey frame (colour camera in grey, or IR already mapped to 8 bits).
    pub fn detect_gray(&self, img: &Image<Gray8>) -> Result<AdaptiveResult, LightError> {
        let stats = LightingStats::measure_gray(img)?;
        let condition = self.lighting.classify(&stats);
        let confidence = self.lighting.confidence(&stats);
        let mut applied = Vec::new();
        let o = &self.o;
        if confidence < o.min_confidence {
            let detections = self.plain.detect_gray(img)?;
            return Ok(AdaptiveResult::unadapted(&self.lighting, stats, detections));
        }
        let (radius, tone, degraded) = match condition {
            LightingCondition::Normal | LightingCondition::Glare => {
                let smooth = self.smooths(&stats);
                if smooth {
                    applied.push("smooth");
                }
                (usize::from(smooth), Tone::identity(), smooth)
            }
            LightingCondition::Dark => {
                let (r, t) = self.dark_plan(&stats, &mut applied);
                (r, t, true)
            }
            LightingCondition::Overexposed if o.tone && o.over_gamma != 1.0 => {
                applied.push("tone");
                (0, self.over_tone(&stats), true)
            }
            LightingCondition::Overexposed => (0, Tone::identity(), true),
        };
        let d = if condition == LightingCondition::Dark {
            self.dark_detector(&stats, &mut applied)?
        } else {
            std::borrow::Cow::Borrowed(self.detector(condition, degraded, &mut applied))
        };
        let changed = radius > 0 || applied.contains(&"tone");
        let detections = if changed {
            d.detect_gray(&denoise_gray8(img, radius, &tone))?
        } else {
            d.detect_gray(img)?
        };
        let thr = d.spec().hit_threshold();
        let clip = || ClipMap::gray(img);
        Ok(self.finish(detections, thr, clip, stats, condition, confidence, applied))
    }

    #[allow(clippy::too_many_arguments)]
    fn finish(
        &self,
        mut detections: Vec<Detection>,
        threshold: f64,
        clip: impl FnOnce() -> ClipMap,
        stats: LightingStats,
        condition: LightingCondition,
        confidence: f64,
        mut applied: Vec<&'static str>,
    ) -> AdaptiveResult {
        let mut masked = 0;
        let clipped_frame = matches!(
            condition,
            LightingCondition::Glare | LightingCondition::Overexposed
        );
        if self.o.glare_mask && clipped_frame && stats.clipped_share > 0.0 && !detections.is_empty()
        {
            applied.push("glare_mask");
            let map = clip();
            let before = detections.len();
            for d in &mut detections {
                d.score -= self.o.clip_penalty * map.share(&d.person);
            }
            detections.retain(|d| d.score >= threshold);
            masked = before - detections.len();
        }
        AdaptiveResult {
            detections,
            stats,
            condition,
            confidence,
            applied,
            masked,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sunlit_core::BBox;

    /// The adaptive detector around OpenCV's default model and search.
    fn opencv_default(o: AdaptiveOptions) -> AdaptiveDetector {
        AdaptiveDetector::new(
            Model::builtin("opencv-default").unwrap(),
            DetectorSpec::default(),
            LightingSpec::default(),
            o,
        )
        .unwrap()
    }

    /// A grey ramp from `level` up by 60 across the frame, with uniform noise of ±`amp` box-blurred over `blur`
    /// pixels each way (0: white noise).
    fn noise_frame(level: f64, amp: f64, blur: usize, seed: u64) -> Image<Gray8> {
        let (w, h) = (192, 192);
        let mut r = sunlit_core::rng::SplitMix64::new(seed);
        let white: Vec<f64> = (0..w * h).map(|_| r.range(-amp, amp)).collect();
        let b = blur as isize;
        let px = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as isize, (i / w) as isize);
                let (mut sum, mut n) = (0.0, 0.0);
                for dy in -b..=b {
                    for dx in -b..=b {
                        let (xx, yy) = (x + dx, y + dy);
                        if (0..w as isize).contains(&xx) && (0..h as isize).contains(&yy) {
                            sum += white[yy as usize * w + xx as usize];
                            n += 1.0;
                        }
                    }
                }
                (level + 60.0 * x as f64 / w as f64 + sum / n * (2 * b + 1) as f64)
                    .round()
                    .clamp(0.0, 255.0) as u8
            })
            .collect();
        Image::from_vec(w, h, px).unwrap()
    }

    #[test]
    fn blotchy_dark_frames_get_a_lower_threshold_white_noise_does_not() {
        let det = opencv_default(AdaptiveOptions::default());
        let base = det.plain().spec().hit_threshold() + det.options().hit_offset[0];
        let threshold = |img: &Image<Gray8>| {
            let s = LightingStats::measure_gray(img).unwrap();
            let mut applied = Vec::new();
            let t = det
                .dark_detector(&s, &mut applied)
                .unwrap()
                .spec()
                .hit_threshold();
            (s.blotch_noise(), t, applied)
        };
        let (white, t_white, a_white) = threshold(&noise_frame(40.0, 6.0, 0, 3));
        assert!(white < det.options().dark_blotch_knee / 2.0, "{white}");
        assert_eq!(t_white, base);
        assert!(!a_white.contains(&"blotch_threshold"), "{a_white:?}");
        let (blotchy, t_blotchy, a_blotchy) = threshold(&noise_frame(100.0, 20.0, 2, 3));
        let o = det.options();
        assert!(blotchy > o.dark_blotch_knee * 1.5, "{blotchy}");
        assert!(a_blotchy.contains(&"blotch_threshold"), "{a_blotchy:?}");
        let drop = (o.dark_blotch_slope * (blotchy - o.dark_blotch_knee)).min(o.dark_blotch_max);
        assert!(
            drop > 0.05 && (t_blotchy - (base - drop)).abs() < 1e-9,
            "{t_blotchy} {drop}"
        );
        let off = opencv_default(AdaptiveOptions {
            dark_blotch_slope: 0.0,
            ..AdaptiveOptions::default()
        });
        let s = LightingStats::measure_gray(&noise_frame(100.0, 20.0, 2, 3)).unwrap();
        assert_eq!(
            off.dark_detector(&s, &mut Vec::new())
                .unwrap()
                .spec()
                .hit_threshold(),
            base
        );
    }

    #[test]
    fn only_noisy_frames_are_smoothed() {
        let det = opencv_default;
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
        // Not sure enough: nothing changes, in colour and in grey.
        let unsure = det(AdaptiveOptions {
            min_confidence: 100.0,
            ..AdaptiveOptions::default()
        });
        let r = unsure.detect_rgb(&noisy).unwrap();
        assert!(
            r.applied.is_empty() && r.confidence < 100.0,
            "{:?}",
            r.applied
        );
        assert_eq!(r.detections, unsure.plain().detect_rgb(&noisy).unwrap());
        assert!(unsure
            .detect_gray(&noisy.to_gray())
            .unwrap()
            .applied
            .is_empty());
    }

    #[test]
    fn clip_map_counts_clipped_pixels_in_any_box() {
        let mut img = Image::<Rgb8>::filled(40, 30, 90);
        for y in 10..20 {
            img.row_mut(y).unwrap()[10 * 3..20 * 3].fill(255);
        }
        let m = ClipMap::rgb(&img);
        assert_eq!(m.share(&BBox::new(10.0, 10.0, 10.0, 10.0)), 1.0);
        assert_eq!(m.share(&BBox::new(0.0, 0.0, 40.0, 30.0)), 100.0 / 1200.0);
        assert_eq!(m.share(&BBox::new(15.0, 10.0, 10.0, 10.0)), 0.5);
        assert_eq!(m.share(&BBox::new(-50.0, -50.0, 10.0, 10.0)), 0.0);
        assert_eq!(m.share(&BBox::new(30.0, 0.0, 100.0, 100.0)), 0.0);
        let g = ClipMap::gray(&img.to_gray());
        assert_eq!(g.share(&BBox::new(10.0, 10.0, 10.0, 10.0)), 1.0);
    }

    proptest::proptest! {
        #[test]
        fn clip_map_share_is_the_count_in_the_box(
            w in 1usize..24, h in 1usize..24, seed in 0u64..1000,
            bx in -8.0f64..30.0, by in -8.0f64..30.0, bw in 0.0f64..30.0, bh in 0.0f64..30.0,
        ) {
            let mut img = Image::<Rgb8>::filled(w, h, 0);
            let mut r = sunlit_core::rng::SplitMix64::new(seed);
            for v in img.as_mut_slice() {
                *v = if r.unit() < 0.2 { 250 + r.below(6) as u8 } else { r.below(250) as u8 };
            }
            let b = BBox::new(bx, by, bw, bh);
            let cl = |v: f64, n: usize| (v.round().max(0.0) as usize).min(n);
            let (x0, x1, y0, y1) = (cl(b.x, w), cl(b.right(), w), cl(b.y, h), cl(b.bottom(), h));
            let gray = img.to_gray();
            let (mut k, mut kg) = (0usize, 0usize);
            for y in y0..y1 {
                for x in x0..x1 {
                    let i = y * w + x;
                    k += usize::from(img.as_slice()[i * 3..i * 3 + 3].iter().any(|&c| c >= CLIP));
                    kg += usize::from(gray.as_slice()[i] >= CLIP);
                }
            }
            let n = (x1.saturating_sub(x0) * y1.saturating_sub(y0)) as f64;
            let share = |k: usize| if n > 0.0 { k as f64 / n } else { 0.0 };
            proptest::prop_assert_eq!(ClipMap::rgb(&img).share(&b), share(k));
            proptest::prop_assert_eq!(ClipMap::gray(&gray).share(&b), share(kg));
        }
    }

    #[test]
    fn the_clip_penalty_keeps_people_beside_or_partly_in_a_bloom() {
        // A clipped 100x100 bloom at (300..400, 100..200) in a glare frame.
        let mut img = Image::<Rgb8>::filled(640, 480, 90);
        for y in 100..200 {
            img.row_mut(y).unwrap()[300 * 3..400 * 3].fill(255);
        }
        let det = opencv_default(AdaptiveOptions::default());
        let stats = LightingStats::measure(&img).unwrap();
        let d = |x: f64, y: f64, score: f64| {
            let b = BBox::new(x, y, 64.0, 128.0);
            Detection {
                window: b,
                person: b,
                score,
            }
        };
        // A person more than half clipped is not visible to anyone looking at the frame (the evaluation's rule,
        // `INVISIBLE_CLIPPED` in `sunlit eval --simulate`); one partly inside the bloom still is.
        let found = vec![
            d(230.0, 90.0, 0.4),  // beside it: nothing clipped
            d(260.0, 90.0, 0.6),  // partly inside it: about a quarter clipped
            d(320.0, 100.0, 0.5), // in it: 78 % clipped
        ];
        let r = det.finish(
            found,
            0.0,
            || ClipMap::rgb(&img),
            stats.clone(),
            LightingCondition::Glare,
            1.0,
            Vec::new(),
        );
        let xs: Vec<f64> = r.detections.iter().map(|d| d.window.x).collect();
        assert_eq!(xs, vec![230.0, 260.0], "{r:?}");
        assert_eq!(r.masked, 1);
        assert_eq!(r.detections[0].score, 0.4);
        // Normal frames are not penalised.
        let n = det.finish(
            vec![d(320.0, 100.0, 0.5)],
            -0.3,
            || ClipMap::rgb(&img),
            stats,
            LightingCondition::Normal,
            1.0,
            Vec::new(),
        );
        assert_eq!(n.detections.len(), 1);
    }
}
