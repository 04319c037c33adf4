//! `sunlit run RECORDING`: detection, depth filter, tracking and the follow target over a recording, or over a
//! live camera (`--device`); both are a `sunlit_io::stream::FrameStream`.

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;
use sunlit::draw;
use sunlit::pipeline::{downscale_rgb, FrameResult, ModalityChoice, Pipeline, PipelineSpec};
use sunlit_core::{BBox, Frame, Gray8, Image, Modality, Rgb8};
use sunlit_hog::DetectorSpec;
use sunlit_hog::IrMapping;
use sunlit_io::calib::{load_calibration, SizeHint};
use sunlit_io::recording::{PairingStats, Recording, Stream};
use sunlit_io::stream::{FrameStream, RecordingStream};
use sunlit_people::{
    DepthFilterOptions, DepthFilterSpec, FollowMode, FollowOptions, FollowSpec, GroundFitSpec,
    GroundPlane, GroundSource, PeopleSpec, RuleName,
};
use sunlit_register::{DenoiseOptions, DenoiseSpec};

/// Lighting adaptation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum LightingMode {
    Off,
    Auto,
}

/// Depth filter rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DepthRuleArg {
    /// Sunlit's: median torso depth, height band, minimum valid share, maximum range.
    Band,
    /// The paper's: mean torso depth, ±10% of a set height.
    Paper,
    /// No depth filter.
    Off,
}

/// Bag topics (default: iai_kinect2's names, see `sunlit_io::bag`).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct TopicArgs {
    /// Depth image topic of a bag (sensor_msgs/Image or CompressedImage).
    #[arg(long)]
    pub depth_topic: Option<String>,
    /// IR image topic of a bag.
    #[arg(long)]
    pub ir_topic: Option<String>,
    /// Colour image topic of a bag.
    #[arg(long)]
    pub color_topic: Option<String>,
}

impl TopicArgs {
    pub fn bag_topics(&self) -> sunlit_io::bag::BagTopics {
        sunlit_io::bag::BagTopics {
            depth: self.depth_topic.clone(),
            ir: self.ir_topic.clone(),
            color: self.color_topic.clone(),
        }
    }
}

/// `sunlit run`'s command line: the run options, and a live camera instead of a recording.
#[derive(clap::Args, Debug)]
pub struct Cli {
    #[command(flatten)]
    pub args: Args,
    #[command(flatten)]
    pub device: super::live::DeviceArgs,
    #[command(flatten)]
    pub limits: super::live::LimitArgs,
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
    /// Which detectors run.
    #[arg(long, value_enum, default_value_t = ModalityChoice::Both)]
    pub modality: ModalityChoice,
    /// Output folder.
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// Calibration (file or folder); default: the recording's calibration.toml, calib/ or calibration.json, or a
    /// bag's CameraInfo and /tf_static.
    #[arg(long)]
    pub calib: Option<PathBuf>,
    /// Detector model: a built-in name or a file.
    #[arg(long, default_value = "opencv-default")]
    pub model: String,
    /// Colour detection size, WIDTHxHEIGHT (default: half the colour resolution when it is 1920x1080 or larger).
    #[arg(long)]
    pub color_detect_size: Option<String>,
    /// Streams are paired to the ToF frames within this many milliseconds.
    #[arg(long, default_value_t = 30.0)]
    pub tolerance_ms: f64,
    /// Height of the ToF camera above the ground (m).
    #[arg(long, default_value_t = 1.0)]
    pub camera_height: f64,
    /// Downward tilt of the ToF camera (degrees).
    #[arg(long, default_value_t = 0.0)]
    pub camera_tilt_deg: f64,
    /// Fit the ground plane to the depth (every 30 frames) instead of using --camera-height / --camera-tilt-deg.
    #[arg(long)]
    pub estimate_ground: bool,
    /// Depth filter rule.
    #[arg(long, value_enum, default_value_t = DepthRuleArg::Band)]
    pub depth_rule: DepthRuleArg,
    /// Smallest plausible person (m), band rule.
    #[arg(long, default_value_t = 1.0)]
    pub min_height: f64,
    /// Tallest plausible person (m), band rule.
    #[arg(long, default_value_t = 2.1)]
    pub max_height: f64,
    /// SVM hit threshold of the detectors.
    #[arg(long, default_value_t = 0.0)]
    pub hit_threshold: f64,
    /// Lighting adaptation: colour/IR weights from the measured lighting, and lighting-adaptive colour detection
    /// (denoising in the dark, veiling-glare removal and glare masking; see `sunlit detect --lighting`).
    #[arg(long, value_enum, default_value_t = LightingMode::Auto)]
    pub lighting: LightingMode,
    /// Follow this track id instead of the nearest person.
    #[arg(long)]
    pub follow_id: Option<u64>,
    /// Write an annotated picture every N frames (0 = none).
    #[arg(long, default_value_t = 1)]
    pub draw_every: usize,
    /// Do not show a progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Log the run to a Rerun `.rrd` file (open it with `rerun FILE.rrd`).
    #[cfg(feature = "rerun")]
    #[arg(long, value_name = "FILE.rrd", conflicts_with_all = ["rerun_connect", "rerun_spawn"])]
    pub rerun: Option<PathBuf>,
    /// Stream the run to a running Rerun viewer at this URL (e.g. rerun+http://127.0.0.1:9876/proxy).
    #[cfg(feature = "rerun")]
    #[arg(long, value_name = "URL", conflicts_with = "rerun_spawn")]
    pub rerun_connect: Option<String>,
    /// Start the Rerun viewer (`rerun` on PATH) and stream the run to it.
    #[cfg(feature = "rerun")]
    #[arg(long)]
    pub rerun_spawn: bool,
}

