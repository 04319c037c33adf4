//! `sunlit run RECORDING | --device KIND`: the library's run loop (`sunlit_pipeline::run`) over a recording or a
//! live camera, with the output files, a progress bar and (feature `rerun`) the viewer as its sinks.

use super::live::{DeviceArgs, LimitArgs};
use super::opts::{modality_parser, PipelineArgs, TopicArgs};
use super::progress::Progress;
use std::path::{Path, PathBuf};
use sunlit_io::calib::load_calibration;
use sunlit_pipeline::outputs::RunOutputs;
use sunlit_pipeline::{ModalityChoice, RunOptions, RunSpec, Sink, Source, Summary};

/// `sunlit run`'s command line: the run options, and a live camera instead of a recording.
#[derive(clap::Args, Debug)]
pub struct Cli {
    #[command(flatten)]
    pub args: Args,
    #[command(flatten)]
    pub device: DeviceArgs,
    #[command(flatten)]
    pub limits: LimitArgs,
}

// With `--device` there is no recording path: it stays empty (clap's path parser refuses an empty default).
fn any_path(s: &str) -> Result<PathBuf, std::convert::Infallible> {
    Ok(PathBuf::from(s))
}

/// Options of `sunlit run`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Recording folder (color/, depth/, ir/ named by timestamp_ns, or frames.csv; see `sunlit_io::recording`),
    /// or a ROS bag (.mcap ROS 2, .bag ROS 1). Not with --device (a live camera).
    #[arg(
        required_unless_present = "device",
        conflicts_with = "device",
        value_parser = any_path,
        default_value = "",
        hide_default_value = true
    )]
    pub recording: PathBuf,
    #[command(flatten)]
    pub topics: TopicArgs,
    /// Which image detectors run: ir, color, both, or depth (none: people found in depth alone; see
    /// --depth-detect).
    #[arg(long, default_value_t = RunOptions::default().modality, value_parser = modality_parser())]
    pub modality: ModalityChoice,
    #[command(flatten)]
    pub pipeline: PipelineArgs,
    /// Calibration (file or folder); default: the recording's calibration.toml, calib/ or calibration.json, or a
    /// bag's CameraInfo and /tf_static.
    #[arg(long)]
    pub calib: Option<PathBuf>,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Where a run's results go.
#[derive(clap::Args, Debug, Clone)]
pub struct OutputArgs {
    /// Output folder.
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// Write an annotated picture every N frames (0 = none).
    #[arg(long, default_value_t = 1)]
    pub draw_every: usize,
    /// Do not show a progress bar.
    #[arg(long)]
    pub quiet: bool,
    #[cfg(feature = "rerun")]
    #[command(flatten)]
    pub viewer: super::viewer::ViewerArgs,
}

impl Default for OutputArgs {
    fn default() -> Self {
        Self {
            out: PathBuf::from("out/run"),
            draw_every: 1,
            quiet: false,
            #[cfg(feature = "rerun")]
            viewer: Default::default(),
        }
    }
}

/// Runs the pipeline over a recording folder or a live camera and writes every output into `--out`.
pub fn run(cli: &Cli) -> anyhow::Result<()> {
    let a = &cli.args;
    let spec = a.pipeline.options(a.modality).validate()?;
    let source = match cli.device.device {
        Some(kind) => {
            cli.limits.validate()?;
            let stream = super::live::open_device(kind, &cli.device)?;
            super::live::stop_on_ctrl_c();
            let stream = cli.limits.apply(stream)?;
            let calib = match &a.calib {
                Some(p) => Some(load_calibration(
                    p,
                    sunlit_io::stream::FrameStream::sizes(&stream),
                )?),
                None => None,
            };
            Source::live(Box::new(stream), calib)
        }
        None if cli.limits.frames.is_some() || cli.limits.seconds.is_some() => {
            anyhow::bail!("--frames and --seconds limit a live camera (--device)")
        }
        None => recording_source(&a.recording, &a.topics, a.calib.as_deref(), &spec)?,
    };
    let inputs: Vec<&Path> = match cli.device.device {
        Some(_) => Vec::new(),
        None => vec![a.recording.as_path()],
    };
    let summary = run_to(source, &spec, &a.output, &inputs, &mut [])?;
    print_summary(&summary, &a.output.out);
    Ok(())
}

/// A recording as a run's source, its listing warnings printed; the first Ctrl-C ends it at a frame boundary
/// (the outputs then hold whole frames and say the run was interrupted).
pub fn recording_source(
    path: &Path,
    topics: &TopicArgs,
    calib: Option<&Path>,
    spec: &RunSpec,
) -> anyhow::Result<Source> {
    let mut source = Source::recording(path, &topics.bag_topics(), calib, spec)?;
    for w in &source.listing_warnings {
        eprintln!("warning: {w}");
    }
    source.stream = Box::new(super::live::stoppable(source.stream)?);
    Ok(source)
}

/// Runs `source` into the outputs `o` asks for (files, progress bar, viewer), and `extra` sinks. The output
/// folder must lie outside `inputs`.
pub fn run_to(
    source: Source,
    spec: &RunSpec,
    o: &OutputArgs,
    inputs: &[&Path],
    extra: &mut [&mut dyn Sink],
) -> anyhow::Result<Summary> {
    let mut outputs = RunOutputs::create(&o.out, inputs, o.draw_every)?;
    let mut progress = Progress::new(o.quiet, source.frames, spec.pipeline.modality.as_str());
    let mut sinks: Vec<&mut dyn Sink> = vec![&mut outputs, &mut progress];
    #[cfg(feature = "rerun")]
    let mut viewer = super::viewer::ViewerSink::new(&o.viewer);
    #[cfg(feature = "rerun")]
    sinks.push(&mut viewer);
    for s in extra.iter_mut() {
        sinks.push(&mut **s);
    }
    Ok(sunlit_pipeline::run(source, spec, &mut sinks)?)
}

/// The summary, as a line of figures and the stage times.
pub fn print_summary(s: &Summary, out: &Path) {
    println!(
        "{} frames ({} skipped) in {:.1} ms/frame ({:.1} frames/s) | detections {} kept {} rejected {:?} | {} tracks | follow {:?}",
        s.frames_processed, s.frames_skipped, s.mean_frame_ms, s.processing_fps, s.detections, s.kept, s.rejected, s.tracks, s.follow_states
    );
    let t = &s.mean_stage_ms;
    println!(
        "stages (ms/frame): denoise {:.1} depth-detect {:.1} depth-confirm {:.1} lighting {:.1} ir-detect {:.1} colour resize {:.1} register {:.1} detect {:.1} people {:.1}",
        t.denoise, t.depth_detect, t.depth_confirm, t.lighting, t.ir_detect, t.color_resize, t.color_register, t.color_detect, t.people
    );
    if !s.depth_statuses.is_empty() {
        println!("depth detector (frames): {:?}", s.depth_statuses);
    }
    if !s.warnings.is_empty() {
        println!("warnings: {:?}", s.warnings);
    }
    println!("outputs: {}", out.display());
}
