//! Detection curves from scored detections: precision–recall with average precision, and miss rate against false
//! positives per image (FPPI) with the log-average miss rate (Caltech protocol).
//!
//! Curve points sit at each distinct score (tied scores enter together), after a first point for "no detection
//! accepted" (recall 0, miss rate 1, FPPI 0). Ignored detections are left out.
//!
//! - AP is the area under the precision envelope (precision made non-increasing in recall), summed over every
//!   recall step (VOC 2010+ "all points").
//! - The log-average miss rate is the geometric mean of the miss rate at 9 FPPI references log-spaced over
//!   [1e-2, 1e0]; at each reference we take the miss rate of the curve point with the largest FPPI ≤ the
//!   reference (step interpolation; the start point guarantees one exists), floored at 1e-10 before the log.
//!
//! ```
//! use sunlit_eval::curves::Curves;
//! use sunlit_eval::matching::Outcome::{FalsePositive as F, TruePositive as T};
//! // 2 people in 2 images; detections by score: hit, false, hit.
//! let c = Curves::from_scored(&[(0.9, T), (0.8, F), (0.7, T)], 2, 2);
//! assert_eq!(c.ap, Some(0.5 * 1.0 + 0.5 * (2.0 / 3.0)));
//! // FPPI after the false alarm is 0.5: references ≤ 0.5 see miss rate 0.5, 10^-0.25..1 see 0.
//! assert_eq!(c.mr_fppi.last().map(|p| (p.fppi, p.miss_rate)), Some((0.5, 0.0)));
//! ```

use crate::matching::Outcome;
use serde::Serialize;

/// One point of a curve, at detections with score ≥ `score`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurvePoint {
    /// The score threshold.
    pub score: f64,
    /// True positives at it.
    pub tp: usize,
    /// False positives at it.
    pub fp: usize,
    /// TP / (TP + FP) (1 when nothing is accepted).
    pub precision: f64,
    /// TP / ground-truth boxes.
    pub recall: f64,
    /// 1 − recall.
    pub miss_rate: f64,
    /// False positives per image.
    pub fppi: f64,
}

/// PR and MR–FPPI curves with their summaries.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Curves {
    /// Points in decreasing score (the first is the "accept nothing" point, score +∞ written as `f64::MAX`).
    pub mr_fppi: Vec<CurvePoint>,
    /// Average precision; `None` without ground truth.
    pub ap: Option<f64>,
    /// Log-average miss rate over FPPI 1e-2..1e0; `None` without ground truth or images.
    pub lamr: Option<f64>,
    /// Non-ignored ground-truth boxes.
    pub num_gt: usize,
    /// Images evaluated.
    pub num_images: usize,
}

/// The 9 FPPI references of the Caltech protocol: 10^(-2 + k/4), k = 0..8.
pub fn fppi_references() -> [f64; 9] {
    std::array::from_fn(|k| 10f64.powf(-2.0 + k as f64 * 0.25))
}

impl Curves {
    /// Curves from `(score, outcome)` of every detection of every image, `num_gt` non-ignored objects and
    /// `num_images` images.
    pub fn from_scored(scored: &[(f64, Outcome)], num_gt: usize, num_images: usize) -> Curves {
        let mut dets: Vec<(f64, bool)> = scored
            .iter()
            .filter(|(_, o)| *o != Outcome::Ignored)
            .map(|&(s, o)| (s, o == Outcome::TruePositive))
            .collect();
        dets.sort_by(|a, b| b.0.total_cmp(&a.0));
        let ng = num_gt as f64;
        let ni = num_images as f64;
        let point = |score: f64, tp: usize, fp: usize| CurvePoint {
            score,
            tp,
            fp,
            precision: if tp + fp == 0 {
                1.0
            } else {
                tp as f64 / (tp + fp) as f64
            },
            recall: if num_gt == 0 { 0.0 } else { tp as f64 / ng },
            miss_rate: if num_gt == 0 {
                0.0
            } else {
                1.0 - tp as f64 / ng
            },
            fppi: if num_images == 0 { 0.0 } else { fp as f64 / ni },
        };
        let mut pts = vec![point(f64::MAX, 0, 0)];
        let (mut tp, mut fp) = (0, 0);
        let mut k = 0;
        while k < dets.len() {
            let s = dets[k].0;
            while k < dets.len() && dets[k].0 == s {
                if dets[k].1 {
                    tp += 1;
                } else {
                    fp += 1;
                }
                k += 1;
            }
            pts.push(point(s, tp, fp));
        }
        let ap = (num_gt > 0).then(|| {
            // precision envelope from the right, then area over recall steps
            let mut env: Vec<f64> = pts.iter().map(|p| p.precision).collect();
            for i in (0..env.len().saturating_sub(1)).rev() {
                env[i] = env[i].max(env[i + 1]);
            }
            let mut area = 0.0;
            for i in 1..pts.len() {
                area += (pts[i].recall - pts[i - 1].recall) * env[i];
            }
            area
        });
        let lamr = (num_gt > 0 && num_images > 0).then(|| {
            let logs: f64 = fppi_references()
                .iter()
                .map(|&r| {
                    let mr = pts
                        .iter()
                        .rev()
                        .find(|p| p.fppi <= r)
                        .map_or(1.0, |p| p.miss_rate);
                    mr.max(1e-10).ln()
                })
                .sum();
            (logs / 9.0).exp()
        });
        Curves {
            mr_fppi: pts,
            ap,
            lamr,
            num_gt,
            num_images,
        }
    }
}
