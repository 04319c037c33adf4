//! `sunlit node`: Sunlit as a ROS 2 node over DDS, without a ROS install (feature `ros2`).
//!
//! - `sunlit node run --calib CAL`: subscribes to the camera topics, runs the pipeline on every depth frame (paired
//!   with IR of the same stamp and the nearest colour within `--tolerance-ms`), publishes people.
//! - `sunlit node play RECORDING`: publishes a recording (folder or bag) as camera topics, like a live Kinect v2.
//! - `sunlit node echo`: subscribes to Sunlit's outputs and writes one JSON line per message (for tests and tools).
//!
//! Topics (namespace `--namespace`, default `/sunlit`):
//!
//! | topic | type | content |
//! |---|---|---|
//! | `detections` | `vision_msgs/Detection2DArray` | kept person boxes; `bbox` in pixels of the image they were found in (IR detections: depth/IR image, `header.frame_id` its optical frame; colour: colour image), `results[0]` = `person` + score, pose = torso point when tracked |
//! | `people` | `geometry_msgs/PoseArray` | confirmed tracks' torso points in the ToF camera's optical frame (REP 103 optical: x right, y down, z forward) |
//! | `tracks/markers` | `visualization_msgs/MarkerArray` | a cylinder and an id label per track, for rviz |
//! | `follow/target` | `geometry_msgs/PointStamped` | the followed person in `sunlit_ground` (REP 103 body axes: origin on the ground under the ToF camera, x forward, y left, z up) |
//! | `follow/state` | `std_msgs/String` | JSON `{"status", "track_id", "people_in_view"}` |
//!
//! Every output carries the input depth frame's `header.stamp`, so the latency of a message is its receive time
//! minus its stamp (camera clock = system clock on one machine). QoS: `sunlit_io::ros2::{camera_qos, output_qos}`.

use super::run::{DepthRuleArg, LightingMode};
use anyhow::Context as _;
use serde::Serialize;
use std::collections::{BTreeMap, VecDeque};
use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use sunlit::pipeline::{ModalityChoice, Pipeline};
use sunlit_core::{Frame, Modality};
use sunlit_io::calib::{load_calibration, SizeHint};
use sunlit_io::recording::{Recording, Stream, StreamImage};
use sunlit_io::ros::{self, color_from_image, depth_from_image, ir_from_image};
use sunlit_io::ros2::msg::{self, Marker};
use sunlit_io::ros2::{camera_qos, output_qos, take_all, Publisher, Ros2Node};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub command: NodeCommand,
}

#[derive(clap::Subcommand, Debug)]
pub enum NodeCommand {
    /// Subscribe to camera topics, publish people.
    Run(RunArgs),
    /// Publish a recording (folder or bag) as camera topics.
    Play(PlayArgs),
    /// Print Sunlit's outputs as JSON lines.
    Echo(EchoArgs),
}

