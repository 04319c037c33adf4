//! The training record of Sunlit's model file ([`sunlit_hog::ModelFile`], which the detector reads): what data a
//! model was trained on, how, and its validation figures. OpenCV export goes through
//! `sunlit_hog::Model::to_opencv_yaml`.

use crate::svm::{LinearSvm, SvmOptions, SvmReport};
use crate::{Result, TrainError};
use serde::{Deserialize, Serialize};
use sunlit_hog::HogParams;

pub use sunlit_hog::model_file::{FORMAT, VERSION};

/// Counts of the data a model was trained on.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DataCounts {
    /// Positive crops used.
    pub positive_crops: usize,
    /// Distinct source images of those crops ([`crate::split::source_key`]).
    pub positive_sources: usize,
    /// Positive windows trained on (crops and their mirrors).
    pub positive_windows: usize,
    /// Crops whose mirror was already in the set (not mirrored again).
    pub positive_mirrors_present: usize,
    /// Negative images used.
    pub negative_images: usize,
    /// Random negative windows drawn from them.
    pub random_negatives: usize,
    /// Hard negatives added by each mining round.
    pub hard_negatives: Vec<usize>,
    /// Files skipped, with the reason.
    pub skipped: Vec<String>,
}

/// Window-level validation figures.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ValidationFigures {
    /// Held-out positive windows.
    pub positive_windows: usize,
    /// Held-out negative windows scanned.
    pub negative_windows: usize,
    /// Miss rate at 1e-4 false positives per window (Dalal & Triggs' reference point).
    pub miss_rate_at_1e_4_fppw: Option<f64>,
    /// Miss rate at 1e-3 false positives per window.
    pub miss_rate_at_1e_3_fppw: Option<f64>,
    /// Miss rate of `opencv-default` on the same windows, when computed.
    pub opencv_default_miss_rate_at_1e_4_fppw: Option<f64>,
}

/// How a model was trained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingMetadata {
    /// Free text naming the data (e.g. the folders).
    pub data: String,
    /// Seed of the split, the sampling and the solver.
    pub seed: u64,
    /// Hard-negative mining rounds.
    pub rounds: usize,
    /// The solver's options.
    pub svm: SvmOptions,
    /// Share of source images held out.
    pub validation_fraction: f64,
    /// What was trained on.
    pub train: DataCounts,
    /// What was held out.
    pub validation_data: DataCounts,
    /// Solver report of the initial training and of each mining round.
    pub solver: Vec<SvmReport>,
    /// Window-level figures on the held-out data.
    pub validation: ValidationFigures,
    /// Added to the SVM's bias by calibration on training scenes (already included in `bias`).
    #[serde(default)]
    pub bias_offset: f64,
    /// Source keys of the validation positives and names of the validation negative images, so evaluation can
    /// use exactly the held-out data.
    pub validation_positive_sources: Vec<String>,
    /// See `validation_positive_sources`.
    pub validation_negative_images: Vec<String>,
}

/// A model file as the trainer writes it: Sunlit's model format ([`sunlit_hog::ModelFile`]) with its typed
/// training record.
///
/// ```
/// use sunlit_train::model::{SunlitModel, TrainedModel};
/// let m = SunlitModel::new("tiny", sunlit_hog::HogParams::default(), vec![0.0; 3780], -1.0, None).unwrap();
/// let json = m.to_json().unwrap();
/// assert_eq!(SunlitModel::from_json(&json).unwrap(), m);
/// assert_eq!(m.svm().weights.len(), 3780);
/// ```
pub type SunlitModel = sunlit_hog::ModelFile<TrainingMetadata>;

/// What the trainer adds to a model file: built from a classifier, and its classifier part.
pub trait TrainedModel: Sized {
    /// From a trained classifier.
    fn from_svm(
        name: &str,
        hog: HogParams,
        svm: &LinearSvm,
        training: Option<TrainingMetadata>,
    ) -> Result<Self>;
    /// The classifier part.
    fn svm(&self) -> LinearSvm;
}

impl TrainedModel for SunlitModel {
    fn from_svm(
        name: &str,
        hog: HogParams,
        svm: &LinearSvm,
        training: Option<TrainingMetadata>,
    ) -> Result<Self> {
        SunlitModel::new(name, hog, svm.weights.clone(), svm.bias, training).map_err(|e| {
            TrainError::Model {
                field: "hog".into(),
                reason: e.to_string(),
            }
        })
    }

    fn svm(&self) -> LinearSvm {
        LinearSvm {
            weights: self.weights.clone(),
            bias: self.bias,
        }
    }
}
