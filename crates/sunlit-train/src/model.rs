//! Sunlit's model file: HOG geometry, person box, weights, bias and how the model was trained, as JSON.
//! OpenCV export goes through `sunlit_hog::Model::to_opencv_yaml`.

use crate::svm::{LinearSvm, SvmOptions, SvmReport};
use crate::{Result, TrainError};
use serde::{Deserialize, Serialize};
use sunlit_core::BBox;
use sunlit_hog::HogParams;

/// Value of the `format` field.
pub const FORMAT: &str = "sunlit-hog-model";
/// Current `version`.
pub const VERSION: u32 = 1;

/// Counts of the data a model was trained on.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DataCounts {
    pub positive_crops: usize,
    pub positive_sources: usize,
    pub positive_windows: usize,
    /// Crops whose mirror was already in the set (not mirrored again).
    pub positive_mirrors_present: usize,
    pub negative_images: usize,
    pub random_negatives: usize,
    /// Hard negatives added by each mining round.
    pub hard_negatives: Vec<usize>,
    /// Files skipped, with the reason.
    pub skipped: Vec<String>,
}

/// Window-level validation figures.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ValidationFigures {
    pub positive_windows: usize,
    pub negative_windows: usize,
    /// Miss rate at 1e-4 false positives per window (Dalal & Triggs' reference point).
    pub miss_rate_at_1e_4_fppw: Option<f64>,
    pub miss_rate_at_1e_3_fppw: Option<f64>,
    /// Miss rate of `opencv-default` on the same windows, when computed.
    pub opencv_default_miss_rate_at_1e_4_fppw: Option<f64>,
}

/// How a model was trained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingMetadata {
    /// Free text naming the data (e.g. the folders).
    pub data: String,
    pub seed: u64,
    pub rounds: usize,
    pub svm: SvmOptions,
    pub validation_fraction: f64,
    pub train: DataCounts,
    pub validation_data: DataCounts,
    /// Solver report of the initial training and of each mining round.
    pub solver: Vec<SvmReport>,
    pub validation: ValidationFigures,
    /// Added to the SVM's bias by calibration on training scenes (already included in `bias`).
    #[serde(default)]
    pub bias_offset: f64,
    /// Source keys of the validation positives and names of the validation negative images, so evaluation can
    /// use exactly the held-out data.
    pub validation_positive_sources: Vec<String>,
    pub validation_negative_images: Vec<String>,
}

/// A HOG + linear SVM model as Sunlit stores it.
///
/// ```
/// use sunlit_train::model::SunlitModel;
/// let m = SunlitModel::new("tiny", sunlit_hog::HogParams::default(), vec![0.0; 3780], -1.0, None).unwrap();
/// let json = m.to_json().unwrap();
/// assert_eq!(SunlitModel::from_json(&json).unwrap(), m);
/// assert!(m.to_hog_model().unwrap().to_opencv_yaml().starts_with("%YAML:1.0"));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SunlitModel {
    pub format: String,
    pub version: u32,
    pub name: String,
    pub hog: HogParams,
    /// The tight person box inside the window (window pixels).
    pub person_box: BBox,
    pub bias: f32,
    /// In OpenCV's descriptor order.
    pub weights: Vec<f32>,
    pub training: Option<TrainingMetadata>,
}

impl SunlitModel {
    /// A model with the default person box of its window; checked like a parsed file.
    pub fn new(
        name: &str,
        hog: HogParams,
        weights: Vec<f32>,
        bias: f32,
        training: Option<TrainingMetadata>,
    ) -> Result<Self> {
        let m = Self {
            format: FORMAT.into(),
            version: VERSION,
            name: name.into(),
            person_box: sunlit_hog::default_person_box(hog.window),
            hog,
            bias,
            weights,
            training,
        };
        m.to_hog_model()?;
        Ok(m)
    }

    /// From a trained classifier.
    pub fn from_svm(
        name: &str,
        hog: HogParams,
        svm: &LinearSvm,
        training: Option<TrainingMetadata>,
    ) -> Result<Self> {
        Self::new(name, hog, svm.weights.clone(), svm.bias, training)
    }

    /// The classifier part.
    pub fn svm(&self) -> LinearSvm {
        LinearSvm {
            weights: self.weights.clone(),
            bias: self.bias,
        }
    }

    /// Parses and checks a model file.
    pub fn from_json(text: &str) -> Result<Self> {
        let m: Self = serde_json::from_str(text).map_err(|e| TrainError::Model {
            field: format!("line {} column {}", e.line(), e.column()),
            reason: e.to_string(),
        })?;
        if m.format != FORMAT {
            return Err(TrainError::Model {
                field: "format".into(),
                reason: format!("expected `{FORMAT}`, got `{}`", m.format),
            });
        }
        if m.version != VERSION {
            return Err(TrainError::Model {
                field: "version".into(),
                reason: format!("unsupported version {}", m.version),
            });
        }
        m.to_hog_model()?;
        Ok(m)
    }

    /// Pretty JSON; the same model always gives the same bytes.
    pub fn to_json(&self) -> Result<String> {
        let mut s = serde_json::to_string_pretty(self).map_err(|e| TrainError::Model {
            field: "json".into(),
            reason: e.to_string(),
        })?;
        s.push('\n');
        Ok(s)
    }

    /// The detector model (checks weights against the HOG geometry).
    pub fn to_hog_model(&self) -> Result<sunlit_hog::Model> {
        let bad = |e: sunlit_hog::HogError| TrainError::Model {
            field: "hog".into(),
            reason: e.to_string(),
        };
        sunlit_hog::Model::new(self.hog.clone(), self.weights.clone(), self.bias)
            .map_err(bad)?
            .with_person_box(self.person_box)
            .map_err(bad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_files_name_the_field() {
        let m = SunlitModel::new("x", HogParams::default(), vec![0.5; 3780], 0.0, None).unwrap();
        let good = m.to_json().unwrap();
        let e = SunlitModel::from_json(&good.replace(FORMAT, "other")).unwrap_err();
        assert!(e.to_string().contains("format"), "{e}");
        let mut short = m.clone();
        short.weights.pop();
        let e = SunlitModel::from_json(&short.to_json().unwrap()).unwrap_err();
        assert!(e.to_string().contains("hog"), "{e}");
        assert!(SunlitModel::from_json("{")
            .unwrap_err()
            .to_string()
            .contains("line 1"));
        assert!(
            SunlitModel::new("x", HogParams::default(), vec![f32::NAN; 3780], 0.0, None).is_err()
        );
    }
}