#[derive(clap::Args, Debug, Clone)]
pub struct Common {
    /// DDS domain (ROS_DOMAIN_ID).
    #[arg(long, default_value_t = 0)]
    pub domain_id: u16,
    /// Namespace of Sunlit's outputs.
    #[arg(long, default_value = "/sunlit")]
    pub namespace: String,
}

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub common: Common,
    /// Rig calibration (file or folder, as `sunlit run --calib`).
    #[arg(long)]
    pub calib: PathBuf,
    #[arg(long, value_enum, default_value_t = ModalityChoice::Ir)]
    pub modality: ModalityChoice,
    #[arg(long, default_value = "/kinect2/sd/image_depth")]
    pub depth_topic: String,
    #[arg(long, default_value = "/kinect2/sd/image_ir")]
    pub ir_topic: String,
    #[arg(long, default_value = "/kinect2/hd/image_color")]
    pub color_topic: String,
    /// Subscribe best-effort (for cameras publishing with the `sensor_data` QoS).
    #[arg(long)]
    pub best_effort: bool,
    /// Colour is paired to depth frames within this many milliseconds.
    #[arg(long, default_value_t = 30.0)]
    pub tolerance_ms: f64,
    /// Height of the ToF camera above the ground (m).
    #[arg(long, default_value_t = 1.0)]
    pub camera_height: f64,
    /// Detector model: a built-in name or a file.
    #[arg(long, default_value = "opencv-default")]
    pub model: String,
    /// Write counters (frames, drops, processing time, CPU) as JSON here every second.
    #[arg(long)]
    pub stats: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct PlayArgs {
    #[command(flatten)]
    pub common: Common,
    /// Recording folder or bag.
    pub recording: PathBuf,
    /// Frames per second of the depth stream (other streams keep their offsets to it).
    #[arg(long, default_value_t = 30.0)]
    pub rate: f64,
    /// Play the recording this many times.
    #[arg(long, default_value_t = 1)]
    pub repeat: usize,
    /// Wait up to this many seconds for a subscriber before publishing.
    #[arg(long, default_value_t = 10.0)]
    pub wait_s: f64,
    /// Streams to publish (default: depth and IR).
    #[arg(long, value_delimiter = ',', default_value = "depth,ir")]
    pub streams: Vec<String>,
    /// Write `frame,stream,stamp_ns` of every published image here.
    #[arg(long)]
    pub log: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct EchoArgs {
    #[command(flatten)]
    pub common: Common,
    /// Output file (JSON lines; default stdout).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Stop after this many seconds (default: run until killed).
    #[arg(long)]
    pub duration_s: Option<f64>,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    match &args.command {
        NodeCommand::Run(a) => run_node(a),
        NodeCommand::Play(a) => play(a),
        NodeCommand::Echo(a) => echo(a),
    }
}

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

fn topic(ns: &str, t: &str) -> String {
    format!("{}/{t}", ns.trim_end_matches('/'))
}

/// User + system CPU seconds of this process (Linux `/proc/self/stat`; 0 elsewhere).
fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // fields after the `(comm)`: state is field 3; utime 14, stime 15 (1-based)
    let rest = s.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = 100.0; // USER_HZ on Linux
    let g = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (g(11) + g(12)) / tick
}

#[derive(Debug, Default, Serialize)]
struct NodeStats {
    images_received: BTreeMap<String, usize>,
    decode_errors: usize,
    take_errors: usize,
    frames_processed: usize,
    /// Complete frames not processed because a newer one was waiting (the node keeps up with the camera).
    frames_dropped_behind: usize,
    /// Depth frames that never got their IR partner (discarded after 1 s).
    frames_incomplete: usize,
    mean_process_ms: f64,
    median_process_ms: f64,
    cpu_percent: f64,
    wall_s: f64,
}

struct Outputs {
    det: Publisher<msg::Detection2DArray>,
    people: Publisher<msg::PoseArray>,
    markers: Publisher<msg::MarkerArray>,
    target: Publisher<msg::PointStamped>,
    state: Publisher<msg::StringMsg>,
}

fn header(stamp: u64, frame: &str) -> msg::Header {
    msg::Header {
        stamp: msg::Time::from_ns(stamp),
        frame_id: frame.into(),
    }
}

