//! Sunlit's run as a library: the per-frame pipeline, the options of a run with their defaults, and the one run
//! loop that every front end (`sunlit run`, `sunlit node run`, `sunlit demo`, the benches, the Python binding)
//! drives.
//!
//! A run is: [`RunOptions`] (every default in one place) → [`RunOptions::validate`] → [`RunSpec`]; a [`Source`]
//! (a recording folder or bag opened by [`Source::recording`], or any live [`FrameStream`]); and [`Sink`]s that
//! receive every [`FrameResult`] (the recording writers of [`outputs::RunOutputs`], a progress bar, a ROS 2
//! publisher, a viewer). [`run`] ties them together and returns the run's [`Summary`].
//!
//! ```no_run
//! use sunlit_pipeline::{outputs::RunOutputs, run, RunOptions, Source};
//! # fn main() -> Result<(), sunlit_pipeline::RunError> {
//! let spec = RunOptions::default().validate()?;
//! let source = Source::recording("out/demo/recording".as_ref(), &Default::default(), None, &spec)?;
//! let mut outputs = RunOutputs::create("out/run".as_ref(), &["out/demo/recording".as_ref()], 1)?;
//! let summary = run(source, &spec, &mut [&mut outputs])?;
//! println!("{} frames, {} tracks", summary.frames_processed, summary.tracks);
//! # Ok(()) }
//! ```
//!
//! Code map:
//! - [`options`]: [`RunOptions`], the option enums ([`ModalityChoice`], [`DepthMode`], [`HogSearch`],
//!   [`LightingMode`], [`DepthRule`], [`TrackGrid`]) and [`RunSpec`].
//! - [`pipeline`]: [`Pipeline`] (one frame in, one [`FrameResult`] out) and its [`PipelineSpec`].
//! - [`runner`]: [`Source`], the [`Sink`] interface, [`run`] and [`Summary`].
//! - [`outputs`]: the recording writers (`detections.jsonl`, `tracks.txt`, `follow.csv`, `lighting.csv`,
//!   `frames/`, `summary.json`).
//! - [`detect`]: people in single images ([`detect::ImageDetector`]: plain or lighting-adaptive, as `sunlit detect`).
//! - [`draw`]: annotated frames; [`demo`]: the generated greenhouse recording and its scoring.

pub mod demo;
pub mod detect;
pub mod draw;
pub mod options;
pub mod outputs;
pub mod pipeline;
pub mod runner;

pub use options::{
    DepthMode, DepthRule, HogSearch, LightingMode, ModalityChoice, RunOptions, RunSpec, TrackGrid,
};
pub use pipeline::{
    DepthStageSpec, DetectionModality, FrameResult, FrameWarning, FullImageSearch, Pipeline,
    PipelineSpec, StageTimes, WarnOnce,
};
pub use runner::{run, RunStart, Sink, Skip, Source, Summary};
pub use sunlit_depth::DepthStatus;
pub use sunlit_io::stream::FrameStream;

use std::path::PathBuf;

/// Why a run could not start or go on. Per-frame problems (a missing stream, an undecodable file) are not errors:
/// they are counted in the [`Summary`] and reported in [`FrameResult::warnings`].
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// An option out of its range.
    #[error("{option}: {reason}")]
    Option {
        /// The option's name (a [`RunOptions`] field).
        option: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The detector's configuration or model.
    #[error("detector: {0}")]
    Hog(#[from] sunlit_hog::HogError),
    /// The registration's configuration.
    #[error("registration: {0}")]
    Register(#[from] sunlit_register::RegisterError),
    /// The people stage's configuration.
    #[error("people: {0}")]
    People(#[from] sunlit_people::PeopleError),
    /// The depth people detector's configuration.
    #[error("depth detector: {0}")]
    Depth(#[from] sunlit_depth::DepthError),
    /// The calibration.
    #[error("camera: {0}")]
    Camera(#[from] sunlit_camera::CameraError),
    /// The lighting adaptation's configuration.
    #[error("lighting: {0}")]
    Light(#[from] sunlit_light::LightError),
    /// Scoring the demo against its ground truth.
    #[error("evaluation: {0}")]
    Eval(#[from] sunlit_eval::EvalError),
    /// A file, a recording, a bag, a model or a device.
    #[error(transparent)]
    Io(#[from] sunlit_io::IoError),
    /// The calibration of a recording could not be loaded.
    #[error("calibration for {recording}: {source}")]
    Calibration {
        /// The recording.
        recording: String,
        /// Why.
        source: sunlit_io::IoError,
    },
    /// Writing an output.
    #[error("{}: {source}", path.display())]
    Output {
        /// The file or folder.
        path: PathBuf,
        /// What the file system said.
        source: std::io::Error,
    },
    /// The source delivered nothing the pipeline could process.
    #[error("no frame of {recording} could be processed: {reason}")]
    NoFrames {
        /// The recording or device.
        recording: String,
        /// Why (the first frame's problem).
        reason: String,
    },
    /// A sink outside this crate failed (a publisher, a viewer).
    #[error("{sink}: {reason}")]
    Sink {
        /// Which sink.
        sink: &'static str,
        /// What went wrong.
        reason: String,
    },
}

impl RunError {
    /// An output error at `path`.
    pub fn output(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        RunError::Output {
            path: path.into(),
            source,
        }
    }
}
