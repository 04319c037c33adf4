//! A progress bar as a run's sink.

use indicatif::{ProgressBar, ProgressStyle};
use sunlit_core::Frame;
use sunlit_pipeline::{FrameResult, Pipeline, RunError, RunStart, Sink, Skip, Summary, WarnOnce};

/// Frames done (of those planned, where known); skipped frames and the first frame of each depth detector
/// warning printed above the bar.
pub struct Progress {
    bar: ProgressBar,
    warned: WarnOnce,
}

impl Progress {
    /// A bar labelled `label` (hidden when `quiet`), of `frames` frames where known.
    pub fn new(quiet: bool, frames: Option<usize>, label: &str) -> Self {
        let bar = match (quiet, frames) {
            (true, _) => ProgressBar::hidden(),
            (false, Some(n)) => ProgressBar::new(n as u64),
            (false, None) => ProgressBar::no_length(),
        };
        bar.set_style(
            ProgressStyle::with_template("{msg:8} {bar:30} {pos}/{len} frames {per_sec} {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_message(label.to_string());
        Self {
            bar,
            warned: WarnOnce::default(),
        }
    }
}

impl Sink for Progress {
    fn start(&mut self, _: &RunStart<'_>) -> Result<(), RunError> {
        Ok(())
    }
    fn frame(&mut self, _: &Frame, r: &FrameResult, _: &mut Pipeline) -> Result<(), RunError> {
        for w in self.warned.new_depth_warnings(r) {
            self.bar.println(format!(
                "warning: frame {}: {w} (frames counted in summary.json)",
                r.frame
            ));
        }
        self.bar.inc(1);
        Ok(())
    }
    fn skipped(&mut self, frame: usize, why: Skip<'_>) {
        self.bar.inc(1);
        match why {
            Skip::Undecodable(e) => self
                .bar
                .println(format!("warning: frame {frame} skipped: {e}")),
            Skip::NoCalibration => {}
        }
    }
    fn finish(&mut self, _: &Summary) -> Result<(), RunError> {
        self.bar.finish_and_clear();
        Ok(())
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
