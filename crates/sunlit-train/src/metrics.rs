//! Window-level and image-level scores of a detector: DET curve (miss rate against false positives per window,
//! as Dalal & Triggs plot it), miss rate at a given FPPW, and precision / recall / F1 on whole images.

use serde::{Deserialize, Serialize};
use sunlit_core::BBox;

/// One operating point of a DET curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DetPoint {
    /// Windows scoring `>= threshold` are detections.
    pub threshold: f64,
    /// False positives per negative window.
    pub fppw: f64,
    /// Fraction of positive windows scoring below the threshold.
    pub miss_rate: f64,
}

/// A DET curve from window scores.
///
/// ```
/// use sunlit_train::metrics::DetCurve;
/// // 4 positives, 1000 negative windows of which only 2 scored above -1 (the rest below).
/// let det = DetCurve::from_scores(&[2.0, 1.0, 0.5, -0.5], &[0.7, -0.2], 1000);
/// assert_eq!(det.miss_rate_at_fppw(1e-3), Some(0.25)); // one FP allowed: threshold 0.5 misses only -0.5
/// assert_eq!(det.miss_rate_at_fppw(0.0), Some(0.5)); // no FP: threshold 1.0 misses 0.5 and -0.5
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetCurve {
    /// Positive windows scored.
    pub positives: usize,
    /// Negative windows scanned (including those below the floor that were not kept).
    pub negative_windows: usize,
    /// Points from the strictest threshold to the loosest.
    pub points: Vec<DetPoint>,
}

impl DetCurve {
    /// `negative_scores` may hold only the highest-scoring negatives (e.g. those above a scan threshold):
    /// `negative_windows` is the total number scanned, which sets the FPPW scale.
    pub fn from_scores(
        positive_scores: &[f64],
        negative_scores: &[f64],
        negative_windows: usize,
    ) -> Self {
        let mut pos: Vec<f64> = positive_scores
            .iter()
            .copied()
            .filter(|s| !s.is_nan())
            .collect();
        let mut neg: Vec<f64> = negative_scores
            .iter()
            .copied()
            .filter(|s| !s.is_nan())
            .collect();
        pos.sort_by(|a, b| b.total_cmp(a));
        neg.sort_by(|a, b| b.total_cmp(a));
        let n_neg = negative_windows.max(neg.len()).max(1) as f64;
        let n_pos = pos.len().max(1) as f64;
        // Candidate thresholds: every distinct score, plus +inf (nothing detected).
        let mut thresholds: Vec<f64> = pos.iter().chain(&neg).copied().collect();
        thresholds.sort_by(|a, b| b.total_cmp(a));
        thresholds.dedup();
        let mut points = vec![DetPoint {
            threshold: f64::INFINITY,
            fppw: 0.0,
            miss_rate: 1.0,
        }];
        let (mut ip, mut ineg) = (0, 0);
        for t in thresholds {
            while ip < pos.len() && pos[ip] >= t {
                ip += 1;
            }
            while ineg < neg.len() && neg[ineg] >= t {
                ineg += 1;
            }
            points.push(DetPoint {
                threshold: t,
                fppw: ineg as f64 / n_neg,
                miss_rate: 1.0 - ip as f64 / n_pos,
            });
        }
        Self {
            positives: pos.len(),
            negative_windows: negative_windows.max(neg.len()),
            points,
        }
    }

    /// Lowest miss rate among thresholds whose FPPW is at most `fppw`; `None` without positives.
    pub fn miss_rate_at_fppw(&self, fppw: f64) -> Option<f64> {
        if self.positives == 0 {
            return None;
        }
        self.points
            .iter()
            .filter(|p| p.fppw <= fppw)
            .map(|p| p.miss_rate)
            .reduce(f64::min)
    }

    /// The curve thinned to at most `n` points spread evenly in log(FPPW), for tables and plots.
    pub fn thinned(&self, n: usize) -> Vec<DetPoint> {
        if self.points.len() <= n || n < 2 {
            return self.points.clone();
        }
        let min_f = 1.0 / self.negative_windows.max(1) as f64;
        let (lo, hi) = (min_f.ln(), 0.0f64);
        let mut out: Vec<DetPoint> = Vec::with_capacity(n);
        for k in 0..n {
            let target = (lo + (hi - lo) * k as f64 / (n - 1) as f64).exp();
            if let Some(p) = self
                .points
                .iter()
                .filter(|p| p.fppw <= target)
                .min_by(|a, b| a.miss_rate.total_cmp(&b.miss_rate))
            {
                if out.last() != Some(p) {
                    out.push(*p);
                }
            }
        }
        out
    }
}

/// Precision, recall and F1 of detections on whole images.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ImageScore {
    /// Detections matched to a truth box.
    pub true_positives: usize,
    /// Detections matched to none.
    pub false_positives: usize,
    /// Truth boxes nobody found.
    pub false_negatives: usize,
    /// TP / (TP + FP); 0 without detections.
    pub precision: f64,
    /// TP / (TP + FN); 0 without truth.
    pub recall: f64,
    /// 2 TP / (2 TP + FP + FN); 0 without a true positive.
    pub f1: f64,
}

