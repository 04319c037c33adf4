//! Scoring prediction sets against ground truth: frame metrics by condition, curves, and tracking metrics.
//!
//! ```
//! use sunlit_eval::annotations::{parse_ground_truth, parse_predictions};
//! use sunlit_eval::evaluate::{evaluate, EvalSpec, PredictionSet};
//! let gt = parse_ground_truth(r#"{"frame":1,"condition":"dark","boxes":[{"box":[0,0,10,20]}]}
//! {"frame":2,"condition":"dark"}"#).unwrap();
//! let pred = parse_predictions(r#"{"frame":1,"timestamp_ns":0,"modality":"ir","detections":[{"window":[0,0,10,20],"box":[0,0,10,20],"score":1.0,"kept":true}]}
//! {"frame":2,"timestamp_ns":1,"modality":"ir","detections":[{"window":[5,5,10,20],"box":[5,5,10,20],"score":0.5,"kept":false}]}"#).unwrap();
//! let report = evaluate(&gt, &[PredictionSet::new("ir", pred)], &EvalSpec::default()).unwrap();
//! let dark = &report.conditions[0];
//! assert_eq!(dark.condition, "dark");
//! assert_eq!(dark.counts[0].ratio(), Some(1.0)); // found the person, and the rejected box does not count
//! ```

use crate::annotations::{
    frame_label, image_key, GroundTruth, GtFormat, PredFormat, PredFrame, Predictions, Warning,
};
use crate::curves::Curves;
use crate::frames::Counts;
use crate::matching::{match_frame, MatchSpec};
use crate::mot::{evaluate_tracks_with, MotMetrics, TrackBox};
use crate::EvalError;
use serde::Serialize;
use std::collections::HashMap;
use sunlit_core::Limits;

/// Validated evaluation options.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct EvalSpec {
    /// How predictions are matched to ground truth.
    pub matching: MatchSpec,
    /// Frame metrics count predictions with score ≥ this (curves use every prediction).
    min_score: Option<f64>,
    /// Added to the number an image name gives (see [`EvalSpec::with_frame_offset`]).
    #[serde(skip_serializing_if = "is_zero")]
    frame_offset: i64,
    /// Bounds the tracking metrics' assignment work per frame.
    #[serde(skip)]
    limits: Limits,
}

fn is_zero(n: &i64) -> bool {
    *n == 0
}

impl EvalSpec {
    /// Options matching as `matching` says and counting frame metrics over predictions scoring at least
    /// `min_score` (all when `None`); a non-finite `min_score` is [`EvalError::Spec`].
    pub fn new(matching: MatchSpec, min_score: Option<f64>) -> Result<Self, EvalError> {
        if min_score.is_some_and(|s| !s.is_finite()) {
            return Err(EvalError::Spec {
                field: "min_score",
                reason: "not finite".into(),
            });
        }
        Ok(EvalSpec {
            matching,
            min_score,
            frame_offset: 0,
            limits: Limits::DEFAULT,
        })
    }
    /// The same options within `limits` (default: [`Limits::DEFAULT`]).
    pub fn with_limits(mut self, limits: Limits) -> Self {
        self.limits = limits;
        self
    }
    /// The resource limits checked while evaluating.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }
    /// The score threshold of the frame metrics.
    pub fn min_score(&self) -> Option<f64> {
        self.min_score
    }
    /// Predictions that name an image (`sunlit detect` output) and ground truth that numbers its frames (MOTChallenge,
    /// CVML) are paired by the number at the end of the image's name plus `offset`: MOT's `img1/000001.jpg` is
    /// frame 1 with offset 0; a sequence whose images count from 0 (`frame_0000.png`, as PETS's) against ground truth
    /// counting from 1 needs offset 1.
    pub fn with_frame_offset(mut self, offset: i64) -> Self {
        self.frame_offset = offset;
        self
    }
    /// See [`EvalSpec::with_frame_offset`].
    pub fn frame_offset(&self) -> i64 {
        self.frame_offset
    }
}

