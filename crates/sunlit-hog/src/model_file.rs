//! Sunlit's model file: HOG geometry, person box, weights, bias and (optionally) how the model was trained, as
//! JSON. It is what the detector reads, so it lives here; the trainer (`sunlit-train`) writes it with its typed
//! training record, and a detector that only loads models reads that record as plain JSON.

use crate::{default_person_box, HogError, HogParams, Model, Result};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use sunlit_core::BBox;

/// Value of the `format` field.
pub const FORMAT: &str = "sunlit-hog-model";
/// Current `version`.
pub const VERSION: u32 = 1;

fn bad(field: impl Into<String>, reason: impl Into<String>) -> HogError {
    HogError::Parse {
        line: 0,
        field: field.into(),
        reason: reason.into(),
    }
}

/// A HOG + linear SVM model as Sunlit stores it; `T` is the training record (any JSON for a reader that does
/// not need it).
///
/// ```
/// use sunlit_hog::{HogParams, ModelFile};
/// let m = ModelFile::<()>::new("tiny", HogParams::default(), vec![0.0; 3780], -1.0, None).unwrap();
/// let json = m.to_json().unwrap();
/// assert_eq!(ModelFile::<()>::from_json(&json).unwrap(), m);
/// assert!(m.to_hog_model().unwrap().to_opencv_yaml().starts_with("%YAML:1.0"));
/// assert!(ModelFile::<()>::from_json(&json.replace("sunlit-hog-model", "other")).is_err());
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelFile<T = serde_json::Value> {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`VERSION`].
    pub version: u32,
    /// The model's name.
    pub name: String,
    /// Window, cell, block and bin geometry.
    pub hog: HogParams,
    /// The tight person box inside the window (window pixels).
    pub person_box: BBox,
    /// SVM bias.
    pub bias: f32,
    /// SVM weights, in OpenCV's descriptor order.
    pub weights: Vec<f32>,
    /// How the model was trained.
    pub training: Option<T>,
}

impl<T: Serialize + DeserializeOwned> ModelFile<T> {
    /// A model with the default person box of its window; checked like a parsed file.
    pub fn new(
        name: &str,
        hog: HogParams,
        weights: Vec<f32>,
        bias: f32,
        training: Option<T>,
    ) -> Result<Self> {
        let m = Self {
            format: FORMAT.into(),
            version: VERSION,
            name: name.into(),
            person_box: default_person_box(hog.window),
            hog,
            bias,
            weights,
            training,
        };
        m.to_hog_model()?;
        Ok(m)
    }

    /// Parses and checks a model file; errors name the line and column or the field.
    pub fn from_json(text: &str) -> Result<Self> {
        let m: Self = serde_json::from_str(text).map_err(|e| {
            bad(
                format!("line {} column {}", e.line(), e.column()),
                e.to_string(),
            )
        })?;
        if m.format != FORMAT {
            return Err(bad(
                "format",
                format!("expected `{FORMAT}`, got `{}`", m.format),
            ));
        }
        if m.version != VERSION {
            return Err(bad("version", format!("unsupported version {}", m.version)));
        }
        m.to_hog_model()?;
        Ok(m)
    }

    /// Pretty JSON; the same model always gives the same bytes.
    pub fn to_json(&self) -> Result<String> {
        let mut s = serde_json::to_string_pretty(self).map_err(|e| bad("json", e.to_string()))?;
        s.push('\n');
        Ok(s)
    }

    /// The detector model (checks weights against the HOG geometry).
    pub fn to_hog_model(&self) -> Result<Model> {
        let hog = |e: HogError| bad("hog", e.to_string());
        Model::new(self.hog.clone(), self.weights.clone(), self.bias)
            .map_err(hog)?
            .with_person_box(self.person_box)
            .map_err(hog)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_files_name_the_field() {
        let m =
            ModelFile::<()>::new("x", HogParams::default(), vec![0.5; 3780], 0.0, None).unwrap();
        let good = m.to_json().unwrap();
        let e = ModelFile::<()>::from_json(&good.replace(FORMAT, "other")).unwrap_err();
        assert!(e.to_string().contains("format"), "{e}");
        let e = ModelFile::<()>::from_json(&good.replace("\"version\": 1", "\"version\": 7"))
            .unwrap_err();
        assert!(e.to_string().contains("version 7"), "{e}");
        let mut short = m.clone();
        short.weights.pop();
        let e = ModelFile::<()>::from_json(&short.to_json().unwrap()).unwrap_err();
        assert!(e.to_string().contains("hog"), "{e}");
        assert!(ModelFile::<()>::from_json("{")
            .unwrap_err()
            .to_string()
            .contains("line 1"));
        assert!(
            ModelFile::<()>::new("x", HogParams::default(), vec![f32::NAN; 3780], 0.0, None)
                .is_err()
        );
    }

    #[test]
    fn a_reader_without_the_trainer_keeps_the_training_record_as_json() {
        #[derive(Debug, PartialEq, Serialize, Deserialize)]
        struct Record {
            seed: u64,
        }
        let m = ModelFile::new(
            "x",
            HogParams::default(),
            vec![0.25; 3780],
            0.5,
            Some(Record { seed: 7 }),
        )
        .unwrap();
        let plain = ModelFile::<serde_json::Value>::from_json(&m.to_json().unwrap()).unwrap();
        assert_eq!(plain.training, Some(serde_json::json!({"seed": 7})));
        assert_eq!(plain.to_hog_model().unwrap(), m.to_hog_model().unwrap());
    }
}
