//! `sunlit.eval.score`: `sunlit eval` on files (`sunlit_io::annotations::score_files`), its report as a dict.

use crate::errors::{io, value};
use crate::json;
use pyo3::prelude::*;
use std::path::PathBuf;
use sunlit_eval::evaluate::EvalSpec;
use sunlit_eval::matching::{MatchOn, MatchSpec};

/// One path or a list of them.
#[derive(FromPyObject)]
pub enum OneOrMany<T> {
    One(T),
    Many(Vec<T>),
}

impl<T> OneOrMany<T> {
    fn into_vec(self) -> Vec<T> {
        match self {
            OneOrMany::One(t) => vec![t],
            OneOrMany::Many(v) => v,
        }
    }
}

/// score(gt_path, pred_path, *, label=None, iou=0.5, match="box", min_score=None, frame_offset=0,
///       conditions=None) -> dict
///
/// Scores predictions against ground truth as `sunlit eval --gt GT --pred PRED ...` does and returns the report
/// it writes to report.json: frame metrics by condition (the paper's table), precision / recall / F1, AP and
/// log-average miss rate, CLEAR-MOT and IDF1 for tracks. gt_path: MOTChallenge gt.txt, CVML XML or Sunlit GT
/// JSON lines; pred_path: one file or a list (`sunlit detect` / `sunlit run` JSON lines, MOT results,
/// tracks.txt), label: one label per file (default: the file's modality, else its stem).
#[pyfunction]
#[pyo3(signature = (
    gt_path, pred_path, *, label = None, iou = MatchSpec::default().iou(), r#match = None, min_score = None,
    frame_offset = 0, conditions = None
))]
#[allow(clippy::too_many_arguments)]
pub fn score<'py>(
    py: Python<'py>,
    gt_path: PathBuf,
    pred_path: OneOrMany<PathBuf>,
    label: Option<OneOrMany<String>>,
    iou: f64,
    r#match: Option<&str>,
    min_score: Option<f64>,
    frame_offset: i64,
    conditions: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let on = match r#match {
        Some(m) => m.parse::<MatchOn>().map_err(value)?,
        None => MatchSpec::default().on(),
    };
    let spec = EvalSpec::new(MatchSpec::new(iou, on).map_err(value)?, min_score)
        .map_err(value)?
        .with_frame_offset(frame_offset);
    let preds = pred_path.into_vec();
    if preds.is_empty() {
        return Err(value("pred_path: no prediction files"));
    }
    let labels = label.map(OneOrMany::into_vec).unwrap_or_default();
    if labels.len() > preds.len() {
        return Err(value(format!(
            "{} labels given for {} prediction files",
            labels.len(),
            preds.len()
        )));
    }
    let files: Vec<(&std::path::Path, Option<&str>)> = preds
        .iter()
        .enumerate()
        .map(|(k, p)| (p.as_path(), labels.get(k).map(String::as_str)))
        .collect();
    let report = py.detach(|| {
        let r = sunlit_io::annotations::score_files(&gt_path, &files, conditions.as_deref(), &spec)
            .map_err(io)?;
        sunlit_eval::report::json(&r).map_err(value)
    })?;
    json::from_str(py, &report)
}
