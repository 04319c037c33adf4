//! Sunlit as a library: generate the demo recording, run the pipeline on it with Sunlit's defaults and a sink of
//! our own that prints where the followed person is, and write the usual output files beside it.
//!
//! cargo run --release -p sunlit-pipeline --example follow [-- OUT_DIR]

use std::path::PathBuf;
use sunlit_core::Frame;
use sunlit_pipeline::outputs::RunOutputs;
use sunlit_pipeline::{demo, FrameResult, Pipeline, RunError, RunOptions, Sink, Source};

/// Prints the follow target every 15 frames.
struct FollowPrinter;

impl Sink for FollowPrinter {
    fn frame(&mut self, _: &Frame, r: &FrameResult, _: &mut Pipeline) -> Result<(), RunError> {
        if r.frame % 15 == 1 {
            let at = r
                .follow
                .position_m
                .map(|[x, z]| format!("x {x:+.2} m, z {z:.2} m"));
            println!(
                "frame {:3}: {} ({} in view) {}",
                r.frame,
                r.follow.status.as_str(),
                r.follow.people_in_view,
                at.unwrap_or_default()
            );
        }
        Ok(())
    }
}

fn main() -> Result<(), RunError> {
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("sunlit-follow-example"));
    let recording = out.join("recording");
    if !recording.join("calibration.toml").exists() {
        demo::generate(&recording, 15.0, (960, 540), &mut |_, _| {})?;
    }
    let spec = RunOptions {
        camera_height_m: demo::CAMERA_HEIGHT_M,
        ..RunOptions::default()
    }
    .validate()?;
    let source = Source::recording(&recording, &Default::default(), None, &spec)?;
    let mut files = RunOutputs::create(&out.join("run"), &[&recording], 0)?;
    let summary = sunlit_pipeline::run(source, &spec, &mut [&mut files, &mut FollowPrinter])?;
    println!(
        "{} frames at {:.1} frames/s, {} tracks; outputs in {}",
        summary.frames_processed,
        summary.processing_fps,
        summary.tracks,
        out.join("run").display()
    );
    Ok(())
}