fn detect_size_for(color: (usize, usize), arg: Option<&str>) -> anyhow::Result<(usize, usize)> {
    if let Some(s) = arg {
        return super::demo::parse_size(s);
    }
    Ok(if color.0 >= 1920 {
        (color.0 / 2, color.1 / 2)
    } else {
        color
    })
}

/// Runs the pipeline over a recording folder or a live camera and writes every output into `out`.
pub fn run(cli: &Cli) -> anyhow::Result<()> {
    let summary = match cli.device.device {
        Some(kind) => {
            cli.limits.validate()?;
            let stream = super::live::open_device(kind, &cli.device)?;
            super::live::stop_on_ctrl_c();
            let stream = super::live::Limited::new(stream, &cli.limits)?;
            run_live(&cli.args, Box::new(stream))?
        }
        None if cli.limits.frames.is_some() || cli.limits.seconds.is_some() => {
            anyhow::bail!("--frames and --seconds limit a live camera (--device)")
        }
        None => run_recording(&cli.args)?,
    };
    print_summary(&summary);
    Ok(())
}

/// `sunlit demo`'s second half: run both modalities on the generated recording and score against its ground truth.
pub fn run_demo(recording: &Path, out: &Path) -> anyhow::Result<()> {
    let mut results = Vec::new();
    for modality in [
        ModalityChoice::Ir,
        ModalityChoice::Color,
        ModalityChoice::Both,
    ] {
        let name = match modality {
            ModalityChoice::Ir => "ir",
            ModalityChoice::Color => "color",
            ModalityChoice::Both => "both",
        };
        let args = Args {
            recording: recording.to_path_buf(),
            topics: TopicArgs::default(),
            modality,
            out: out.join(name),
            calib: None,
            model: "opencv-default".into(),
            color_detect_size: None,
            tolerance_ms: 30.0,
            camera_height: sunlit::demo::CAMERA_HEIGHT_M,
            camera_tilt_deg: 0.0,
            estimate_ground: false,
            depth_rule: DepthRuleArg::Band,
            min_height: 1.0,
            max_height: 2.1,
            hit_threshold: 0.0,
            lighting: LightingMode::Auto,
            follow_id: None,
            draw_every: if modality == ModalityChoice::Both {
                1
            } else {
                0
            },
            quiet: false,
            #[cfg(feature = "rerun")]
            rerun: None,
            #[cfg(feature = "rerun")]
            rerun_connect: None,
            #[cfg(feature = "rerun")]
            rerun_spawn: false,
        };
        let summary = run_recording(&args)?;
        results.push((name, summary));
    }
    for (name, s) in &results {
        println!("== modality {name} ==");
        print_summary(s);
    }
    super::demo::score_demo(recording, out)?;
    // the evaluation stage as a user runs it: the paper's table, report.md / report.json and plots
    println!("\n== sunlit eval --gt gt_ir.txt --pred ir/detections.jsonl ==");
    super::eval::run(&super::eval::Args {
        gt: recording.join("gt_ir.txt"),
        pred: vec![out.join("ir").join("detections.jsonl")],
        label: vec!["ir".into()],
        pred_color: None,
        pred_ir: None,
        iou: 0.5,
        match_on: "box".into(),
        min_score: None,
        conditions: None,
        out: Some(out.join("eval-ir")),
        simulate: Vec::new(),
        sim_model: "a".into(),
        lighting: Vec::new(),
        model: "opencv-default".into(),
        ir: false,
        without: Vec::new(),
        adapt: Vec::new(),
        seed: 0,
        limit: None,
        save_images: None,
    })?;
    println!(
        "\nannotated frames: {}",
        out.join("both").join("frames").display()
    );
    Ok(())
}

