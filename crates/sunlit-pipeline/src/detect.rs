//! People in single images, as `sunlit detect` finds them: the plain HOG detector (OpenCV's results) or, with
//! [`LightingMode::Auto`], the lighting-adaptive one, with the image's lighting analysis reported either way.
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
use sunlit_core::{Detection, Gray8, ImageView, Ir16, Rgb8};
use sunlit_hog::{ir_to_gray8_view, Detector, DetectorSpec, IrMapping, Model};
use sunlit_light::{
    AdaptiveDetector, AdaptiveOptions, AdaptiveResult, LightingSpec, LightingStats,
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
            None => Ok(self.unadapted(
                LightingStats::measure_view(img)?,
                self.plain.detect_rgb_view(img)?,
            )),
        }
    }

    /// People in a grey image (a colour camera in grey, or IR mapped to 8 bits).
    pub fn detect_gray(&self, img: ImageView<'_, Gray8>) -> Result<AdaptiveResult, RunError> {
        match &self.adaptive {
            Some(a) => Ok(a.detect_gray(&img.to_image())?),
            None => Ok(self.unadapted(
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

    /// The plain detector's result, with the analysis it did not act on.
    fn unadapted(&self, stats: LightingStats, detections: Vec<Detection>) -> AdaptiveResult {
        AdaptiveResult {
            condition: self.lighting.classify(&stats),
            stats,
            detections,
            applied: Vec::new(),
            masked: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sunlit_core::Image;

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
