//! People in single images, as `sunlit detect` finds them: the plain HOG detector (OpenCV's results) or, with
//! [`LightingMode::Auto`], the lighting-adaptive one, with the image's lighting analysis reported either way; and
//! the JSON line `sunlit detect` writes per image ([`ImageRecord`]).
//!
//! ```
//! use sunlit_core::{Image, Rgb8};
//! use sunlit_hog::{DetectorSpec, Model};
//! use sunlit_pipeline::{detect::ImageDetector, LightingMode};
//! let d = ImageDetector::plain(Model::builtin("opencv-default").unwrap(), DetectorSpec::default()).unwrap();
//! let night = Image::<Rgb8>::filled(160, 200, 2);
//! let r = d.detect_rgb(night.view()).unwrap();
//! assert!(r.detections.is_empty() && r.applied.is_empty());
//! assert_eq!(r.condition, sunlit_light::LightingCondition::Dark); // measured, not acted on
//! assert_eq!(d.lighting_mode(), LightingMode::Off);
//! ```

use crate::options::LightingMode;
use crate::RunError;
use serde::Serialize;
use sunlit_core::{Gray8, ImageView, Ir16, Rgb8};
use sunlit_hog::{ir_to_gray8_view, Detector, DetectorSpec, IrMapping, Model};
use sunlit_light::{
    AdaptiveDetector, AdaptiveOptions, AdaptiveResult, LightingCondition, LightingSpec,
    LightingStats,
};

/// A single-image people detector that chooses the plain or the adaptive detector once, by [`LightingMode`].
#[derive(Debug, Clone)]
pub struct ImageDetector {
    plain: Detector,
    /// With [`LightingMode::Auto`].
    adaptive: Option<AdaptiveDetector>,
    /// Classifies the measured lighting (also when it is not acted on).
    lighting: LightingSpec,
}

impl ImageDetector {
    /// The detector `mode` asks for: `Off`, the plain detector (the lighting is measured and classified by
    /// `lighting`, never acted on); `Auto`, the adaptive detector with `options` and `lighting`.
    pub fn new(
        model: Model,
        spec: DetectorSpec,
        mode: LightingMode,
        options: AdaptiveOptions,
        lighting: LightingSpec,
    ) -> Result<Self, RunError> {
        let adaptive = match mode {
            LightingMode::Auto => Some(AdaptiveDetector::new(
                model.clone(),
                spec.clone(),
                lighting,
                options,
            )?),
            LightingMode::Off => None,
        };
        Ok(Self {
            plain: Detector::new(model, spec)?,
            adaptive,
            lighting,
        })
    }

    /// The plain detector with the default lighting classification ([`LightingMode::Off`]).
    pub fn plain(model: Model, spec: DetectorSpec) -> Result<Self, RunError> {
        Self::new(
            model,
            spec,
            LightingMode::Off,
            AdaptiveOptions::default(),
            LightingSpec::default(),
        )
    }

    /// Whether the lighting is acted on.
    pub fn lighting_mode(&self) -> LightingMode {
        if self.adaptive.is_some() {
            LightingMode::Auto
        } else {
            LightingMode::Off
        }
    }

    /// The HOG detector (and its model and options).
    pub fn detector(&self) -> &Detector {
        &self.plain
    }

    /// People in a colour image. The plain detector reads the pixels in place; the adaptive one works on a copy.
    pub fn detect_rgb(&self, img: ImageView<'_, Rgb8>) -> Result<AdaptiveResult, RunError> {
        match &self.adaptive {
            Some(a) => Ok(a.detect_rgb(&img.to_image())?),
            None => Ok(AdaptiveResult::unadapted(
                &self.lighting,
                LightingStats::measure_view(img)?,
                self.plain.detect_rgb_view(img)?,
            )),
        }
    }

    /// People in a grey image (a colour camera in grey, or IR mapped to 8 bits).
    pub fn detect_gray(&self, img: ImageView<'_, Gray8>) -> Result<AdaptiveResult, RunError> {
        match &self.adaptive {
            Some(a) => Ok(a.detect_gray(&img.to_image())?),
            None => Ok(AdaptiveResult::unadapted(
                &self.lighting,
                LightingStats::measure_gray_view(img)?,
                self.plain.detect_gray_view(img)?,
            )),
        }
    }

    /// People in a 16-bit infrared image, mapped to 8-bit grey by `mapping` first (`sunlit detect --ir`).
    pub fn detect_ir(
        &self,
        ir: ImageView<'_, Ir16>,
        mapping: &IrMapping,
    ) -> Result<AdaptiveResult, RunError> {
        self.detect_gray(ir_to_gray8_view(ir, mapping).view())
    }
}

/// One image as `sunlit detect` writes it: a JSON line that `sunlit eval` reads as predictions (`FORMATS.md`).
#[derive(Debug, Clone, Serialize)]
pub struct ImageRecord<'a> {
    /// The image's path or name (matched to ground truth by its file stem or trailing number).
    pub image: &'a str,
    /// Image width, pixels.
    pub width: usize,
    /// Image height, pixels.
    pub height: usize,
    /// The lighting analysis of the image.
    pub lighting: LightingReport<'a>,
    /// The people found, strongest first as the detector returns them.
    pub detections: Vec<BoxRecord>,
}

