//! `sunlit node run`: the camera topics as a frame stream, through the library's run loop, into publishers.

use super::publish::Publish;
use super::stats::Stats;
use super::Common;
use crate::cmd::opts::{modality_parser, PipelineArgs};
use anyhow::Context as _;
use std::path::PathBuf;
use sunlit_io::calib::{load_calibration, SizeHint};
use sunlit_io::ros2::camera::{with_compressed, CameraStream, CameraStreamOptions, CameraTopics};
use sunlit_pipeline::{ModalityChoice, RunOptions, Source};

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub common: Common,
    /// Rig calibration (file or folder, as `sunlit run --calib`). Default: from the image topics' `camera_info`
    /// and `/tf_static` (frames before they arrive are skipped).
    #[arg(long)]
    pub calib: Option<PathBuf>,
    /// Which detectors run: ir, color or both.
    #[arg(long, default_value_t = RunOptions::live_node().modality, value_parser = modality_parser())]
    pub modality: ModalityChoice,
    #[arg(long, default_value = "/kinect2/sd/image_depth")]
    pub depth_topic: String,
    #[arg(long, default_value = "/kinect2/sd/image_ir")]
    pub ir_topic: String,
    #[arg(long, default_value = "/kinect2/hd/image_color")]
    pub color_topic: String,
    /// Subscribe the camera topics reliably (default: best effort, which matches `sensor_data` and reliable
    /// publishers alike; a reliable subscription never matches a best-effort camera).
    #[arg(long)]
    pub reliable: bool,
    /// Best effort is the default; accepted for old command lines.
    #[arg(long, hide = true, conflicts_with = "reliable")]
    pub best_effort: bool,
    /// Subscribe `sensor_msgs/CompressedImage` on `<topic>/compressed` for every image topic.
    #[arg(long)]
    pub compressed: bool,
    /// Also publish the depth registered onto the colour camera (`registered/image_depth` + `camera_info`).
    #[arg(long)]
    pub publish_registered_depth: bool,
    /// Also publish the depth frame as a `sensor_msgs/PointCloud2` (`cloud`).
    #[arg(long)]
    pub publish_cloud: bool,
    /// Every Nth depth pixel in x and y goes into the cloud (2: a quarter of the points; a full Kinect v2
    /// cloud is 3.5 MB a frame).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub cloud_stride: u32,
    #[command(flatten)]
    pub pipeline: PipelineArgs,
    /// Write counters (frames, drops, processing time, CPU) as JSON here every second.
    #[arg(long)]
    pub stats: Option<PathBuf>,
}

pub fn run_node(a: &RunArgs) -> anyhow::Result<()> {
    let spec = a.pipeline.options(a.modality).validate()?;
    let calib = match &a.calib {
        Some(p) => Some(
            load_calibration(p, SizeHint::default())
                .with_context(|| format!("calibration {}", p.display()))?,
        ),
        None => None,
    };
    let mut node = a.common.node(&a.common.namespace, "sunlit_node")?;
    let (want_ir, want_color) = (a.modality.uses_ir(), a.modality.uses_color());
    let color_topic = with_compressed(&a.color_topic, a.compressed);
    let topics = CameraTopics {
        depth: with_compressed(&a.depth_topic, a.compressed),
        ir: want_ir.then(|| with_compressed(&a.ir_topic, a.compressed)),
        color: want_color.then(|| color_topic.clone()),
    };
    let stream = CameraStream::new(
        &mut node,
        &CameraStreamOptions {
            topics: topics.clone(),
            reliable: a.reliable,
            tolerance_ns: spec.tolerance_ns,
            calibration: calib,
            color_info_topic: (want_color || a.publish_registered_depth).then_some(color_topic),
        },
    )?;
    let calibration = match &a.calib {
        Some(p) => p.display().to_string(),
        None => stream
            .counters_handle()
            .lock()
            .map(|c| c.calibration_topics.clone())
            .unwrap_or_default(),
    };
    let extras_skipped = std::sync::Arc::<std::sync::atomic::AtomicUsize>::default();
    let mut publish = Publish::new(&mut node, a, stream.frames_handle(), extras_skipped.clone())?;
    // the participant goes to the stats thread, which asks it about refused matches every second, frames or not
    let mut stats = Stats::start(
        a.stats.clone(),
        calibration.clone(),
        stream.counters_handle(),
        extras_skipped,
        Box::new(move || super::warn_matching(&mut node)),
    );
    eprintln!(
        "sunlit node: domain {}, {} -> {}/{{detections,people,tracks/markers,follow/target,follow/state}}; calibration: {calibration}",
        a.common.domain_id, topics.depth, a.common.namespace,
    );
    sunlit_pipeline::run(
        Source::live(Box::new(stream), calib),
        &spec,
        &mut [&mut publish, &mut stats],
    )?;
    Ok(())
}