fn point(p: [f64; 3]) -> msg::Point {
    msg::Point {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

impl Outputs {
    fn new(node: &mut Ros2Node, ns: &str) -> anyhow::Result<Self> {
        Ok(Self {
            det: node.publisher(
                &topic(ns, "detections"),
                "vision_msgs",
                "Detection2DArray",
                output_qos(),
            )?,
            people: node.publisher(
                &topic(ns, "people"),
                "geometry_msgs",
                "PoseArray",
                output_qos(),
            )?,
            markers: node.publisher(
                &topic(ns, "tracks/markers"),
                "visualization_msgs",
                "MarkerArray",
                output_qos(),
            )?,
            target: node.publisher(
                &topic(ns, "follow/target"),
                "geometry_msgs",
                "PointStamped",
                output_qos(),
            )?,
            state: node.publisher(
                &topic(ns, "follow/state"),
                "std_msgs",
                "String",
                output_qos(),
            )?,
        })
    }

    fn publish(
        &self,
        r: &sunlit::pipeline::FrameResult,
        depth_frame: &str,
        color_frame: &str,
    ) -> anyhow::Result<()> {
        let stamp = r.timestamp_ns;
        let tracked: BTreeMap<u64, [f64; 3]> = r
            .tracks
            .iter()
            .filter_map(|t| t.camera_m.map(|p| (t.id, p)))
            .collect();
        let detections = r
            .detections
            .iter()
            .filter(|d| d.kept)
            .map(|d| {
                let [x, y, w, h] = d.person;
                let frame = if d.modality == Modality::Color {
                    color_frame
                } else {
                    depth_frame
                };
                let pose = d
                    .track_id
                    .and_then(|id| tracked.get(&id))
                    .map(|p| msg::Pose {
                        position: point(*p),
                        ..Default::default()
                    })
                    .unwrap_or_default();
                msg::Detection2D {
                    header: header(stamp, frame),
                    results: vec![msg::ObjectHypothesisWithPose {
                        hypothesis: msg::ObjectHypothesis {
                            class_id: "person".into(),
                            score: d.score,
                        },
                        pose: msg::PoseWithCovariance {
                            pose,
                            covariance: Default::default(),
                        },
                    }],
                    bbox: msg::BoundingBox2D {
                        center: msg::Pose2D {
                            position: msg::Point2D {
                                x: x + w / 2.0,
                                y: y + h / 2.0,
                            },
                            theta: 0.0,
                        },
                        size_x: w,
                        size_y: h,
                    },
                    id: d.track_id.map(|i| i.to_string()).unwrap_or_default(),
                }
            })
            .collect();
        let e = |e| anyhow::anyhow!("publish: {e:?}");
        self.det
            .publish(msg::Detection2DArray {
                header: header(stamp, depth_frame),
                detections,
            })
            .map_err(|x| e(format!("{x:?}")))?;
        self.people
            .publish(msg::PoseArray {
                header: header(stamp, depth_frame),
                poses: tracked
                    .values()
                    .map(|p| msg::Pose {
                        position: point(*p),
                        ..Default::default()
                    })
                    .collect(),
            })
            .map_err(|x| e(format!("{x:?}")))?;
        // cylinders stand along -y of the optical frame: rotate the marker's z axis onto -y (+90° about x)
        let upright = msg::Quaternion {
            x: std::f64::consts::FRAC_1_SQRT_2,
            y: 0.0,
            z: 0.0,
            w: std::f64::consts::FRAC_1_SQRT_2,
        };
        let mut markers = vec![Marker {
            header: header(stamp, depth_frame),
            action: Marker::DELETEALL,
            ..Default::default()
        }];
        for (&id, p) in &tracked {
            let target = r.follow.track_id == Some(id);
            let color = if target {
                msg::ColorRgba {
                    r: 0.0,
                    g: 1.0,
                    b: 1.0,
                    a: 0.8,
                }
            } else {
                msg::ColorRgba {
                    r: 1.0,
                    g: 1.0,
                    b: 0.0,
                    a: 0.6,
                }
            };
            markers.push(Marker {
                header: header(stamp, depth_frame),
                ns: "sunlit_tracks".into(),
                id: id as i32,
                kind: Marker::CYLINDER,
                action: Marker::ADD,
                pose: msg::Pose {
                    position: point(*p),
                    orientation: upright,
                },
                scale: msg::Point {
                    x: 0.5,
                    y: 0.5,
                    z: 1.7,
                },
                color,
                ..Default::default()
            });
            markers.push(Marker {
                header: header(stamp, depth_frame),
                ns: "sunlit_track_ids".into(),
                id: id as i32,
                kind: Marker::TEXT_VIEW_FACING,
                action: Marker::ADD,
                pose: msg::Pose {
                    position: point([p[0], p[1] - 1.0, p[2]]),
                    ..Default::default()
                },
                scale: msg::Point {
                    x: 0.0,
                    y: 0.0,
                    z: 0.25,
                },
                color,
                text: format!("#{id}"),
                ..Default::default()
            });
        }
        self.markers
            .publish(msg::MarkerArray { markers })
            .map_err(|x| e(format!("{x:?}")))?;
        let f = &r.follow;
        if let Some([gx, gz]) = f.position_m {
            self.target
                .publish(msg::PointStamped {
                    header: header(stamp, "sunlit_ground"),
                    point: msg::Point {
                        x: gz,
                        y: -gx,
                        z: 0.0,
                    },
                })
                .map_err(|x| e(format!("{x:?}")))?;
        }
        self.state
            .publish(msg::StringMsg {
                data: serde_json::json!({
                    "stamp_ns": stamp,
                    "status": f.status.as_str(),
                    "track_id": f.track_id,
                    "people_in_view": f.people_in_view,
                })
                .to_string(),
            })
            .map_err(|x| e(format!("{x:?}")))?;
        Ok(())
    }
}

#[derive(Default)]
struct Pending {
    depth: Option<msg::Image>,
    ir: Option<msg::Image>,
    first_seen: Option<Instant>,
}

fn run_node(a: &RunArgs) -> anyhow::Result<()> {
    let calib = load_calibration(&a.calib, SizeHint::default())
        .with_context(|| format!("calibration {}", a.calib.display()))?;
    let run_args = super::run::Args {
        recording: PathBuf::new(),
        topics: Default::default(),
        modality: a.modality,
        out: PathBuf::new(),
        calib: Some(a.calib.clone()),
        model: a.model.clone(),
        color_detect_size: None,
        tolerance_ms: a.tolerance_ms,
        camera_height: a.camera_height,
        camera_tilt_deg: 0.0,
        estimate_ground: false,
        depth_rule: DepthRuleArg::Band,
        min_height: 1.0,
        max_height: 2.1,
        hit_threshold: 0.0,
        lighting: LightingMode::Auto,
        follow_id: None,
        draw_every: 0,
        quiet: true,
    };
    let color_size = (calib.color.width(), calib.color.height());
    let detect = if color_size.0 >= 1920 {
        (color_size.0 / 2, color_size.1 / 2)
    } else {
        color_size
    };
    let spec = super::run::pipeline_spec(&run_args, detect)?;
    let model = sunlit_io::model::load_model(&a.model)?;
    let mut pipeline = Pipeline::new(calib, model, spec)?;

    let mut node = Ros2Node::new(&a.common.namespace, "sunlit_node", a.common.domain_id)?;
    let q = camera_qos(a.best_effort);
    let want_ir = a.modality != ModalityChoice::Color;
    let want_color = a.modality != ModalityChoice::Ir;
    let depth_sub =
        node.subscription::<msg::Image>(&a.depth_topic, "sensor_msgs", "Image", q.clone())?;
    let ir_sub = if want_ir {
        Some(node.subscription::<msg::Image>(&a.ir_topic, "sensor_msgs", "Image", q.clone())?)
    } else {
        None
    };
    let color_sub = if want_color {
        Some(node.subscription::<msg::Image>(&a.color_topic, "sensor_msgs", "Image", q)?)
    } else {
        None
    };
    let out = Outputs::new(&mut node, &a.common.namespace)?;
    eprintln!(
        "sunlit node: domain {}, {} -> {}/{{detections,people,tracks/markers,follow/target,follow/state}}",
        a.common.domain_id, a.depth_topic, a.common.namespace
    );

    let tol_ns = (a.tolerance_ms * 1e6) as u64;
    let mut pending: BTreeMap<u64, Pending> = BTreeMap::new();
    let mut colors: VecDeque<msg::Image> = VecDeque::new();
    let mut stats = NodeStats::default();
    let mut times: Vec<f64> = Vec::new();
    let (t0, cpu0) = (Instant::now(), cpu_seconds());
    let mut index = 0usize;
    let mut last_stats = Instant::now();
    loop {
        let mut got = false;
        for m in take_all(&depth_sub, &mut stats.take_errors) {
            got = true;
            *stats.images_received.entry("depth".into()).or_default() += 1;
            let e = pending.entry(m.header.stamp.to_ns()).or_default();
            e.first_seen.get_or_insert_with(Instant::now);
            e.depth = Some(m);
        }
        if let Some(s) = &ir_sub {
            for m in take_all(s, &mut stats.take_errors) {
                got = true;
                *stats.images_received.entry("ir".into()).or_default() += 1;
                let e = pending.entry(m.header.stamp.to_ns()).or_default();
                e.first_seen.get_or_insert_with(Instant::now);
                e.ir = Some(m);
            }
        }
        if let Some(s) = &color_sub {
            for m in take_all(s, &mut stats.take_errors) {
                got = true;
                *stats.images_received.entry("color".into()).or_default() += 1;
                colors.push_back(m);
                if colors.len() > 8 {
                    colors.pop_front();
                }
            }
        }
        // the newest complete frame runs; older complete ones are dropped (counted), stale partial ones discarded
        let complete: Vec<u64> = pending
            .iter()
            .filter(|(_, p)| p.depth.is_some() && (!want_ir || p.ir.is_some()))
            .map(|(t, _)| *t)
            .collect();
        let newest = complete.last().copied();
        if let Some(t) = newest {
            stats.frames_dropped_behind += complete.len() - 1;
            let p = pending.remove(&t).unwrap_or_default();
            pending.retain(|k, v| {
                let keep = *k > t
                    && v.first_seen
                        .is_some_and(|s| s.elapsed() < Duration::from_secs(1));
                if !keep && *k < t && v.depth.is_some() && !complete.contains(k) {
                    stats.frames_incomplete += 1;
                }
                keep
            });
            let Some(d) = p.depth else { continue };
            let depth_frame = d.header.frame_id.clone();
            let decoded = (|| -> Result<Frame, sunlit_io::IoError> {
                let color = colors
                    .iter()
                    .filter(|c| c.header.stamp.to_ns().abs_diff(t) <= tol_ns)
                    .min_by_key(|c| c.header.stamp.to_ns().abs_diff(t));
                Ok(Frame {
                    index,
                    timestamp_ns: t,
                    depth_mm: Some(
                        depth_from_image(&d.as_image_msg()).map_err(|e| e.at(&a.depth_topic))?,
                    ),
                    ir: p
                        .ir
                        .as_ref()
                        .map(|m| ir_from_image(&m.as_image_msg()).map_err(|e| e.at(&a.ir_topic)))
                        .transpose()?,
                    color: color
                        .map(|m| {
                            color_from_image(&m.as_image_msg()).map_err(|e| e.at(&a.color_topic))
                        })
                        .transpose()?,
                })
            })();
            let frame = match decoded {
                Ok(f) => f,
                Err(e) => {
                    stats.decode_errors += 1;
                    eprintln!("warning: frame at {t} skipped: {e}");
                    continue;
                }
            };
            let color_frame = colors
                .back()
                .map(|c| c.header.frame_id.clone())
                .unwrap_or_default();
            let start = Instant::now();
            match pipeline.process(&frame) {
                Ok(r) => {
                    out.publish(&r, &depth_frame, &color_frame)?;
                    times.push(start.elapsed().as_secs_f64() * 1e3);
                    stats.frames_processed += 1;
                    index += 1;
                }
                Err(e) => {
                    stats.decode_errors += 1;
                    eprintln!("warning: frame at {t} skipped: {e}");
                }
            }
            continue;
        }
        if last_stats.elapsed() > Duration::from_secs(1) {
            write_stats(a, &mut stats, &times, t0, cpu0)?;
            last_stats = Instant::now();
        }
        if !got {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

fn write_stats(
    a: &RunArgs,
    s: &mut NodeStats,
    times: &[f64],
    t0: Instant,
    cpu0: f64,
) -> anyhow::Result<()> {
    let Some(p) = &a.stats else { return Ok(()) };
    let mut t = times.to_vec();
    t.sort_by(|a, b| a.total_cmp(b));
    s.mean_process_ms = t.iter().sum::<f64>() / t.len().max(1) as f64;
    s.median_process_ms = t.get(t.len() / 2).copied().unwrap_or(0.0);
    s.wall_s = t0.elapsed().as_secs_f64();
    s.cpu_percent = 100.0 * (cpu_seconds() - cpu0) / s.wall_s.max(1e-9);
    sunlit_io::image_io::write_atomic(p, serde_json::to_string_pretty(s)?.as_bytes())?;
    Ok(())
}

fn play(a: &PlayArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        a.rate.is_finite() && a.rate > 0.0,
        "--rate must be positive"
    );
    let rec = Recording::open(&a.recording)?;
    let mut node = Ros2Node::new("/", "sunlit_player", a.common.domain_id)?;
    let q = camera_qos(false);
    let mut pubs: Vec<(Stream, &str, Publisher<msg::Image>)> = Vec::new();
    for s in &a.streams {
        let (stream, t, frame) = match s.as_str() {
            "depth" => (
                Stream::Depth,
                "/kinect2/sd/image_depth",
                sunlit_io::bag::DEPTH_FRAME,
            ),
            "ir" => (
                Stream::Ir,
                "/kinect2/sd/image_ir",
                sunlit_io::bag::DEPTH_FRAME,
            ),
            "color" => (
                Stream::Color,
                "/kinect2/hd/image_color",
                sunlit_io::bag::COLOR_FRAME,
            ),
            other => anyhow::bail!("unknown stream `{other}` (depth, ir, color)"),
        };
        pubs.push((
            stream,
            frame,
            node.publisher(t, "sensor_msgs", "Image", q.clone())?,
        ));
    }
    // decode everything up front so publishing keeps the rate
    let depth = rec.stream(Stream::Depth);
    anyhow::ensure!(
        !depth.is_empty(),
        "{}: no depth stream",
        a.recording.display()
    );
    let t_first = depth[0].timestamp_ns;
    let period = 1e9 / a.rate;
    let src_period = if depth.len() > 1 {
        (depth[depth.len() - 1].timestamp_ns - t_first) as f64 / (depth.len() - 1) as f64
    } else {
        period
    };
    let mut events: Vec<(u64, usize, usize, ros::ImageMsg<'static>)> = Vec::new();
    for (pi, (s, frame, _)) in pubs.iter().enumerate() {
        for (k, f) in rec.stream(*s).iter().enumerate() {
            let offset =
                ((f.timestamp_ns.saturating_sub(t_first)) as f64 / src_period * period) as u64;
            let h = ros::Header {
                stamp: ros::Time::default(),
                frame_id: (*frame).into(),
                seq: 0,
            };
            let m = match rec.load_one(*s, &f.source)? {
                StreamImage::Depth(d) => ros::image_from_u16(&d, h),
                StreamImage::Ir(d) => ros::image_from_u16(&d, h),
                StreamImage::Color(c) => ros::image_from_rgb(&c, h),
            };
            events.push((offset, pi, k, m));
        }
    }
    events.sort_by_key(|e| (e.0, e.1));
    let start_wait = Instant::now();
    while pubs[0].2.get_subscription_count(node_ref(&node)) == 0
        && start_wait.elapsed().as_secs_f64() < a.wait_s
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    eprintln!(
        "{} subscriber(s) after {:.1} s",
        pubs[0].2.get_subscription_count(node_ref(&node)),
        start_wait.elapsed().as_secs_f64()
    );
    let mut log = match &a.log {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?,
        )),
        None => None,
    };
    if let Some(l) = log.as_mut() {
        writeln!(l, "frame,stream,stamp_ns")?;
    }
    let cycle = events.last().map(|e| e.0).unwrap_or(0) + period as u64;
    let t0 = Instant::now();
    let mut published = 0usize;
    let mut tick = ((usize::MAX, 0u64), 0u64);
    for rep in 0..a.repeat {
        for (offset, pi, k, m) in &events {
            let due = Duration::from_nanos(rep as u64 * cycle + offset);
            if let Some(w) = due.checked_sub(t0.elapsed()) {
                std::thread::sleep(w);
            }
            // like a live camera: stamped with the clock at capture (now); one stamp for all streams of a tick
            let key = (rep, *offset);
            if tick.0 != key {
                let n = now_ns();
                tick = (key, n - n % 1000);
            }
            let stamp = tick.1;
            let mut msg = sunlit_io::ros2::msg::Image::from_image_msg(m.clone());
            msg.header.stamp = msg::Time::from_ns(stamp);
            let (s, _, p) = &pubs[*pi];
            p.publish(msg)
                .map_err(|e| anyhow::anyhow!("publish: {e:?}"))?;
            published += 1;
            if let Some(l) = log.as_mut() {
                writeln!(l, "{},{},{}", k, s.dir_name(), stamp)?;
            }
        }
    }
    if let Some(mut l) = log {
        l.flush()?;
    }
    eprintln!("published {published} images");
    // let reliable delivery finish before the participant goes away
    std::thread::sleep(Duration::from_millis(500));
    Ok(())
}

fn node_ref(n: &Ros2Node) -> &ros2_client::Node {
    n.inner()
}

#[derive(Serialize)]
struct EchoLine<'a> {
    topic: &'a str,
    stamp_ns: u64,
    recv_ns: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    boxes: Option<Vec<[f64; 5]>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    points: Option<Vec<[f64; 3]>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    state: Option<serde_json::Value>,
}

fn echo(a: &EchoArgs) -> anyhow::Result<()> {
    let mut node = Ros2Node::new("/", "sunlit_echo", a.common.domain_id)?;
    let ns = &a.common.namespace;
    let q = output_qos();
    let det = node.subscription::<msg::Detection2DArray>(
        &topic(ns, "detections"),
        "vision_msgs",
        "Detection2DArray",
        q.clone(),
    )?;
    let people = node.subscription::<msg::PoseArray>(
        &topic(ns, "people"),
        "geometry_msgs",
        "PoseArray",
        q.clone(),
    )?;
    let state = node.subscription::<msg::StringMsg>(
        &topic(ns, "follow/state"),
        "std_msgs",
        "String",
        q.clone(),
    )?;
    let _markers = node.subscription::<msg::MarkerArray>(
        &topic(ns, "tracks/markers"),
        "visualization_msgs",
        "MarkerArray",
        q,
    )?;
    let mut out: Box<dyn Write> = match &a.out {
        Some(p) => {
            Box::new(std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?)
        }
        None => Box::new(std::io::stdout()),
    };
    let t0 = Instant::now();
    let mut errors = 0usize;
    let det_topic = topic(ns, "detections");
    let people_topic = topic(ns, "people");
    let state_topic = topic(ns, "follow/state");
    loop {
        let mut got = false;
        for m in take_all(&det, &mut errors) {
            got = true;
            let line = EchoLine {
                topic: &det_topic,
                stamp_ns: m.header.stamp.to_ns(),
                recv_ns: now_ns(),
                boxes: Some(
                    m.detections
                        .iter()
                        .map(|d| {
                            let b = &d.bbox;
                            let score =
                                d.results.first().map(|r| r.hypothesis.score).unwrap_or(0.0);
                            [
                                b.center.position.x - b.size_x / 2.0,
                                b.center.position.y - b.size_y / 2.0,
                                b.size_x,
                                b.size_y,
                                score,
                            ]
                        })
                        .collect(),
                ),
                points: None,
                state: None,
            };
            writeln!(out, "{}", serde_json::to_string(&line)?)?;
        }
        for m in take_all(&people, &mut errors) {
            got = true;
            let line = EchoLine {
                topic: &people_topic,
                stamp_ns: m.header.stamp.to_ns(),
                recv_ns: now_ns(),
                boxes: None,
                points: Some(
                    m.poses
                        .iter()
                        .map(|p| [p.position.x, p.position.y, p.position.z])
                        .collect(),
                ),
                state: None,
            };
            writeln!(out, "{}", serde_json::to_string(&line)?)?;
        }
        for m in take_all(&state, &mut errors) {
            got = true;
            let v: serde_json::Value =
                serde_json::from_str(&m.data).unwrap_or(serde_json::Value::Null);
            let line = EchoLine {
                topic: &state_topic,
                stamp_ns: v["stamp_ns"].as_u64().unwrap_or(0),
                recv_ns: now_ns(),
                boxes: None,
                points: None,
                state: Some(v),
            };
            writeln!(out, "{}", serde_json::to_string(&line)?)?;
        }
        if got {
            out.flush()?;
        } else {
            if a.duration_s.is_some_and(|d| t0.elapsed().as_secs_f64() > d) {
                return Ok(());
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}