/// The lighting analysis of an image, the condition it was classified as, and the adaptive measures that ran
/// (none with [`LightingMode::Off`]).
#[derive(Debug, Clone, Serialize)]
pub struct LightingReport<'a> {
    /// The measures (written flat into the record).
    #[serde(flatten)]
    pub stats: &'a LightingStats,
    /// The condition the measures were classified as.
    pub condition: LightingCondition,
    /// The adaptive measures that ran (`denoise`, `tone`, `glare_mask`, …).
    pub applied: &'a [&'static str],
}

/// A detection in `sunlit detect`'s output: window, person box (`box`) and score.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct BoxRecord {
    /// The detector window `[x, y, w, h]`, pixels.
    pub window: [f64; 4],
    /// The person box inside the window `[x, y, w, h]`, pixels (written as `box`).
    #[serde(rename = "box")]
    pub person: [f64; 4],
    /// The SVM score.
    pub score: f64,
}

impl<'a> LightingReport<'a> {
    /// The lighting part of `r`.
    pub fn new(r: &'a AdaptiveResult) -> Self {
        Self {
            stats: &r.stats,
            condition: r.condition,
            applied: &r.applied,
        }
    }
}

impl<'a> ImageRecord<'a> {
    /// The record of `r`, found in the image `image` of `(width, height)` pixels.
    pub fn new(image: &'a str, (width, height): (usize, usize), r: &'a AdaptiveResult) -> Self {
        Self {
            image,
            width,
            height,
            lighting: LightingReport::new(r),
            detections: r
                .detections
                .iter()
                .map(|d| BoxRecord {
                    window: d.window.to_array(),
                    person: d.person.to_array(),
                    score: d.score,
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sunlit_core::{Detection, Image};

    fn texture(w: usize, h: usize) -> Image<Rgb8> {
        let d = (0..w * h * 3)
            .map(|i| ((i * 37 + (i / (3 * w)) * 11) % 256) as u8)
            .collect();
        Image::from_vec(w, h, d).unwrap()
    }

    #[test]
    fn off_is_the_plain_detector_and_auto_the_adaptive_one() {
        let model = Model::builtin("opencv-default").unwrap();
        let img = texture(200, 240);
        let off = ImageDetector::plain(model.clone(), DetectorSpec::default()).unwrap();
        let r = off.detect_rgb(img.view()).unwrap();
        assert_eq!(r.detections, off.detector().detect_rgb(&img).unwrap());
        assert_eq!(r.stats, LightingStats::measure(&img).unwrap());
        let auto = ImageDetector::new(
            model.clone(),
            DetectorSpec::default(),
            LightingMode::Auto,
            AdaptiveOptions::default(),
            LightingSpec::default(),
        )
        .unwrap();
        assert_eq!(auto.lighting_mode(), LightingMode::Auto);
        let adaptive = AdaptiveDetector::new(
            model,
            DetectorSpec::default(),
            LightingSpec::default(),
            AdaptiveOptions::default(),
        )
        .unwrap();
        assert_eq!(
            auto.detect_rgb(img.view()).unwrap(),
            adaptive.detect_rgb(&img).unwrap()
        );
        let grey = img.to_gray();
        assert_eq!(
            auto.detect_gray(grey.view()).unwrap(),
            adaptive.detect_gray(&grey).unwrap()
        );
    }

    #[test]
    fn records_are_what_sunlit_eval_reads() {
        let d = ImageDetector::plain(
            Model::builtin("opencv-default").unwrap(),
            DetectorSpec::default(),
        )
        .unwrap();
        let img = texture(200, 240);
        let mut r = d.detect_rgb(img.view()).unwrap();
        r.detections.push(Detection {
            window: sunlit_core::BBox::new(10.0, 20.0, 64.0, 128.0),
            person: sunlit_core::BBox::new(18.0, 36.0, 48.0, 96.0),
            score: 0.75,
        });
        let line =
            serde_json::to_string(&ImageRecord::new("img1/000007.png", img.size(), &r)).unwrap();
        let preds = sunlit_eval::annotations::parse_predictions(&line).unwrap();
        assert_eq!(preds.frames.len(), 1);
        let boxes = &preds.frames[0].boxes;
        assert_eq!(boxes.len(), r.detections.len());
        assert_eq!(
            boxes.last().unwrap().bbox.to_array(),
            [18.0, 36.0, 48.0, 96.0]
        );
        let v: serde_json::Value = serde_json::from_str(&line).unwrap();
        assert!(v["lighting"]["condition"].is_string());
        assert!(v["lighting"]["mean_luminance"].is_number());
        assert_eq!(v["width"], 200);
    }

    #[test]
    fn ir_is_mapped_then_detected_and_bad_images_are_errors() {
        let d = ImageDetector::plain(
            Model::builtin("opencv-default").unwrap(),
            DetectorSpec::default(),
        )
        .unwrap();
        let ir = Image::<Ir16>::from_fn(96, 160, |x, y| ((x * 97 + y * 13) % 3000) as u16);
        let m = IrMapping::default();
        let grey = sunlit_hog::ir_to_gray8(&ir, &m);
        assert_eq!(
            d.detect_ir(ir.view(), &m).unwrap().stats,
            LightingStats::measure_gray(&grey).unwrap()
        );
        assert!(d.detect_gray(Image::<Gray8>::new(32, 32).view()).is_err());
        assert!(d.detect_rgb(Image::<Rgb8>::new(0, 0).view()).is_err());
    }
}
