//! Evaluation over simulated conditions: one labelled image set replicated once per condition (the frames keep
//! their boxes and get the condition as their label), and the confusion matrix of a condition classifier.

use crate::annotations::{GroundTruth, GtFrame};
use serde::Serialize;
use std::fmt::Write;

/// `gt` once per condition, frames renumbered `1..` in condition-major order (condition `c`, frame `i` →
/// `c · n + i + 1`) and labelled with the condition; images are kept so the caller can find them.
///
/// ```
/// use sunlit_eval::annotations::parse_ground_truth;
/// let gt = parse_ground_truth("{\"image\":\"a.png\",\"boxes\":[{\"box\":[0,0,10,20]}]}\n").unwrap();
/// let r = sunlit_eval::conditions::replicate(&gt, &["clean", "dark"]);
/// assert_eq!(r.frames.len(), 2);
/// assert_eq!((r.frames[1].frame, r.frames[1].condition.as_deref()), (Some(2), Some("dark")));
/// ```
pub fn replicate(gt: &GroundTruth, conditions: &[&str]) -> GroundTruth {
    let n = gt.frames.len() as u64;
    let mut frames = Vec::with_capacity(gt.frames.len() * conditions.len());
    for (c, name) in conditions.iter().enumerate() {
        for (i, f) in gt.frames.iter().enumerate() {
            frames.push(GtFrame {
                frame: Some(c as u64 * n + i as u64 + 1),
                condition: Some((*name).to_string()),
                image: None,
                ..f.clone()
            });
        }
    }
    GroundTruth {
        format: gt.format,
        frames,
        warnings: gt.warnings.clone(),
    }
}

/// Counts of (expected, predicted) labels.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Confusion {
    /// The labels, in row and column order.
    pub labels: Vec<String>,
    /// `counts[expected][predicted]`.
    pub counts: Vec<Vec<usize>>,
}

impl Confusion {
    /// An all-zero matrix over `labels`.
    pub fn new(labels: &[&str]) -> Self {
        Self {
            labels: labels.iter().map(|s| s.to_string()).collect(),
            counts: vec![vec![0; labels.len()]; labels.len()],
        }
    }

    /// Adds one sample; labels not in the matrix are ignored (and returned as `false`).
    pub fn add(&mut self, expected: &str, predicted: &str) -> bool {
        let e = self.labels.iter().position(|l| l == expected);
        let p = self.labels.iter().position(|l| l == predicted);
        match (e, p) {
            (Some(e), Some(p)) => {
                self.counts[e][p] += 1;
                true
            }
            _ => false,
        }
    }

    /// Pairs counted.
    pub fn total(&self) -> usize {
        self.counts.iter().flatten().sum()
    }

    /// Share on the diagonal (`None` when empty).
    pub fn accuracy(&self) -> Option<f64> {
        let t = self.total();
        (t > 0).then(|| {
            (0..self.labels.len())
                .map(|i| self.counts[i][i])
                .sum::<usize>() as f64
                / t as f64
        })
    }

    /// Aligned text: rows expected, columns predicted, then the accuracy.
    ///
    /// ```
    /// let mut c = sunlit_eval::conditions::Confusion::new(&["dark", "normal"]);
    /// c.add("dark", "dark");
    /// c.add("normal", "dark");
    /// assert_eq!(c.accuracy(), Some(0.5));
    /// assert!(c.table().contains("accuracy 0.500"));
    /// ```
    pub fn table(&self) -> String {
        let w = self
            .labels
            .iter()
            .map(|l| l.len())
            .max()
            .unwrap_or(0)
            .max(8);
        let mut s = format!("{:<w$}", "expected \\ got");
        for l in &self.labels {
            let _ = write!(s, "  {l:>w$}");
        }
        s.push('\n');
        for (l, row) in self.labels.iter().zip(&self.counts) {
            let _ = write!(s, "{l:<w$}");
            for c in row {
                let _ = write!(s, "  {c:>w$}");
            }
            s.push('\n');
        }
        let _ = writeln!(
            s,
            "accuracy {} ({} frames)",
            self.accuracy()
                .map_or_else(|| "–".into(), |a| format!("{a:.3}")),
            self.total()
        );
        s
    }
}