/// One labelled prediction file (e.g. `color` and `ir`).
#[derive(Debug, Clone, PartialEq)]
pub struct PredictionSet {
    /// Name of the set in the report.
    pub label: String,
    /// Its predictions.
    pub predictions: Predictions,
}

impl PredictionSet {
    /// A set named `label`.
    pub fn new(label: impl Into<String>, predictions: Predictions) -> Self {
        PredictionSet {
            label: label.into(),
            predictions,
        }
    }
}

/// One frame's result for one prediction set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameResult {
    /// The frame: its number and/or image name.
    pub frame: String,
    /// Its condition row (`all` or `unlabelled` without a label).
    pub condition: String,
    /// True positives.
    pub tp: usize,
    /// False positives.
    pub fp: usize,
    /// Missed ground-truth boxes (`fn` in JSON).
    #[serde(rename = "fn")]
    pub fn_: usize,
    /// Predictions on ignored boxes or regions.
    pub ignored: usize,
}

/// Everything measured for one prediction set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SetReport {
    /// The set's name.
    pub label: String,
    /// The format its file was read as.
    pub format: PredFormat,
    /// Totals over every frame.
    pub overall: Counts,
    /// PR and MR–FPPI curves.
    pub curves: Curves,
    /// CLEAR-MOT / IDF1 when the ground truth has ids and the predictions track ids.
    pub tracking: Option<MotMetrics>,
    /// Per ground-truth frame, in order.
    pub frames: Vec<FrameResult>,
    /// Lines of the prediction file that were skipped.
    pub warnings: Vec<Warning>,
}

/// One row of the paper's table: a condition, its illuminance, and counts per prediction set (in set order).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConditionRow {
    /// The condition label.
    pub condition: String,
    /// Mean illuminance of the condition's frames that give one.
    pub illuminance_lux: Option<f64>,
    /// Totals over the condition's frames, one per prediction set.
    pub counts: Vec<Counts>,
}

/// The whole evaluation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalReport {
    /// The options evaluated with.
    pub spec: EvalSpec,
    /// The ground truth's format.
    pub gt_format: GtFormat,
    /// Ground-truth frames.
    pub num_frames: usize,
    /// The prediction sets' labels, in order.
    pub labels: Vec<String>,
    /// Rows in order of first appearance; conditionless frames form the row `all` when no frame has a condition,
    /// else `unlabelled`.
    pub conditions: Vec<ConditionRow>,
    /// One report per prediction set, in order.
    pub sets: Vec<SetReport>,
    /// Lines of the ground truth that were skipped.
    pub gt_warnings: Vec<Warning>,
}

/// For each ground-truth frame (in order), the prediction frame that refers to it.
/// Frames with a modality are only paired with prediction sets of that modality (labels on IR and colour images).
/// The frame number at the end of an image's file stem (`img1/000042.jpg` → 42, `frame_0007.png` → 7).
pub fn trailing_frame_number(image: &str) -> Option<u64> {
    let stem = image_key(image);
    let digits = stem.len() - stem.trim_end_matches(|c: char| c.is_ascii_digit()).len();
    stem[stem.len() - digits..].parse().ok()
}

