//! The paper's frame metrics: per-frame TP / FP / FN, the ratio of properly labelled frames, precision, recall, F1.
//!
//! A frame is *properly labelled* when every non-ignored person in it was found and nothing false was reported
//! (which includes: nobody there and nothing detected). Ignored predictions do not spoil a frame.
//!
//! ```
//! use sunlit_eval::frames::Counts;
//! let mut c = Counts::default();
//! c.add_frame(2, 0, 0); // both people found
//! c.add_frame(1, 1, 0); // one found, one false alarm
//! c.add_frame(0, 0, 0); // empty and quiet
//! assert_eq!(c.ratio(), Some(2.0 / 3.0));
//! assert_eq!(c.precision(), Some(0.75));
//! assert_eq!(c.recall(), Some(1.0));
//! ```

use serde::{Serialize, Serializer};

/// Totals over a set of frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counts {
    /// Frames counted.
    pub frames: usize,
    /// Frames with no false positive and no miss (the paper's "properly labelled").
    pub properly_labelled: usize,
    /// True positives.
    pub tp: usize,
    /// False positives.
    pub fp: usize,
    /// Misses (false negatives; `fn` in JSON).
    pub fn_: usize,
}

impl Counts {
    /// Adds one frame's counts.
    pub fn add_frame(&mut self, tp: usize, fp: usize, fn_: usize) {
        self.frames += 1;
        self.tp += tp;
        self.fp += fp;
        self.fn_ += fn_;
        if fp == 0 && fn_ == 0 {
            self.properly_labelled += 1;
        }
    }
    /// Properly labelled frames / frames; `None` without frames.
    pub fn ratio(&self) -> Option<f64> {
        div(self.properly_labelled, self.frames)
    }
    /// TP / (TP + FP); `None` when nothing was predicted.
    pub fn precision(&self) -> Option<f64> {
        div(self.tp, self.tp + self.fp)
    }
    /// TP / (TP + FN); `None` when there was nobody to find.
    pub fn recall(&self) -> Option<f64> {
        div(self.tp, self.tp + self.fn_)
    }
    /// 2 TP / (2 TP + FP + FN) (the harmonic mean of precision and recall, defined even when one is undefined);
    /// `None` when there was nobody and nothing.
    pub fn f1(&self) -> Option<f64> {
        div(2 * self.tp, 2 * self.tp + self.fp + self.fn_)
    }
}

fn div(a: usize, b: usize) -> Option<f64> {
    (b > 0).then(|| a as f64 / b as f64)
}

impl Serialize for Counts {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("Counts", 9)?;
        st.serialize_field("frames", &self.frames)?;
        st.serialize_field("properly_labelled", &self.properly_labelled)?;
        st.serialize_field("tp", &self.tp)?;
        st.serialize_field("fp", &self.fp)?;
        st.serialize_field("fn", &self.fn_)?;
        st.serialize_field("ratio", &self.ratio())?;
        st.serialize_field("precision", &self.precision())?;
        st.serialize_field("recall", &self.recall())?;
        st.serialize_field("f1", &self.f1())?;
        st.end()
    }
}
