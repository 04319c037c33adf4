//! Per-frame matching of predictions to ground truth: greedy by score, one match per object, ignore regions.
//!
//! Predictions are taken in decreasing score (ties in input order). Each takes the unmatched, non-ignored ground
//! truth box it overlaps most at IoU ≥ the threshold (a true positive). A prediction that finds none but covers an
//! ignore box or ignore region (intersection over the *prediction's* area ≥ the threshold, the Caltech rule, so
//! small detections inside a crowd region are not punished) is ignored: neither true nor false. The rest are false
//! positives; unmatched non-ignored boxes are misses.
//!
//! ```
//! use sunlit_core::BBox;
//! use sunlit_eval::matching::{match_boxes, MatchOn, MatchSpec, Outcome};
//! let spec = MatchSpec::new(0.5, MatchOn::Box).unwrap();
//! let gt = [BBox::new(0.0, 0.0, 10.0, 20.0)];
//! let preds = [(BBox::new(1.0, 0.0, 10.0, 20.0), 0.9), (BBox::new(0.0, 1.0, 10.0, 20.0), 0.8)];
//! let m = match_boxes(&gt, &[], &[], &preds, &spec);
//! assert_eq!((m.tp, m.fp, m.fn_), (1, 1, 0)); // the duplicate is a false positive
//! assert_eq!(m.outcomes[0].1, Outcome::TruePositive);
//! ```

use crate::annotations::{GtFrame, PredBox};
use crate::EvalError;
use serde::Serialize;
use sunlit_core::BBox;

/// Which predicted box is compared with the labels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MatchOn {
    /// The person box inside the detector window (what labels usually outline).
    #[default]
    Box,
    /// The detector window itself.
    Window,
}

impl std::str::FromStr for MatchOn {
    type Err = EvalError;
    fn from_str(s: &str) -> Result<Self, EvalError> {
        match s {
            "box" => Ok(MatchOn::Box),
            "window" => Ok(MatchOn::Window),
            _ => Err(EvalError::Spec {
                field: "match",
                reason: format!("`{s}` is not `box` or `window`"),
            }),
        }
    }
}

/// Validated matching options.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MatchSpec {
    iou: f64,
    on: MatchOn,
}

impl MatchSpec {
    /// `iou` in (0, 1]: the overlap a prediction needs to count as finding an object.
    pub fn new(iou: f64, on: MatchOn) -> Result<Self, EvalError> {
        if !(iou > 0.0 && iou <= 1.0) {
            return Err(EvalError::Spec {
                field: "iou",
                reason: format!("{iou} is not in (0, 1]"),
            });
        }
        Ok(MatchSpec { iou, on })
    }
    /// The IoU a match needs.
    pub fn iou(&self) -> f64 {
        self.iou
    }
    /// Which predicted box is compared.
    pub fn on(&self) -> MatchOn {
        self.on
    }
    /// The box of `p` this spec compares.
    pub fn pick(&self, p: &PredBox) -> BBox {
        match self.on {
            MatchOn::Box => p.bbox,
            MatchOn::Window => p.window,
        }
    }
}

impl Default for MatchSpec {
    fn default() -> Self {
        MatchSpec {
            iou: 0.5,
            on: MatchOn::Box,
        }
    }
}

/// What became of one prediction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Matched a ground-truth box.
    TruePositive,
    /// Matched nothing.
    FalsePositive,
    /// Matched an ignored box or lies in an ignore region: counts neither way.
    Ignored,
}

/// The matching of one frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrameMatch {
    /// True positives.
    pub tp: usize,
    /// False positives.
    pub fp: usize,
    /// Non-ignored ground-truth boxes nobody found.
    pub fn_: usize,
    /// Predictions that counted neither way.
    pub ignored: usize,
    /// Non-ignored ground-truth boxes.
    pub num_gt: usize,
    /// `(score, outcome)` per prediction, in input order.
    pub outcomes: Vec<(f64, Outcome)>,
    /// `gt_of[k]`: the ground-truth index prediction `k` matched.
    pub gt_of: Vec<Option<usize>>,
}

/// Matches scored boxes `preds` to the frame's `gt` boxes (`ignore[k]` marks ignore boxes; missing entries are
/// not ignored) and `ignore_regions`.
pub fn match_boxes(
    gt: &[BBox],
    ignore: &[bool],
    ignore_regions: &[BBox],
    preds: &[(BBox, f64)],
    spec: &MatchSpec,
) -> FrameMatch {
    let is_ignored = |k: usize| ignore.get(k).copied().unwrap_or(false);
    let mut order: Vec<usize> = (0..preds.len()).collect();
    order.sort_by(|&a, &b| preds[b].1.total_cmp(&preds[a].1));
    let mut taken = vec![false; gt.len()];
    let mut m = FrameMatch {
        num_gt: (0..gt.len()).filter(|&k| !is_ignored(k)).count(),
        outcomes: preds
            .iter()
            .map(|p| (p.1, Outcome::FalsePositive))
            .collect(),
        gt_of: vec![None; preds.len()],
        ..FrameMatch::default()
    };
    // candidates through a grid over the ground truth: a crowd frame costs its overlaps, not preds × gt
    let mut grid = crate::overlap::Grid::new(gt);
    let mut near = Vec::new();
    for &k in &order {
        let p = &preds[k].0;
        grid.overlapping(p, &mut near);
        let mut best: Option<(usize, f64)> = None;
        for &g in &near {
            let g = g as usize;
            if taken[g] || is_ignored(g) {
                continue;
            }
            let iou = p.iou(&gt[g]);
            if iou >= spec.iou && best.is_none_or(|(_, bi)| iou > bi) {
                best = Some((g, iou));
            }
        }
        if let Some((g, _)) = best {
            taken[g] = true;
            m.tp += 1;
            m.outcomes[k].1 = Outcome::TruePositive;
            m.gt_of[k] = Some(g);
            continue;
        }
        let on_ignore = near.iter().any(|&g| {
            let g = g as usize;
            is_ignored(g) && p.intersection_over_area(&gt[g]) >= spec.iou
        }) || ignore_regions
            .iter()
            .any(|r| p.intersection_over_area(r) >= spec.iou);
        if on_ignore {
            m.ignored += 1;
            m.outcomes[k].1 = Outcome::Ignored;
        } else {
            m.fp += 1;
        }
    }
    m.fn_ = m.num_gt - m.tp;
    m
}

/// [`match_boxes`] on a labelled frame and its predictions (all of them; thresholding is the caller's choice).
pub fn match_frame(gt: &GtFrame, preds: &[PredBox], spec: &MatchSpec) -> FrameMatch {
    let boxes: Vec<BBox> = gt.boxes.iter().map(|b| b.bbox).collect();
    let ignore: Vec<bool> = gt.boxes.iter().map(|b| b.ignore).collect();
    let scored: Vec<(BBox, f64)> = preds.iter().map(|p| (spec.pick(p), p.score)).collect();
    match_boxes(&boxes, &ignore, &gt.ignore_regions, &scored, spec)
}