fn align<'a>(
    gt: &GroundTruth,
    preds: &'a Predictions,
    modality: Option<&str>,
    frame_offset: i64,
) -> Result<Vec<Option<&'a PredFrame>>, EvalError> {
    let usable = |k: usize| match (&gt.frames[k].modality, modality) {
        (Some(m), Some(want)) => m == want,
        _ => true,
    };
    let mut by_num: HashMap<u64, usize> = HashMap::new();
    let mut by_key: HashMap<&str, usize> = HashMap::new();
    for (k, f) in gt.frames.iter().enumerate() {
        if !usable(k) {
            continue;
        }
        if let Some(n) = f.frame {
            by_num.insert(n, k);
        }
        if let Some(i) = &f.image {
            by_key.insert(image_key(i), k);
        }
    }
    let mut out: Vec<Option<&PredFrame>> = vec![None; gt.frames.len()];
    for p in &preds.frames {
        let hit = match (p.frame, &p.image) {
            (Some(n), _) if !by_num.is_empty() => by_num.get(&n),
            (_, Some(i)) if !by_key.is_empty() => by_key.get(image_key(i)),
            // image names against frame numbers: the name's trailing number is the frame
            (None, Some(i)) if !by_num.is_empty() => trailing_frame_number(i)
                .and_then(|n| u64::try_from(n as i128 + frame_offset as i128).ok())
                .and_then(|n| by_num.get(&n)),
            _ => None,
        };
        let Some(&k) = hit else {
            let mut frame = frame_label(p.frame, p.image.as_deref());
            if let (None, Some(i), false) = (p.frame, &p.image, by_num.is_empty()) {
                frame = match trailing_frame_number(i) {
                    Some(n) => format!(
                        "{frame} (frame {} by the number its name ends in, with frame offset {frame_offset})",
                        n as i128 + frame_offset as i128
                    ),
                    None => format!("{frame} (its name ends in no frame number)"),
                };
            }
            return Err(EvalError::UnknownFrame {
                line: p.line,
                frame,
            });
        };
        if out[k].is_some() {
            return Err(EvalError::DuplicateFrame {
                line: p.line,
                frame: frame_label(p.frame, p.image.as_deref()),
            });
        }
        out[k] = Some(p);
    }
    Ok(out)
}

fn condition_name(c: &Option<String>, none_labelled: bool) -> String {
    match c {
        Some(c) => c.clone(),
        None if none_labelled => "all".into(),
        None => "unlabelled".into(),
    }
}

/// The modality a set's predictions come from: named in the file, else by a label `ir` / `color`.
fn set_modality(set: &PredictionSet) -> Option<String> {
    set.predictions
        .modality()
        .map(str::to_owned)
        .or_else(|| matches!(set.label.as_str(), "ir" | "color").then(|| set.label.clone()))
}

/// Checks that every predicted frame refers to a ground-truth frame, once (cheap; lets a caller name the file
/// an [`evaluate`] error would point into).
pub fn check_frames(
    gt: &GroundTruth,
    set: &PredictionSet,
    spec: &EvalSpec,
) -> Result<(), EvalError> {
    align(
        gt,
        &set.predictions,
        set_modality(set).as_deref(),
        spec.frame_offset,
    )
    .map(|_| ())
}