/// What a run did, written as summary.json.
#[derive(Debug, Serialize)]
pub struct Summary {
    pub recording: PathBuf,
    pub modality: ModalityChoice,
    pub track_grid: &'static str,
    pub frames_planned: usize,
    pub frames_processed: usize,
    pub frames_skipped: usize,
    pub skipped: Vec<String>,
    /// ToF frames not processed by a colour-only run because no colour image was paired with them.
    pub frames_without_color: usize,
    pub warnings: BTreeMap<String, usize>,
    pub pairing: PairingStats,
    pub detections: usize,
    pub kept: usize,
    pub rejected: BTreeMap<String, usize>,
    pub kept_by_modality: BTreeMap<String, usize>,
    pub tracks: usize,
    pub follow_states: BTreeMap<String, usize>,
    pub lighting_conditions: BTreeMap<String, usize>,
    pub processing_fps: f64,
    pub mean_frame_ms: f64,
    /// Mean wall time per stage (ms).
    pub mean_stage_ms: sunlit::pipeline::StageTimes,
    pub out: PathBuf,
}

fn print_summary(s: &Summary) {
    println!(
        "{} frames ({} skipped) in {:.1} ms/frame ({:.1} frames/s) | detections {} kept {} rejected {:?} | {} tracks | follow {:?}",
        s.frames_processed, s.frames_skipped, s.mean_frame_ms, s.processing_fps, s.detections, s.kept, s.rejected, s.tracks, s.follow_states
    );
    let t = &s.mean_stage_ms;
    println!(
        "stages (ms/frame): denoise {:.1} lighting {:.1} ir-detect {:.1} colour resize {:.1} register {:.1} detect {:.1} people {:.1}",
        t.denoise, t.lighting, t.ir_detect, t.color_resize, t.color_register, t.color_detect, t.people
    );
    if !s.warnings.is_empty() {
        println!("warnings: {:?}", s.warnings);
    }
    println!("outputs: {}", s.out.display());
}

/// The validated pipeline options for `args`.
pub fn pipeline_spec(
    args: &Args,
    color_detect_size: (usize, usize),
) -> anyhow::Result<PipelineSpec> {
    let detector = DetectorSpec::builder()
        .hit_threshold(args.hit_threshold)
        .build()?;
    let depth_filter = match args.depth_rule {
        DepthRuleArg::Band => DepthFilterSpec::new(&DepthFilterOptions {
            rule: RuleName::Band,
            min_height_m: args.min_height,
            max_height_m: args.max_height,
            ..Default::default()
        })?,
        DepthRuleArg::Paper => DepthFilterSpec::paper(1.75, 0.10)?,
        DepthRuleArg::Off => DepthFilterSpec::new(&DepthFilterOptions {
            rule: RuleName::Band,
            min_height_m: 0.0,
            max_height_m: 100.0,
            min_valid_share: 0.0,
            max_range_m: 1000.0,
            ..Default::default()
        })?,
    };
    let follow = FollowSpec::new(FollowOptions {
        mode: match args.follow_id {
            Some(id) => FollowMode::Track(id),
            None => FollowMode::Nearest,
        },
        ..Default::default()
    })?;
    let plane =
        GroundPlane::from_height_tilt(args.camera_height, args.camera_tilt_deg.to_radians())?;
    let ground = if args.estimate_ground {
        GroundSource::Estimate {
            spec: GroundFitSpec::default(),
            every_frames: 30,
        }
    } else {
        GroundSource::Fixed(plane)
    };
    Ok(PipelineSpec {
        modality: args.modality,
        color_detect_size,
        ir_mapping: IrMapping::default(),
        ir_detector: detector.clone(),
        color_detector: detector,
        denoise: DenoiseSpec::new(DenoiseOptions::default())?,
        people: PeopleSpec {
            filter: depth_filter,
            follow,
            ..PeopleSpec::with_ground(ground)
        },
        adaptive_lighting: args.lighting == LightingMode::Auto,
    })
}

