//! How image evidence counts for a depth candidate: HOG at the candidate's own scale says yes, or says nothing.
//!
//! Rule: `confidence = 1 − (1 − c_depth) · Π (1 − w_m · logistic(s_m − t))` over the images `m` (colour, IR) whose
//! HOG score `s_m` around the candidate reached the threshold `t`; `w_m` is the lighting weight of that image
//! (`sunlit_people::ModalityWeights`). A candidate confirmed by an image therefore counts more than it would alone;
//! one no image confirms (dark, glare, cut by the frame, or just not a clear HOG person) keeps its depth confidence
//! — depth does not need light. The same noisy-or as `sunlit_people::fuse`, so the numbers mix.

use serde::Serialize;
use sunlit_people::ModalityWeights;

use crate::error::check_range;
use crate::DepthError;

/// Validated confirmation options.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ConfirmSpec {
    hog_threshold: f64,
}

impl Default for ConfirmSpec {
    /// HOG scores from 0 (the detector's usual hit threshold) confirm.
    fn default() -> Self {
        Self { hog_threshold: 0.0 }
    }
}

impl ConfirmSpec {
    /// `hog_threshold`: the HOG score from which an image confirms a candidate (finite, −10..=10).
    pub fn new(hog_threshold: f64) -> Result<Self, DepthError> {
        check_range("hog_threshold", hog_threshold, -10.0, 10.0)?;
        Ok(Self { hog_threshold })
    }
    /// The HOG score from which an image confirms a candidate.
    pub fn hog_threshold(&self) -> f64 {
        self.hog_threshold
    }
}

/// The best HOG scores the images gave around one candidate (`None`: not looked at, or no window fitted).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ImageScores {
    /// Best score in the colour image.
    pub color: Option<f64>,
    /// Best score in the IR image.
    pub ir: Option<f64>,
}

/// A candidate's confidence after the images had their say.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Confirmed {
    /// In 0..=1: the depth confidence, raised by each image that confirmed the candidate.
    pub confidence: f64,
    /// The colour image confirmed it.
    pub by_color: bool,
    /// The IR image confirmed it.
    pub by_ir: bool,
}

impl Confirmed {
    /// Seen by depth alone.
    pub fn depth_only(&self) -> bool {
        !self.by_color && !self.by_ir
    }
}

fn logistic(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// Combines a depth confidence with the image scores (see the module rule).
///
/// ```
/// use sunlit_depth::{confirm, ConfirmSpec, ImageScores};
/// use sunlit_people::ModalityWeights;
/// let w = ModalityWeights { color: 1.0, ir: 0.5 };
/// let alone = confirm(0.6, &ImageScores::default(), w, &ConfirmSpec::default());
/// let seen = confirm(0.6, &ImageScores { color: Some(1.2), ir: None }, w, &ConfirmSpec::default());
/// let no = confirm(0.6, &ImageScores { color: Some(-0.8), ir: None }, w, &ConfirmSpec::default());
/// assert_eq!(alone.confidence, 0.6);
/// assert!(seen.confidence > 0.9 && seen.by_color);
/// assert_eq!(no.confidence, 0.6); // a HOG "no" in a usable image does not veto depth
/// ```
pub fn confirm(
    depth_confidence: f64,
    scores: &ImageScores,
    weights: ModalityWeights,
    spec: &ConfirmSpec,
) -> Confirmed {
    let c = if depth_confidence.is_finite() {
        depth_confidence.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let t = spec.hog_threshold;
    let mut miss = 1.0 - c;
    let mut take = |s: Option<f64>, w: f64| -> bool {
        match s {
            Some(s) if s.is_finite() && s >= t && w > 0.0 => {
                miss *= 1.0 - w.clamp(0.0, 1.0) * logistic(s - t);
                true
            }
            _ => false,
        }
    };
    let by_color = take(scores.color, weights.color);
    let by_ir = take(scores.ir, weights.ir);
    Confirmed {
        confidence: 1.0 - miss,
        by_color,
        by_ir,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn confirmation_never_lowers_and_is_bounded(c in 0.0..1.0f64, sc in -5.0..5.0f64, si in -5.0..5.0f64,
                                                    wc in 0.0..1.0f64, wi in 0.0..1.0f64, t in -2.0..2.0f64) {
            let spec = ConfirmSpec::new(t).unwrap();
            let w = ModalityWeights { color: wc, ir: wi };
            let r = confirm(c, &ImageScores { color: Some(sc), ir: Some(si) }, w, &spec);
            prop_assert!(r.confidence >= c - 1e-12 && r.confidence <= 1.0);
            prop_assert_eq!(r.by_color, sc >= t && wc > 0.0);
            let more = confirm(c, &ImageScores { color: Some(sc + 1.0), ir: Some(si) }, w, &spec);
            prop_assert!(more.confidence >= r.confidence - 1e-12);
        }
    }

    #[test]
    fn bad_values_do_not_leak() {
        let w = ModalityWeights {
            color: 1.0,
            ir: 1.0,
        };
        let r = confirm(
            f64::NAN,
            &ImageScores {
                color: Some(f64::NAN),
                ir: None,
            },
            w,
            &ConfirmSpec::default(),
        );
        assert_eq!(r.confidence, 0.0);
        assert!(r.depth_only());
        assert!(ConfirmSpec::new(f64::INFINITY).is_err());
    }
}
