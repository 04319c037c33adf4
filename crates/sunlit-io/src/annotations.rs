//! Ground-truth, prediction and condition files by path (formats: `sunlit_eval::annotations`, `FORMATS.md`), and
//! scoring such files as `sunlit eval` does ([`score_files`]).
//!
//! Errors name the file and, from the parser, the line: `gt.txt: line 3: negative or zero box size 10 x -4`.
//!
//! ```no_run
//! let gt = sunlit_io::annotations::read_ground_truth("seq/gt/gt.txt".as_ref()).unwrap();
//! let pred = sunlit_io::annotations::read_predictions("out/tracks.txt".as_ref()).unwrap();
//! println!("{} frames, {} predicted frames", gt.frames.len(), pred.frames.len());
//! ```

use crate::{IoError, Result};
use std::path::Path;
use sunlit_eval::annotations::{self, ConditionRange, GroundTruth, Predictions};
use sunlit_eval::evaluate::{check_frames, evaluate, EvalReport, EvalSpec, PredictionSet};
use sunlit_eval::EvalError;

fn parse<T>(path: &Path, f: impl FnOnce(&str) -> std::result::Result<T, EvalError>) -> Result<T> {
    let text = crate::files::read_text(path)?;
    f(&text).map_err(|e| invalid(path, e))
}

/// Ground truth in any supported format: MOTChallenge `gt.txt`, CVML XML, Sunlit GT JSON lines.
pub fn read_ground_truth(path: &Path) -> Result<GroundTruth> {
    parse(path, |t| {
        annotations::parse_ground_truth_with(t, &crate::limits())
    })
}

/// Predictions in any supported format: `sunlit detect` / `sunlit run` JSON lines, MOT results, `tracks.txt`.
pub fn read_predictions(path: &Path) -> Result<Predictions> {
    read_predictions_of(path, None)
}

/// [`read_predictions`], only the detections of `modality` when given (`ir`, `color`, `depth`: see
/// [`annotations::parse_predictions_of`]).
pub fn read_predictions_of(path: &Path, modality: Option<&str>) -> Result<Predictions> {
    parse(path, |t| {
        annotations::parse_predictions_of(t, &crate::limits(), modality)
    })
}

/// A conditions file: `first[-last] condition [illuminance_lux]` per line.
pub fn read_conditions(path: &Path) -> Result<Vec<ConditionRange>> {
    parse(path, annotations::parse_conditions)
}

/// Prediction files as labelled sets for [`sunlit_eval::evaluate::evaluate`], in order: each `(path, label)`
/// read, labelled (`None`: the file's modality, else its file stem), and checked against `gt`'s frames so an error
/// names its file. Repeated labels get `#k` (`ir`, `ir#2`): they name table columns and plot series.
pub fn read_prediction_sets(
    files: &[(&Path, Option<&str>)],
    gt: &GroundTruth,
    spec: &EvalSpec,
) -> Result<Vec<PredictionSet>> {
    let files: Vec<_> = files.iter().map(|&(p, l)| (p, l, None)).collect();
    read_prediction_sets_of(&files, gt, spec)
}

/// [`read_prediction_sets`] with a modality per file (`(path, label, modality)`): only that modality's
/// detections are read from it ([`read_predictions_of`]), and it labels the set when no label is given.
pub fn read_prediction_sets_of(
    files: &[(&Path, Option<&str>, Option<&str>)],
    gt: &GroundTruth,
    spec: &EvalSpec,
) -> Result<Vec<PredictionSet>> {
    let mut sets: Vec<PredictionSet> = Vec::with_capacity(files.len());
    for &(path, label, modality) in files {
        let preds = read_predictions_of(path, modality)?;
        let label = match label {
            Some(l) => l.to_owned(),
            None => preds
                .modality()
                .map(str::to_owned)
                .or_else(|| path.file_stem().map(|s| s.to_string_lossy().into_owned()))
                .unwrap_or_else(|| "predictions".into()),
        };
        let mut set = PredictionSet::new(label, preds);
        check_frames(gt, &set, spec).map_err(|e| invalid(path, e))?;
        if sets.iter().any(|s| s.label == set.label) {
            set.label = format!("{}#{}", set.label, sets.len() + 1);
        }
        sets.push(set);
    }
    Ok(sets)
}

/// What `sunlit eval` computes, from files: the ground truth (with the conditions file's ranges applied, when
/// given) against the prediction files of [`read_prediction_sets`]. The report is what `report.json` holds
/// (`sunlit_eval::report::json`).
///
/// ```no_run
/// use sunlit_eval::evaluate::EvalSpec;
/// let gt = std::path::Path::new("seq/gt/gt.txt");
/// let r = sunlit_io::annotations::score_files(gt, &[("out/tracks.txt".as_ref(), None)], None, &EvalSpec::default())?;
/// println!("{}", sunlit_eval::report::table(&r));
/// # Ok::<(), sunlit_io::IoError>(())
/// ```
pub fn score_files(
    gt_path: &Path,
    predictions: &[(&Path, Option<&str>)],
    conditions: Option<&Path>,
    spec: &EvalSpec,
) -> Result<EvalReport> {
    let mut gt = read_ground_truth(gt_path)?;
    if let Some(c) = conditions {
        gt.apply_conditions(&read_conditions(c)?);
    }
    let sets = read_prediction_sets(predictions, &gt, spec)?;
    evaluate(&gt, &sets, spec).map_err(|e| invalid(gt_path, e))
}

fn invalid(path: &Path, e: EvalError) -> IoError {
    IoError::Invalid {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_file_and_line() {
        let dir =
            std::env::temp_dir().join(format!("sunlit-io-annotations-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("gt.txt");
        std::fs::write(&p, "1,1,0,0,10,20\n2,1,0,0,10,-4\n").unwrap();
        let e = read_ground_truth(&p).unwrap_err().to_string();
        assert!(
            e.contains("gt.txt") && e.contains("line 2") && e.contains("-4"),
            "{e}"
        );
        std::fs::write(&p, b"1,1,0,0,10,20\n\xff\n").unwrap();
        let e = read_predictions(&p).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("UTF-8"), "{e}");
        let missing = dir.join("none.txt");
        assert!(read_conditions(&missing)
            .unwrap_err()
            .to_string()
            .contains("none.txt"));
        // an empty ground-truth file is its own error, not the prediction file's
        std::fs::write(&p, "").unwrap();
        let e = read_ground_truth(&p).unwrap_err().to_string();
        assert!(
            e.contains("gt.txt") && e.contains("no ground-truth frames"),
            "{e}"
        );
        assert!(read_predictions(&p).unwrap().warnings[0]
            .message
            .contains("no predictions"));
        std::fs::write(&p, "1-10 dark 2.5\n").unwrap();
        assert_eq!(read_conditions(&p).unwrap()[0].last, 10);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