struct Outputs {
    detections: std::io::BufWriter<std::fs::File>,
    tracks: std::io::BufWriter<std::fs::File>,
    follow: std::io::BufWriter<std::fs::File>,
    lighting: std::io::BufWriter<std::fs::File>,
}

impl Outputs {
    fn create(dir: &Path) -> anyhow::Result<Self> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let f = |n: &str| -> anyhow::Result<std::io::BufWriter<std::fs::File>> {
            let p = dir.join(n);
            Ok(std::io::BufWriter::new(
                std::fs::File::create(&p).with_context(|| format!("creating {}", p.display()))?,
            ))
        };
        let mut o = Self {
            detections: f("detections.jsonl")?,
            tracks: f("tracks.txt")?,
            follow: f("follow.csv")?,
            lighting: f("lighting.csv")?,
        };
        writeln!(
            o.follow,
            "frame,timestamp_ns,status,track_id,x_m,z_m,vx_mps,vz_mps,people_in_view"
        )?;
        writeln!(o.lighting, "frame,timestamp_ns,mean_luminance,exposure_ev,clipped_share,crushed_share,noise_sigma,noise_floor,glare_share,condition,weight_color,weight_ir")?;
        Ok(o)
    }

    fn write(&mut self, r: &FrameResult) -> anyhow::Result<()> {
        serde_json::to_writer(&mut self.detections, r)?;
        writeln!(self.detections)?;
        for t in &r.tracks {
            let [x, y, w, h] = t.bbox;
            let (cx, cy, cz) = t
                .camera_m
                .map(|p| (p[0], p[1], p[2]))
                .unwrap_or((-1.0, -1.0, -1.0));
            writeln!(
                self.tracks,
                "{},{},{x:.2},{y:.2},{w:.2},{h:.2},{:.4},{cx:.3},{cy:.3},{cz:.3}",
                r.frame, t.id, t.score
            )?;
        }
        let f = &r.follow;
        let opt = |v: Option<f64>| v.map(|x| format!("{x:.3}")).unwrap_or_default();
        writeln!(
            self.follow,
            "{},{},{},{},{},{},{},{},{}",
            r.frame,
            r.timestamp_ns,
            f.status.as_str(),
            f.track_id.map(|i| i.to_string()).unwrap_or_default(),
            opt(f.position_m.map(|p| p[0])),
            opt(f.position_m.map(|p| p[1])),
            opt(f.velocity_mps.map(|v| v[0])),
            opt(f.velocity_mps.map(|v| v[1])),
            f.people_in_view
        )?;
        if let Some(l) = &r.lighting {
            let s = &l.stats;
            writeln!(
                self.lighting,
                "{},{},{:.2},{:.3},{:.4},{:.4},{:.3},{:.3},{:.4},{},{:.2},{:.2}",
                r.frame,
                r.timestamp_ns,
                s.mean_luminance,
                s.exposure_ev,
                s.clipped_share,
                s.crushed_share,
                s.noise_sigma,
                s.noise_floor,
                s.glare_share,
                serde_json::to_value(l.condition)?.as_str().unwrap_or("?"),
                l.weights.color,
                l.weights.ir
            )?;
        }
        Ok(())
    }

    fn finish(mut self) -> anyhow::Result<()> {
        self.detections.flush()?;
        self.tracks.flush()?;
        self.follow.flush()?;
        self.lighting.flush()?;
        Ok(())
    }
}