impl ImageScore {
    fn finish(mut self) -> Self {
        let (tp, fp, fneg) = (
            self.true_positives as f64,
            self.false_positives as f64,
            self.false_negatives as f64,
        );
        self.precision = if tp + fp > 0.0 { tp / (tp + fp) } else { 0.0 };
        self.recall = if tp + fneg > 0.0 {
            tp / (tp + fneg)
        } else {
            0.0
        };
        self.f1 = if tp > 0.0 {
            2.0 * tp / (2.0 * tp + fp + fneg)
        } else {
            0.0
        };
        self
    }

    /// Adds one image: detections (box, score) are matched greedily, highest score first, to the unmatched truth
    /// box of largest IoU, which must be at least `min_iou` (PASCAL's 0.5).
    pub fn add_image(&mut self, detections: &[(BBox, f64)], truth: &[BBox], min_iou: f64) {
        self.add_image_ignoring(detections, truth, &[], min_iou);
    }

    /// As [`ImageScore::add_image`], but an unmatched detection with at least half of its area inside one of
    /// `ignore` (Caltech's intersection-over-detection rule) is not counted.
    pub fn add_image_ignoring(
        &mut self,
        detections: &[(BBox, f64)],
        truth: &[BBox],
        ignore: &[BBox],
        min_iou: f64,
    ) {
        let mut order: Vec<usize> = (0..detections.len()).collect();
        order.sort_by(|&a, &b| detections[b].1.total_cmp(&detections[a].1));
        let mut used = vec![false; truth.len()];
        for i in order {
            let best = truth
                .iter()
                .enumerate()
                .filter(|(j, _)| !used[*j])
                .map(|(j, t)| (j, detections[i].0.iou(t)))
                .filter(|(_, iou)| *iou >= min_iou)
                .max_by(|a, b| a.1.total_cmp(&b.1));
            match best {
                Some((j, _)) => {
                    used[j] = true;
                    self.true_positives += 1;
                }
                None => {
                    let d = &detections[i].0;
                    if !ignore.iter().any(|r| d.intersection_over_area(r) >= 0.5) {
                        self.false_positives += 1;
                    }
                }
            }
        }
        self.false_negatives += used.iter().filter(|u| !**u).count();
        *self = self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn det_curve_counts() {
        let det = DetCurve::from_scores(&[3.0, 2.0, 1.0, 0.0], &[2.5, 0.5], 10);
        // thresholds: inf, 3, 2.5, 2, 1, 0.5, 0
        let f: Vec<(f64, f64)> = det.points.iter().map(|p| (p.fppw, p.miss_rate)).collect();
        assert_eq!(
            f,
            vec![
                (0.0, 1.0),
                (0.0, 0.75),
                (0.1, 0.75),
                (0.1, 0.5),
                (0.1, 0.25),
                (0.2, 0.25),
                (0.2, 0.0)
            ]
        );
        assert_eq!(det.miss_rate_at_fppw(0.0), Some(0.75));
        assert_eq!(det.miss_rate_at_fppw(0.1), Some(0.25));
        assert_eq!(det.miss_rate_at_fppw(1.0), Some(0.0));
        assert_eq!(
            DetCurve::from_scores(&[], &[1.0], 5).miss_rate_at_fppw(1.0),
            None
        );
        assert!(det.thinned(3).len() <= 3);
    }

    #[test]
    fn f1_matching() {
        let t = [
            BBox::new(0.0, 0.0, 10.0, 20.0),
            BBox::new(50.0, 0.0, 10.0, 20.0),
        ];
        let d = [
            (BBox::new(1.0, 0.0, 10.0, 20.0), 2.0),   // TP
            (BBox::new(0.0, 1.0, 10.0, 20.0), 1.0),   // duplicate of the same person: FP
            (BBox::new(200.0, 0.0, 10.0, 20.0), 3.0), // FP
        ];
        let mut s = ImageScore::default();
        s.add_image(&d, &t, 0.5);
        assert_eq!(
            (s.true_positives, s.false_positives, s.false_negatives),
            (1, 2, 1)
        );
        assert!((s.precision - 1.0 / 3.0).abs() < 1e-12 && (s.recall - 0.5).abs() < 1e-12);
        assert!((s.f1 - 0.4).abs() < 1e-12);
        s.add_image(&[], &[], 0.5);
        assert!((s.f1 - 0.4).abs() < 1e-12);

        // The far detection inside an ignore region is not counted; the duplicate, only 45 % inside, still is.
        let ignore = [
            BBox::new(195.0, -5.0, 30.0, 40.0),
            BBox::new(5.5, 0.0, 100.0, 100.0),
        ];
        let mut s = ImageScore::default();
        s.add_image_ignoring(&d, &t, &ignore, 0.5);
        assert_eq!(
            (s.true_positives, s.false_positives, s.false_negatives),
            (1, 1, 1)
        );
    }
}