/// Evaluates every prediction set against `gt`. Errors name the prediction line of an unknown or repeated frame.
pub fn evaluate(
    gt: &GroundTruth,
    sets: &[PredictionSet],
    spec: &EvalSpec,
) -> Result<EvalReport, EvalError> {
    let mut cond_order: Vec<String> = Vec::new();
    let mut cond_of_frame: Vec<usize> = Vec::with_capacity(gt.frames.len());
    let mut lux: Vec<(f64, usize)> = Vec::new();
    let none_labelled = gt.frames.iter().all(|f| f.condition.is_none());
    for f in &gt.frames {
        let name = condition_name(&f.condition, none_labelled);
        let k = match cond_order.iter().position(|c| *c == name) {
            Some(k) => k,
            None => {
                cond_order.push(name);
                lux.push((0.0, 0));
                cond_order.len() - 1
            }
        };
        if let Some(l) = f.illuminance_lux {
            lux[k].0 += l;
            lux[k].1 += 1;
        }
        cond_of_frame.push(k);
    }
    let mut rows: Vec<ConditionRow> = cond_order
        .iter()
        .zip(&lux)
        .map(|(c, &(s, n))| ConditionRow {
            condition: c.clone(),
            illuminance_lux: (n > 0).then(|| s / n as f64),
            counts: Vec::new(),
        })
        .collect();

    let mut reports = Vec::with_capacity(sets.len());
    for set in sets {
        let modality = set_modality(set);
        let aligned = align(gt, &set.predictions, modality.as_deref(), spec.frame_offset)?;
        let mut per_cond = vec![Counts::default(); rows.len()];
        let mut overall = Counts::default();
        let mut scored = Vec::new();
        let mut num_gt = 0;
        let mut num_images = 0;
        let mut frames = Vec::with_capacity(gt.frames.len());
        let mut gt_tracks = Vec::new();
        let mut hyp_tracks = Vec::new();
        let mut tracks_ok = gt
            .frames
            .iter()
            .flat_map(|f| &f.boxes)
            .all(|b| b.id.is_some());
        for (k, (g, p)) in gt.frames.iter().zip(&aligned).enumerate() {
            if let (Some(m), Some(want)) = (&g.modality, &modality) {
                if m != want {
                    continue; // labels made on the other camera's image
                }
            }
            let preds = p.map(|p| p.boxes.as_slice()).unwrap_or(&[]);
            let m = match_frame(g, preds, &spec.matching);
            num_gt += m.num_gt;
            num_images += 1;
            scored.extend_from_slice(&m.outcomes);
            let (tp, fp, fn_) = match spec.min_score {
                None => (m.tp, m.fp, m.fn_),
                Some(t) => {
                    let kept: Vec<_> = preds.iter().copied().filter(|b| b.score >= t).collect();
                    let m2 = match_frame(g, &kept, &spec.matching);
                    (m2.tp, m2.fp, m2.fn_)
                }
            };
            per_cond[cond_of_frame[k]].add_frame(tp, fp, fn_);
            overall.add_frame(tp, fp, fn_);
            frames.push(FrameResult {
                frame: frame_label(g.frame, g.image.as_deref()),
                condition: rows[cond_of_frame[k]].condition.clone(),
                tp,
                fp,
                fn_,
                ignored: m.ignored,
            });
            if tracks_ok {
                // Tracking drops ignore boxes and predictions on them (as the MOTChallenge kit does).
                let fno = g.frame.unwrap_or(k as u64 + 1);
                for b in g.boxes.iter().filter(|b| !b.ignore) {
                    gt_tracks.push(TrackBox {
                        frame: fno,
                        id: b.id.unwrap_or(0),
                        bbox: b.bbox,
                    });
                }
                for (j, b) in preds.iter().enumerate() {
                    match b.track_id {
                        Some(id) if m.outcomes[j].1 != crate::matching::Outcome::Ignored => {
                            hyp_tracks.push(TrackBox {
                                frame: fno,
                                id,
                                bbox: spec.matching.pick(b),
                            })
                        }
                        Some(_) => {}
                        None => tracks_ok = false,
                    }
                }
            }
        }
        let tracking = if tracks_ok && !gt_tracks.is_empty() && !hyp_tracks.is_empty() {
            Some(evaluate_tracks_with(
                &gt_tracks,
                &hyp_tracks,
                spec.matching.iou(),
                &spec.limits,
            )?)
        } else {
            None
        };
        for (row, c) in rows.iter_mut().zip(per_cond) {
            row.counts.push(c);
        }
        reports.push(SetReport {
            label: set.label.clone(),
            format: set.predictions.format,
            overall,
            curves: Curves::from_scored(&scored, num_gt, num_images),
            tracking,
            frames,
            warnings: set.predictions.warnings.clone(),
        });
    }
    Ok(EvalReport {
        spec: *spec,
        gt_format: gt.format,
        num_frames: gt.frames.len(),
        labels: sets.iter().map(|s| s.label.clone()).collect(),
        conditions: rows,
        sets: reports,
        gt_warnings: gt.warnings.clone(),
    })
}