fn gray_to_rgb(g: &Image<Gray8>) -> Image<Rgb8> {
    g.to_rgb()
}

fn annotate(
    frame: &Frame,
    r: &FrameResult,
    spec: &PipelineSpec,
    color_scale: f64,
    track_grid: &str,
) -> Option<Image<Rgb8>> {
    let mut panels = Vec::new();
    if let Some(ir) = &frame.ir {
        let mut img = gray_to_rgb(&sunlit_hog::ir_to_gray8(ir, &spec.ir_mapping));
        for d in r.detections.iter().filter(|d| d.modality == Modality::Ir) {
            let b = BBox::new(d.person[0], d.person[1], d.person[2], d.person[3]);
            draw::rect(
                &mut img,
                &b,
                if d.kept { draw::GREEN } else { draw::RED },
                1,
            );
        }
        if track_grid == "depth" {
            draw_tracks(&mut img, r, 1.0);
        }
        panels.push(img);
    }
    if let (Some(c), true) = (&frame.color, spec.modality != ModalityChoice::Ir) {
        let mut img = downscale_rgb(c, spec.color_detect_size);
        for d in r
            .detections
            .iter()
            .filter(|d| d.modality == Modality::Color)
        {
            let b = BBox::new(d.person[0], d.person[1], d.person[2], d.person[3])
                .scaled(1.0 / color_scale);
            draw::rect(
                &mut img,
                &b,
                if d.kept { draw::GREEN } else { draw::RED },
                2,
            );
        }
        if track_grid == "color" {
            draw_tracks(&mut img, r, 1.0 / color_scale);
        }
        panels.push(img);
    }
    let mut it = panels.into_iter();
    let first = it.next()?;
    Some(it.fold(first, |a, b| draw::side_by_side(&a, &b)))
}

fn draw_tracks(img: &mut Image<Rgb8>, r: &FrameResult, s: f64) {
    for t in &r.tracks {
        let b = BBox::new(t.bbox[0], t.bbox[1], t.bbox[2], t.bbox[3]).scaled(s);
        let target = r.follow.track_id == Some(t.id);
        draw::rect(
            img,
            &b,
            if target { draw::CYAN } else { draw::YELLOW },
            if target { 3 } else { 1 },
        );
        draw::text(
            img,
            b.x + 2.0,
            b.y + 3.0,
            &format!("#{}", t.id),
            if target { draw::CYAN } else { draw::YELLOW },
            2,
        );
    }
    draw::text(img, 4.0, 4.0, &format!("{}", r.frame), draw::WHITE, 2);
}

/// Runs one recording; returns the summary (also written as summary.json).
pub fn run_recording(args: &Args) -> anyhow::Result<Summary> {
    anyhow::ensure!(
        args.tolerance_ms.is_finite() && args.tolerance_ms >= 0.0,
        "--tolerance-ms must be a non-negative number"
    );
    let rec = Recording::open_with(&args.recording, &args.topics.bag_topics())?;
    for w in &rec.listing_warnings {
        eprintln!("warning: {w}");
    }
    let reference = if rec.stream(Stream::Depth).is_empty() {
        Stream::Ir
    } else {
        Stream::Depth
    };
    let wanted: Vec<Stream> = match args.modality {
        ModalityChoice::Ir => vec![Stream::Depth, Stream::Ir, Stream::Color],
        ModalityChoice::Color | ModalityChoice::Both => {
            vec![Stream::Depth, Stream::Ir, Stream::Color]
        }
    };
    let (mut plans, pairing) = rec.pair(reference, &wanted, (args.tolerance_ms * 1e6) as u64)?;
    // Colour-only runs at the colour rate: ToF frames without a colour partner are not processed (counted).
    let mut without_color = 0;
    if args.modality == ModalityChoice::Color {
        let before = plans.len();
        plans.retain(|p| p.color.is_some());
        without_color = before - plans.len();
        anyhow::ensure!(
            !plans.is_empty(),
            "{}: no frame has a colour image within {} ms of a depth frame",
            args.recording.display(),
            args.tolerance_ms
        );
    }
    // sizes for the calibration check come from the first frame that decodes
    let first = plans
        .iter()
        .find_map(|p| rec.load(p).ok())
        .context("no frame of the recording could be decoded")?;
    let hint = SizeHint {
        color: first.color.as_ref().map(|c| c.size()),
        depth: first
            .depth_mm
            .as_ref()
            .or(None)
            .map(|d| d.size())
            .or(first.ir.as_ref().map(|i| i.size())),
    };
    let calib = match &args.calib {
        Some(p) => load_calibration(p, hint),
        None => rec
            .bag_calibration(hint)
            .unwrap_or_else(|| load_calibration(&args.recording, hint)),
    }
    .with_context(|| format!("calibration for {}", args.recording.display()))?;
    let planned = Planned {
        recording: args.recording.clone(),
        frames: Some(plans.len()),
        pairing,
        without_color,
    };
    let stream = RecordingStream::new(rec, plans, Some(calib));
    run_stream(args, Box::new(stream), calib, planned)
}

