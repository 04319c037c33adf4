//! The sample recording behind `sunlit demo`: the greenhouse scene ([`render_frame`]), the recording written from
//! it ([`generate`]), the scene as a live camera ([`SyntheticCamera`]) and the scoring of runs against its ground
//! truth ([`DemoScorer`]).

mod camera;
mod scene;
mod score;

pub use camera::SyntheticCamera;
pub use scene::*;
pub use score::{DemoScorer, DetectionScore, SegmentScore, TrackingScore};

use crate::RunError;
use std::path::Path;
use sunlit_io::output::OutputLayout;
use sunlit_io::recording::{RecordingWriter, Stream};

/// What [`generate`] wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GeneratedRecording {
    /// ToF (depth + IR) frames.
    pub tof_frames: usize,
    /// Colour frames (half the ToF rate).
    pub color_frames: usize,
}

/// Colour is exposed this long after its ToF frame, as with unsynchronised cameras (ns).
const COLOR_DELAY_NS: u64 = 4_000_000;
/// The recording's clock starts here (ns), so no timestamp is 0.
const CLOCK_START_NS: u64 = 1_000_000_000;

/// Everything [`generate`] writes: a folder holding nothing else is an earlier demo recording, which a new one
/// may replace (`sunlit_io::output::OutputDir::create_replacing`).
pub const RECORDING_LAYOUT: OutputLayout<'static> = OutputLayout {
    files: &[
        "calibration.toml",
        "gt_ir.txt",
        "gt_color.txt",
        "posters_ir.txt",
        "posters_color.txt",
        "segments.csv",
    ],
    folders: &[("color", "png"), ("depth", "png"), ("ir", "png")],
};

/// Writes the demo recording into `dir` (created; it must not exist or be empty): depth and IR at `fps`, colour of
/// `color_size` at half that rate, `calibration.toml`, and ground truth in MOTChallenge form numbered by ToF frame:
/// `gt_ir.txt` / `gt_color.txt` (people on the depth / colour grid) and `posters_ir.txt` / `posters_color.txt` (the
/// person-shaped figures of the wrong size, which the depth filter must reject), and `segments.csv` (the
/// [`Segment`] of each ToF frame). `progress` is called after each frame with (done, total).
pub fn generate(
    dir: &Path,
    fps: f64,
    color_size: (usize, usize),
    progress: &mut dyn FnMut(usize, usize),
) -> Result<GeneratedRecording, RunError> {
    if !(fps.is_finite() && fps > 0.0 && fps <= 120.0) {
        return Err(RunError::Option {
            option: "fps",
            reason: format!("{fps} is not in (0, 120]"),
        });
    }
    let calib = calibration(color_size.0, color_size.1);
    let n = (DURATION_S * fps).round() as usize;
    let mut writer = RecordingWriter::create(dir)?;
    sunlit_io::calib::write_calibration_toml(&dir.join("calibration.toml"), &calib)?;
    let mut gt = [String::new(), String::new(), String::new(), String::new()];
    let mut segments = String::from("frame,segment\n");
    let mut color_frames = 0;
    for i in 0..n {
        let t = i as f64 / fps;
        let with_color = i % 2 == 0;
        let f = render_frame(&calib, i, t, with_color)?;
        let ts = f.frame.timestamp_ns + CLOCK_START_NS;
        writer.write_stream(Stream::Depth, ts, f.frame.depth_mm.as_ref())?;
        writer.write_stream(Stream::Ir, ts, f.frame.ir.as_ref())?;
        if with_color {
            writer.write_stream(Stream::Color, ts + COLOR_DELAY_NS, f.frame.color.as_ref())?;
            color_frames += 1;
        }
        gt[0].push_str(&mot_gt_lines(i + 1, &f.gt_depth, true));
        gt[1].push_str(&mot_gt_lines(i + 1, &f.gt_color, true));
        gt[2].push_str(&mot_gt_lines(i + 1, &f.gt_depth, false));
        gt[3].push_str(&mot_gt_lines(i + 1, &f.gt_color, false));
        segments.push_str(&format!("{},{}\n", i + 1, Segment::at(t).as_str()));
        progress(i + 1, n);
    }
    for (name, text) in [
        "gt_ir.txt",
        "gt_color.txt",
        "posters_ir.txt",
        "posters_color.txt",
    ]
    .iter()
    .zip(&gt)
    {
        writer.write_file(name, text.as_bytes())?;
    }
    writer.write_file("segments.csv", segments.as_bytes())?;
    Ok(GeneratedRecording {
        tof_frames: n,
        color_frames,
    })
}