/// Runs a live camera: its own calibration (factory parameters) unless `--calib` gives one.
pub fn run_live(args: &Args, stream: Box<dyn FrameStream>) -> anyhow::Result<Summary> {
    let calib = match &args.calib {
        Some(p) => load_calibration(p, stream.sizes())?,
        None => stream
            .calibration()
            .copied()
            .with_context(|| format!("{} carries no calibration: give --calib", stream.name()))?,
    };
    let planned = Planned {
        recording: PathBuf::from(stream.name()),
        frames: None,
        pairing: PairingStats::default(),
        without_color: 0,
    };
    run_stream(args, stream, calib, planned)
}

/// What is known of a source before the run.
struct Planned {
    recording: PathBuf,
    /// Frames a recording will deliver (`None` live).
    frames: Option<usize>,
    pairing: PairingStats,
    without_color: usize,
}

fn run_stream(
    args: &Args,
    mut stream: Box<dyn FrameStream>,
    calib: sunlit_camera::RgbdCalibration,
    planned: Planned,
) -> anyhow::Result<Summary> {
    let model = sunlit_io::model::load_model(&args.model)?;
    let color_size = (calib.color.width(), calib.color.height());
    let detect_size = detect_size_for(color_size, args.color_detect_size.as_deref())?;
    let spec = pipeline_spec(args, detect_size)?;
    let color_scale = color_size.0 as f64 / detect_size.0 as f64;
    #[cfg(feature = "rerun")]
    let mut viewer = {
        use sunlit_io::viewer::ViewerTarget;
        let target = match (&args.rerun, &args.rerun_connect, args.rerun_spawn) {
            (Some(p), _, _) => Some(ViewerTarget::File(p.clone())),
            (None, Some(u), _) => Some(ViewerTarget::Connect(u.clone())),
            (None, None, true) => Some(ViewerTarget::Spawn),
            _ => None,
        };
        match target {
            Some(t) => Some(super::viewer::RunViewer::open(&t, &calib)?),
            None => None,
        }
    };
    let mut pipeline = Pipeline::new(calib, model, spec.clone())?;
    let track_grid = pipeline.track_grid();

    let mut out = Outputs::create(&args.out)?;
    let frames_dir = args.out.join("frames");
    if args.draw_every > 0 {
        std::fs::create_dir_all(&frames_dir)
            .with_context(|| format!("creating {}", frames_dir.display()))?;
    }
    let bar = match (args.quiet, planned.frames) {
        (true, _) => ProgressBar::hidden(),
        (false, Some(n)) => ProgressBar::new(n as u64),
        (false, None) => ProgressBar::no_length(),
    };
    bar.set_style(
        ProgressStyle::with_template("{msg:8} {bar:30} {pos}/{len} frames {per_sec} {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(format!("{:?}", args.modality).to_lowercase());

    // Decode (or wait for the camera) on a second thread so IO overlaps detection.
    let (tx, rx) = std::sync::mpsc::sync_channel::<(usize, Result<Frame, String>)>(4);
    let loader = std::thread::spawn(move || {
        for i in 0.. {
            let (r, end) = match stream.next_frame() {
                Ok(Some(f)) => (Ok(f), false),
                Ok(None) => break,
                Err(e) => (Err(e.to_string()), e.ends_stream()),
            };
            if tx.send((i, r)).is_err() || end {
                break;
            }
        }
    });

    let mut s = Summary {
        recording: planned.recording,
        modality: args.modality,
        track_grid,
        frames_planned: planned.frames.unwrap_or(0),
        frames_processed: 0,
        frames_skipped: 0,
        skipped: Vec::new(),
        frames_without_color: planned.without_color,
        warnings: BTreeMap::new(),
        pairing: planned.pairing,
        detections: 0,
        kept: 0,
        rejected: BTreeMap::new(),
        kept_by_modality: BTreeMap::new(),
        tracks: 0,
        follow_states: BTreeMap::new(),
        lighting_conditions: BTreeMap::new(),
        processing_fps: 0.0,
        mean_frame_ms: 0.0,
        mean_stage_ms: Default::default(),
        out: args.out.clone(),
    };
    let mut track_ids = std::collections::BTreeSet::new();
    let mut busy = std::time::Duration::ZERO;
    let t0 = Instant::now();
    for (i, loaded) in rx {
        bar.inc(1);
        let frame = match loaded {
            Ok(f) => f,
            Err(e) => {
                s.frames_skipped += 1;
                s.skipped.push(format!("frame {}: {e}", i + 1));
                bar.println(format!("warning: frame {} skipped: {e}", i + 1));
                continue;
            }
        };
        let t = Instant::now();
        let r = pipeline.process(&frame)?;
        busy += t.elapsed();
        s.frames_processed += 1;
        s.mean_stage_ms.add(&r.timings_ms);
        for w in &r.warnings {
            *s.warnings.entry(w.clone()).or_default() += 1;
        }
        for d in &r.detections {
            s.detections += 1;
            if d.kept {
                s.kept += 1;
                *s.kept_by_modality
                    .entry(d.modality.as_str().into())
                    .or_default() += 1;
            } else {
                *s.rejected
                    .entry(d.reject_reason.unwrap_or("rejected").into())
                    .or_default() += 1;
            }
        }
        for t in &r.tracks {
            track_ids.insert(t.id);
        }
        *s.follow_states
            .entry(r.follow.status.as_str().into())
            .or_default() += 1;
        if let Some(l) = &r.lighting {
            *s.lighting_conditions
                .entry(
                    serde_json::to_value(l.condition)?
                        .as_str()
                        .unwrap_or("?")
                        .into(),
                )
                .or_default() += 1;
        }
        out.write(&r)?;
        #[cfg(feature = "rerun")]
        if let Some(v) = viewer.as_mut() {
            v.log(&frame, &r)?;
        }
        if args.draw_every > 0 && (r.frame - 1) % args.draw_every == 0 {
            if let Some(img) = annotate(&frame, &r, pipeline.spec(), color_scale, track_grid) {
                sunlit_io::image_io::write_png(
                    &frames_dir.join(format!("{:06}.png", r.frame)),
                    &img,
                )?;
            }
        }
    }
    let _ = loader.join();
    bar.finish_and_clear();
    out.finish()?;
    #[cfg(feature = "rerun")]
    if let Some(v) = viewer {
        v.finish()?;
    }
    s.tracks = track_ids.len();
    if planned.frames.is_none() {
        s.frames_planned = s.frames_processed + s.frames_skipped;
    }
    anyhow::ensure!(
        s.frames_processed > 0,
        "no frame of {} could be processed: {:?}",
        s.recording.display(),
        s.skipped.first()
    );
    s.mean_stage_ms = s.mean_stage_ms.mean(s.frames_processed);
    s.mean_frame_ms = busy.as_secs_f64() * 1e3 / s.frames_processed as f64;
    s.processing_fps = s.frames_processed as f64 / t0.elapsed().as_secs_f64().max(1e-9);
    let json = serde_json::to_string_pretty(&s)?;
    sunlit_io::image_io::write_atomic(&args.out.join("summary.json"), json.as_bytes())?;
    Ok(s)
}
