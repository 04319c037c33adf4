//! `sunlit node`: Sunlit as a ROS 2 node over DDS, without a ROS install (feature `ros2`).
//!
//! - `sunlit node run [--calib CAL]`: subscribes to the camera topics, runs the pipeline on every depth frame (paired
//!   with IR of the same stamp and the nearest colour within `--tolerance-ms`), publishes people. Without `--calib`
//!   the rig calibration comes from the image topics' `camera_info` and `/tf_static`, built as a bag's is
//!   (`sunlit_io::ros::rig_calibration`); frames before it is complete are skipped and counted.
//! - `sunlit node play RECORDING`: publishes a recording (folder or bag) as camera topics, like a live Kinect v2,
//!   with `CameraInfo` beside every image and the depth camera's pose on `/tf_static`.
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
//! | `registered/image_depth` | `sensor_msgs/Image` (`16UC1`, mm) | `--publish-registered-depth`: depth registered onto the colour camera at the detection size, colour optical frame; its `CameraInfo` on `registered/camera_info` |
//! | `cloud` | `sensor_msgs/PointCloud2` | `--publish-cloud`: measured depth pixels (every `--cloud-stride`th in x and y) as `x y z rgb` float32 (metres; rgb packed `0x00RRGGBB`), ToF optical frame, unorganised (height 1, dense); colour from the colour frame where it sees the point, else IR grey |
//!
//! Image topics ending in `/compressed` (or `/compressedDepth`) are `sensor_msgs/CompressedImage` (JPEG / PNG
//! colour, 16-bit PNG or compressedDepth depth and IR); `--compressed` appends `/compressed` to each image topic.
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
use sunlit_camera::{CameraModel, RgbdCalibration};
use sunlit_core::{DepthMm, Frame, Image, Ir16, Modality, Rgb8};
use sunlit_hog::{ir_to_gray8, IrMapping};
use sunlit_io::calib::{load_calibration, SizeHint};
use sunlit_io::recording::{Recording, Stream, StreamImage};
use sunlit_io::ros;
use sunlit_io::ros2::msg::{self, Marker};
use sunlit_io::ros2::{
    camera_publisher_qos, camera_qos, latched_qos, output_qos, take_all, take_all_received,
    NetworkInterfaces, Publisher, Ros2Node, Subscription,
};
use sunlit_register::{ColorOnDepth, RegisterSpec, Registration, Upsample};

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
    /// Network interfaces (names such as `lo`, or addresses) DDS announces itself and joins multicast on;
    /// repeat or separate with commas. Default: all, as ROS 2.
    #[arg(long, value_delimiter = ',')]
    pub interface: Vec<String>,
}

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub common: Common,
    /// Rig calibration (file or folder, as `sunlit run --calib`). Default: from the image topics' `camera_info`
    /// and `/tf_static` (frames before they arrive are skipped).
    #[arg(long)]
    pub calib: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = ModalityChoice::Ir)]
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
    /// Best effort is the default now; accepted for old command lines.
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
    /// Calibration published as `CameraInfo` + `/tf_static` (default: the recording's own).
    #[arg(long)]
    pub calib: Option<PathBuf>,
    /// Also publish each stream as `sensor_msgs/CompressedImage` on `<topic>/compressed` (16-bit PNG depth and
    /// IR, JPEG colour), as image_transport does beside the raw topic.
    #[arg(long)]
    pub compressed: bool,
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

fn publish_err(e: impl std::fmt::Debug) -> anyhow::Error {
    anyhow::anyhow!("publish: {e:?}")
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
    /// Complete frames skipped because the calibration (`camera_info`, `/tf_static`) was not complete yet.
    frames_without_calibration: usize,
    /// `CameraInfo` messages rejected (size disagreeing with the images, unusable model); each is waited past.
    camera_info_rejected: usize,
    /// Frames whose registered depth / cloud were not published: the previous ones were still being sent.
    extras_skipped_busy: usize,
    /// Remote endpoints DDS refused to match with ours, per topic (an incompatible QoS policy or message type;
    /// each is warned about once).
    qos_incompatible: BTreeMap<String, usize>,
    /// `--calib FILE`, or the topics the calibration was built from.
    calibration: String,
    mean_process_ms: f64,
    median_process_ms: f64,
    /// Depth image stamp → received by this node's DDS reader (the transport, before any queueing in the node).
    median_receive_ms: f64,
    p95_receive_ms: f64,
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
    depth: Option<CamMsg>,
    ir: Option<CamMsg>,
    first_seen: Option<Instant>,
}

/// A camera image as it arrived: raw or compressed (decoded by the same converters the bag readers use).
enum CamMsg {
    Raw(msg::Image),
    Compressed(msg::CompressedImage),
}

impl CamMsg {
    fn header(&self) -> &msg::Header {
        match self {
            CamMsg::Raw(m) => &m.header,
            CamMsg::Compressed(m) => &m.header,
        }
    }
    fn stamp(&self) -> u64 {
        self.header().stamp.to_ns()
    }
    fn depth(&self) -> Result<Image<DepthMm>, sunlit_io::IoError> {
        match self {
            CamMsg::Raw(m) => ros::depth_from_image(&m.as_image_msg()),
            CamMsg::Compressed(m) => ros::depth_from_compressed(&m.as_compressed_msg()),
        }
    }
    fn ir(&self) -> Result<Image<Ir16>, sunlit_io::IoError> {
        match self {
            CamMsg::Raw(m) => ros::ir_from_image(&m.as_image_msg()),
            CamMsg::Compressed(m) => ros::ir_from_compressed(&m.as_compressed_msg()),
        }
    }
    fn color(&self) -> Result<Image<Rgb8>, sunlit_io::IoError> {
        match self {
            CamMsg::Raw(m) => ros::color_from_image(&m.as_image_msg()),
            CamMsg::Compressed(m) => ros::color_from_compressed(&m.as_compressed_msg()),
        }
    }
}

/// image_transport's convention: the transport is the last name of the topic.
fn is_compressed_topic(t: &str) -> bool {
    t.ends_with("/compressed") || t.ends_with("/compressedDepth")
}

enum ImageSub {
    Raw(Subscription<msg::Image>),
    Compressed(Subscription<msg::CompressedImage>),
}

impl ImageSub {
    fn new(node: &mut Ros2Node, topic: &str, q: &ros2_client::QosProfile) -> anyhow::Result<Self> {
        Ok(if is_compressed_topic(topic) {
            ImageSub::Compressed(node.subscription(
                topic,
                "sensor_msgs",
                "CompressedImage",
                q.clone(),
            )?)
        } else {
            ImageSub::Raw(node.subscription(topic, "sensor_msgs", "Image", q.clone())?)
        })
    }
    fn take(&self, errors: &mut usize) -> Vec<CamMsg> {
        self.take_received(errors)
            .into_iter()
            .map(|(m, _)| m)
            .collect()
    }
    /// With the time DDS received each image (ns since the epoch).
    fn take_received(&self, errors: &mut usize) -> Vec<(CamMsg, Option<u64>)> {
        match self {
            ImageSub::Raw(s) => take_all_received(s, errors)
                .into_iter()
                .map(|(m, t)| (CamMsg::Raw(m), t))
                .collect(),
            ImageSub::Compressed(s) => take_all_received(s, errors)
                .into_iter()
                .map(|(m, t)| (CamMsg::Compressed(m), t))
                .collect(),
        }
    }
}

/// The rig calibration as it arrives on `camera_info` and `/tf_static` (no `--calib`).
struct CalibInbox {
    depth_topic: String,
    depth_info: Subscription<msg::CameraInfo>,
    /// The colour camera's `camera_info` (when colour is used or registered depth is published).
    color: Option<(String, Subscription<msg::CameraInfo>)>,
    tf: Subscription<msg::TfMessage>,
    last_depth: Option<ros::CameraInfoMsg>,
    last_color: Option<ros::CameraInfoMsg>,
    transforms: Vec<ros::TransformStampedMsg>,
    warned: std::collections::BTreeSet<String>,
}

impl CalibInbox {
    fn new(
        node: &mut Ros2Node,
        depth_topic: &str,
        color_topic: Option<&str>,
        reliable: bool,
    ) -> anyhow::Result<Self> {
        // volatile camera_info (matches per-frame publishers, latched ones too); /tf_static transient-local as
        // tf2's static listener asks, since it is published once
        let q = camera_qos(reliable);
        let depth_topic = ros_info_topic(depth_topic);
        let depth_info = node.subscription(&depth_topic, "sensor_msgs", "CameraInfo", q.clone())?;
        let color = if let Some(ct) = color_topic {
            let t = ros_info_topic(ct);
            let s = node.subscription(&t, "sensor_msgs", "CameraInfo", q)?;
            Some((t, s))
        } else {
            None
        };
        let tf = node.subscription("/tf_static", "tf2_msgs", "TFMessage", latched_qos())?;
        Ok(Self {
            depth_topic,
            depth_info,
            color,
            tf,
            last_depth: None,
            last_color: None,
            transforms: Vec::new(),
            warned: Default::default(),
        })
    }

    fn poll(&mut self, errors: &mut usize) {
        if let Some(m) = take_all(&self.depth_info, errors).pop() {
            self.last_depth = Some(m.to_msg());
        }
        if let Some((_, s)) = &self.color {
            if let Some(m) = take_all(s, errors).pop() {
                self.last_color = Some(m.to_msg());
            }
        }
        for m in take_all(&self.tf, errors) {
            self.transforms.extend(m.to_msg().transforms);
        }
    }

    fn describe(&self) -> String {
        let mut v = vec![self.depth_topic.clone()];
        if let Some((t, _)) = &self.color {
            v.push(t.clone());
            v.push("/tf_static".into());
        }
        v.join(" + ")
    }

    /// The calibration for a frame with these images, once every part has arrived. A `CameraInfo` that does not
    /// fit the images is dropped (counted, warned once per reason) and a newer one awaited.
    fn try_build(
        &mut self,
        frame: &Frame,
        depth_frame: &str,
        color_frame: Option<&str>,
        stats: &mut NodeStats,
    ) -> Option<RgbdCalibration> {
        let depth_info = self.last_depth.as_ref()?;
        let color_info = match &self.color {
            Some(_) => Some(self.last_color.as_ref()?),
            None => None,
        };
        let color_frame = color_frame
            .map(str::to_string)
            .or_else(|| color_info.map(|c| c.header.frame_id.clone()))
            .unwrap_or_default();
        // the transform not there yet: wait (rig_calibration would call it an error)
        if color_info.is_some()
            && color_frame != depth_frame
            && matches!(
                ros::find_transform(&self.transforms, &color_frame, depth_frame),
                Ok(None)
            )
        {
            return None;
        }
        let color_topic = self
            .color
            .as_ref()
            .map(|(t, _)| t.clone())
            .unwrap_or_default();
        let hint = SizeHint {
            depth: frame.depth_mm.as_ref().map(|d| d.size()),
            color: frame.color.as_ref().map(|c| c.size()),
        };
        let transforms = &self.transforms;
        let r = ros::rig_calibration(
            ros::RigCamera {
                info: depth_info,
                frame_id: depth_frame,
                origin: &self.depth_topic,
            },
            color_info.map(|info| ros::RigCamera {
                info,
                frame_id: &color_frame,
                origin: &color_topic,
            }),
            hint,
            |cf, df| {
                ros::find_transform(transforms, cf, df)?.ok_or_else(|| {
                    sunlit_io::IoError::Invalid {
                        path: "/tf_static".into(),
                        reason: format!("no transform between `{cf}` and `{df}`"),
                    }
                })
            },
        );
        match r {
            Ok(c) => Some(c),
            Err(e) => {
                stats.camera_info_rejected += 1;
                let e = e.to_string();
                if self.warned.insert(e.clone()) {
                    eprintln!("warning: camera_info rejected, waiting for another: {e}");
                }
                // both infos may be at fault; a fresh pair is awaited
                self.last_depth = None;
                self.last_color = None;
                None
            }
        }
    }
}

fn ros_info_topic(image_topic: &str) -> String {
    let t = image_topic
        .strip_suffix("/compressedDepth")
        .unwrap_or(image_topic);
    sunlit_io::bag::info_topic(t)
}

fn with_compressed(t: &str, on: bool) -> String {
    if on && !is_compressed_topic(t) {
        format!("{}/compressed", t.trim_end_matches('/'))
    } else {
        t.to_string()
    }
}

fn build_pipeline(a: &RunArgs, calib: RgbdCalibration) -> anyhow::Result<Pipeline> {
    let run_args = super::run::Args {
        recording: PathBuf::new(),
        topics: Default::default(),
        modality: a.modality,
        out: PathBuf::new(),
        calib: a.calib.clone(),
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
        // The node publishes; with `rerun` also built, it does not log to a viewer.
        #[cfg(feature = "rerun")]
        rerun: None,
        #[cfg(feature = "rerun")]
        rerun_connect: None,
        #[cfg(feature = "rerun")]
        rerun_spawn: false,
    };
    let color_size = (calib.color.width(), calib.color.height());
    let detect = if color_size.0 >= 1920 {
        (color_size.0 / 2, color_size.1 / 2)
    } else {
        color_size
    };
    let spec = super::run::pipeline_spec(&run_args, detect)?;
    let model = sunlit_io::model::load_model(&a.model)?;
    Ok(Pipeline::new(calib, model, spec)?)
}

/// One frame's inputs of the optional outputs, handed to their publishing thread.
struct ExtrasJob {
    stamp: u64,
    depth_frame: String,
    color_frame: String,
    /// The depth registered onto the colour camera at the detection size, and that camera.
    registered: Option<(Image<DepthMm>, CameraModel)>,
    cloud: Option<CloudJob>,
}

struct CloudJob {
    stride: usize,
    calib: RgbdCalibration,
    ir_mapping: IrMapping,
    depth: Image<DepthMm>,
    ir: Option<Image<Ir16>>,
    color: Option<Image<Rgb8>>,
}

/// The optional outputs (registered depth, point cloud), built and published on a thread of their own so the
/// people outputs never wait for a 3 MB cloud; a frame arriving while the previous one is still being sent is
/// skipped for them (counted in `extras_skipped_busy`).
struct Extras {
    tx: Option<std::sync::mpsc::SyncSender<ExtrasJob>>,
    registered: bool,
    cloud: bool,
    cloud_stride: usize,
}

impl Extras {
    fn new(node: &mut Ros2Node, a: &RunArgs) -> anyhow::Result<Self> {
        let ns = &a.common.namespace;
        let registered = if a.publish_registered_depth {
            Some((
                node.publisher::<msg::Image>(
                    &topic(ns, "registered/image_depth"),
                    "sensor_msgs",
                    "Image",
                    output_qos(),
                )?,
                node.publisher::<msg::CameraInfo>(
                    &topic(ns, "registered/camera_info"),
                    "sensor_msgs",
                    "CameraInfo",
                    output_qos(),
                )?,
            ))
        } else {
            None
        };
        let cloud = if a.publish_cloud {
            Some(node.publisher::<msg::PointCloud2>(
                &topic(ns, "cloud"),
                "sensor_msgs",
                "PointCloud2",
                output_qos(),
            )?)
        } else {
            None
        };
        let (want_registered, want_cloud) = (registered.is_some(), cloud.is_some());
        if !want_registered && !want_cloud {
            return Ok(Self {
                tx: None,
                registered: false,
                cloud: false,
                cloud_stride: 1,
            });
        }
        let (tx, rx) = std::sync::mpsc::sync_channel::<ExtrasJob>(1);
        std::thread::Builder::new()
            .name("sunlit-extras".into())
            .spawn(move || {
                let mut reg: Option<Registration> = None;
                let mut warned = false;
                for job in rx {
                    if let Err(e) =
                        publish_extras(&job, registered.as_ref(), cloud.as_ref(), &mut reg)
                    {
                        if !warned {
                            eprintln!("warning: registered depth / cloud not published: {e}");
                            warned = true;
                        }
                    }
                }
            })?;
        Ok(Self {
            tx: Some(tx),
            registered: want_registered,
            cloud: want_cloud,
            cloud_stride: a.cloud_stride as usize,
        })
    }

    /// Hands this frame to the publishing thread; `false` when it was still busy (the frame is skipped for them).
    fn send(
        &self,
        pipeline: &mut Pipeline,
        frame: &Frame,
        depth_frame: &str,
        color_frame: &str,
    ) -> anyhow::Result<bool> {
        let Some(tx) = &self.tx else { return Ok(true) };
        let registered = if self.registered {
            let cam = *pipeline.color_detect_camera();
            pipeline.registered_depth()?.map(|r| (r.clone(), cam))
        } else {
            None
        };
        let cloud = match (self.cloud, pipeline.depth()) {
            (true, Some(d)) => Some(CloudJob {
                stride: self.cloud_stride,
                calib: *pipeline.calibration(),
                ir_mapping: pipeline.spec().ir_mapping,
                depth: d.clone(),
                ir: frame.ir.clone(),
                color: frame.color.clone(),
            }),
            _ => None,
        };
        let job = ExtrasJob {
            stamp: frame.timestamp_ns,
            depth_frame: depth_frame.into(),
            color_frame: color_frame.into(),
            registered,
            cloud,
        };
        match tx.try_send(job) {
            Ok(()) => Ok(true),
            Err(std::sync::mpsc::TrySendError::Full(_)) => Ok(false),
            Err(std::sync::mpsc::TrySendError::Disconnected(_)) => {
                anyhow::bail!("the registered depth / cloud thread ended")
            }
        }
    }
}

fn publish_extras(
    job: &ExtrasJob,
    registered: Option<&(Publisher<msg::Image>, Publisher<msg::CameraInfo>)>,
    cloud: Option<&Publisher<msg::PointCloud2>>,
    reg: &mut Option<Registration>,
) -> anyhow::Result<()> {
    let h = |f: &str| ros::Header {
        stamp: ros::Time::from_ns(job.stamp),
        frame_id: f.into(),
        seq: 0,
    };
    if let (Some((img, info)), Some((r, cam))) = (registered, &job.registered) {
        img.publish(msg::Image::from_image_msg(ros::image_from_u16(
            r,
            h(&job.color_frame),
        )))
        .map_err(publish_err)?;
        info.publish(msg::CameraInfo::from_msg(&ros::camera_info_msg(
            cam,
            h(&job.color_frame),
        )))
        .map_err(publish_err)?;
    }
    let (Some(p), Some(c)) = (cloud, &job.cloud) else {
        return Ok(());
    };
    if reg.is_none() {
        *reg = Some(Registration::new(
            &c.calib,
            RegisterSpec::with_upsample(Upsample::Nearest),
        )?);
    }
    let Some(reg) = reg.as_mut() else {
        return Ok(());
    };
    let ck = c.calib.color.intrinsics;
    let colors = match (&c.color, &c.ir) {
        (Some(col), _) if col.size() == (ck.width, ck.height) => {
            Some(reg.color_on_depth(&c.depth, col)?)
        }
        (_, Some(ir)) if ir.size() == c.depth.size() => {
            // no colour: IR as grey, as the IR detector sees it
            let g = ir_to_gray8(ir, &c.ir_mapping);
            let rgb: Vec<u8> = g.as_slice().iter().flat_map(|&v| [v, v, v]).collect();
            Some(ColorOnDepth {
                color: Image::from_vec(ir.width(), ir.height(), rgb)?,
                valid: Image::filled(ir.width(), ir.height(), 255),
            })
        }
        _ => None,
    };
    let points = if c.stride > 1 {
        // pixels off the stride grid read as "no measurement", which the cloud skips
        let (w, st) = (c.depth.width(), c.stride);
        let mut d = c.depth.clone();
        for (i, v) in d.as_mut_slice().iter_mut().enumerate() {
            if (i % w) % st != 0 || (i / w) % st != 0 {
                *v = 0;
            }
        }
        reg.point_cloud(&d, colors.as_ref())?
    } else {
        reg.point_cloud(&c.depth, colors.as_ref())?
    };
    p.publish(msg::PointCloud2::from_msg(ros::point_cloud2_msg(
        &points,
        h(&job.depth_frame),
    )))
    .map_err(publish_err)?;
    Ok(())
}

fn run_node(a: &RunArgs) -> anyhow::Result<()> {
    let mut pipeline = match &a.calib {
        Some(p) => {
            let calib = load_calibration(p, SizeHint::default())
                .with_context(|| format!("calibration {}", p.display()))?;
            Some(build_pipeline(a, calib)?)
        }
        None => None,
    };

    let mut node = Ros2Node::on(
        &a.common.namespace,
        "sunlit_node",
        a.common.domain_id,
        &NetworkInterfaces::from_args(&a.common.interface),
    )?;
    let q = camera_qos(a.reliable);
    let want_ir = a.modality != ModalityChoice::Color;
    let want_color = a.modality != ModalityChoice::Ir;
    let depth_topic = with_compressed(&a.depth_topic, a.compressed);
    let ir_topic = with_compressed(&a.ir_topic, a.compressed);
    let color_topic = with_compressed(&a.color_topic, a.compressed);
    let depth_sub = ImageSub::new(&mut node, &depth_topic, &q)?;
    let ir_sub = if want_ir {
        Some(ImageSub::new(&mut node, &ir_topic, &q)?)
    } else {
        None
    };
    let color_sub = if want_color {
        Some(ImageSub::new(&mut node, &color_topic, &q)?)
    } else {
        None
    };
    let mut inbox = if a.calib.is_none() {
        let with_color = want_color || a.publish_registered_depth;
        Some(CalibInbox::new(
            &mut node,
            &depth_topic,
            with_color.then_some(color_topic.as_str()),
            a.reliable,
        )?)
    } else {
        None
    };
    let out = Outputs::new(&mut node, &a.common.namespace)?;
    let extras = Extras::new(&mut node, a)?;
    eprintln!(
        "sunlit node: domain {}, {} -> {}/{{detections,people,tracks/markers,follow/target,follow/state}}; calibration: {}",
        a.common.domain_id,
        depth_topic,
        a.common.namespace,
        match (&a.calib, &inbox) {
            (Some(p), _) => p.display().to_string(),
            (None, Some(i)) => i.describe(),
            (None, None) => String::new(),
        }
    );

    let tol_ns = (a.tolerance_ms * 1e6) as u64;
    let mut pending: BTreeMap<u64, Pending> = BTreeMap::new();
    let mut colors: VecDeque<CamMsg> = VecDeque::new();
    let mut stats = NodeStats {
        calibration: match (&a.calib, &inbox) {
            (Some(p), _) => p.display().to_string(),
            (None, Some(i)) => i.describe(),
            (None, None) => String::new(),
        },
        ..Default::default()
    };
    let mut times: Vec<f64> = Vec::new();
    let mut receive_ms: Vec<f64> = Vec::new();
    let (t0, cpu0) = (Instant::now(), cpu_seconds());
    let mut index = 0usize;
    let mut last_stats = Instant::now();
    loop {
        let mut got = false;
        if let Some(i) = inbox.as_mut() {
            i.poll(&mut stats.take_errors);
        }
        for (m, received) in depth_sub.take_received(&mut stats.take_errors) {
            got = true;
            if let Some(r) = received {
                receive_ms.push(r.saturating_sub(m.stamp()) as f64 / 1e6);
            }
            *stats.images_received.entry("depth".into()).or_default() += 1;
            let e = pending.entry(m.stamp()).or_default();
            e.first_seen.get_or_insert_with(Instant::now);
            e.depth = Some(m);
        }
        if let Some(s) = &ir_sub {
            for m in s.take(&mut stats.take_errors) {
                got = true;
                *stats.images_received.entry("ir".into()).or_default() += 1;
                let e = pending.entry(m.stamp()).or_default();
                e.first_seen.get_or_insert_with(Instant::now);
                e.ir = Some(m);
            }
        }
        if let Some(s) = &color_sub {
            for m in s.take(&mut stats.take_errors) {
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
            let depth_frame = d.header().frame_id.clone();
            let color_msg = colors
                .iter()
                .filter(|c| c.stamp().abs_diff(t) <= tol_ns)
                .min_by_key(|c| c.stamp().abs_diff(t));
            let decoded = (|| -> Result<Frame, sunlit_io::IoError> {
                Ok(Frame {
                    index,
                    timestamp_ns: t,
                    depth_mm: Some(d.depth().map_err(|e| e.at(&depth_topic))?),
                    ir: p
                        .ir
                        .as_ref()
                        .map(|m| m.ir().map_err(|e| e.at(&ir_topic)))
                        .transpose()?,
                    color: color_msg
                        .map(|m| m.color().map_err(|e| e.at(&color_topic)))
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
                .map(|c| c.header().frame_id.clone())
                .or_else(|| {
                    inbox
                        .as_ref()
                        .and_then(|i| i.last_color.as_ref())
                        .map(|c| c.header.frame_id.clone())
                })
                .unwrap_or_else(|| sunlit_io::bag::COLOR_FRAME.into());
            if pipeline.is_none() {
                let calib = inbox.as_mut().and_then(|i| {
                    let cf = colors.back().map(|c| c.header().frame_id.clone());
                    i.try_build(&frame, &depth_frame, cf.as_deref(), &mut stats)
                });
                match calib {
                    Some(c) => {
                        eprintln!("calibration from {}", stats.calibration);
                        pipeline = Some(build_pipeline(a, c)?);
                    }
                    None => {
                        stats.frames_without_calibration += 1;
                        continue;
                    }
                }
            }
            let Some(pl) = pipeline.as_mut() else {
                continue;
            };
            let start = Instant::now();
            match pl.process(&frame) {
                Ok(r) => {
                    out.publish(&r, &depth_frame, &color_frame)?;
                    if !extras.send(pl, &frame, &depth_frame, &color_frame)? {
                        stats.extras_skipped_busy += 1;
                    }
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
            for p in node.check_matching() {
                eprintln!("warning: {p}");
                *stats.qos_incompatible.entry(p.topic).or_default() += 1;
            }
            write_stats(a, &mut stats, &times, &receive_ms, t0, cpu0)?;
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
    receive_ms: &[f64],
    t0: Instant,
    cpu0: f64,
) -> anyhow::Result<()> {
    let Some(p) = &a.stats else { return Ok(()) };
    let sorted = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(|a, b| a.total_cmp(b));
        v
    };
    let t = sorted(times);
    s.mean_process_ms = t.iter().sum::<f64>() / t.len().max(1) as f64;
    s.median_process_ms = t.get(t.len() / 2).copied().unwrap_or(0.0);
    let r = sorted(receive_ms);
    s.median_receive_ms = r.get(r.len() / 2).copied().unwrap_or(0.0);
    s.p95_receive_ms = r.get(r.len() * 95 / 100).copied().unwrap_or(0.0);
    s.wall_s = t0.elapsed().as_secs_f64();
    s.cpu_percent = 100.0 * (cpu_seconds() - cpu0) / s.wall_s.max(1e-9);
    sunlit_io::image_io::write_atomic(p, serde_json::to_string_pretty(s)?.as_bytes())?;
    Ok(())
}

/// One image of the recording, ready to publish (stamped when published).
struct PlayEvent {
    offset_ns: u64,
    publisher: usize,
    frame: usize,
    raw: msg::Image,
    compressed: Option<msg::CompressedImage>,
}

fn play(a: &PlayArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        a.rate.is_finite() && a.rate > 0.0,
        "--rate must be positive"
    );
    let rec = Recording::open(&a.recording)?;
    let hint = super::convert::size_hint(&rec);
    let calib = match &a.calib {
        Some(p) => Some(load_calibration(p, hint)?),
        None => match rec
            .bag_calibration(hint)
            .unwrap_or_else(|| load_calibration(&a.recording, hint))
        {
            Ok(c) => Some(c),
            Err(e) => {
                eprintln!("warning: no CameraInfo or /tf_static published: {e}");
                None
            }
        },
    };
    let mut node = Ros2Node::on(
        "/",
        "sunlit_player",
        a.common.domain_id,
        &NetworkInterfaces::from_args(&a.common.interface),
    )?;
    let q = camera_publisher_qos();
    type Pubs<'a> = Vec<(
        Stream,
        &'a str,
        Publisher<msg::Image>,
        Option<Publisher<msg::CompressedImage>>,
    )>;
    let mut pubs: Pubs = Vec::new();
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
        let compressed = if a.compressed {
            Some(node.publisher(
                &format!("{t}/compressed"),
                "sensor_msgs",
                "CompressedImage",
                q.clone(),
            )?)
        } else {
            None
        };
        pubs.push((
            stream,
            frame,
            node.publisher(t, "sensor_msgs", "Image", q.clone())?,
            compressed,
        ));
    }
    anyhow::ensure!(!pubs.is_empty(), "--streams: nothing to publish");
    // the rig's calibration as a camera driver publishes it: CameraInfo of both cameras with every frame (latched
    // too, for late subscribers that ask for it) and the depth camera's pose in the colour camera on /tf_static
    let infos = match &calib {
        Some(c) => {
            let h = |f: &str| ros::Header {
                frame_id: f.into(),
                ..Default::default()
            };
            let tf = node.publisher::<msg::TfMessage>(
                "/tf_static",
                "tf2_msgs",
                "TFMessage",
                latched_qos(),
            )?;
            let tf_msg = ros::TfMessage {
                transforms: vec![ros::TransformStampedMsg {
                    header: ros::Header {
                        stamp: ros::Time::from_ns(now_ns()),
                        ..h(sunlit_io::bag::COLOR_FRAME)
                    },
                    child_frame_id: sunlit_io::bag::DEPTH_FRAME.into(),
                    translation: *c.color_from_depth.translation(),
                    rotation: sunlit_io::bag::quaternion(c.color_from_depth.rotation()),
                }],
            };
            tf.publish(msg::TfMessage::from_msg(&tf_msg))
                .map_err(|e| anyhow::anyhow!("publish /tf_static: {e:?}"))?;
            let mut v = Vec::new();
            for (t, cam, f) in [
                (
                    "/kinect2/sd/camera_info",
                    c.depth,
                    sunlit_io::bag::DEPTH_FRAME,
                ),
                (
                    "/kinect2/hd/camera_info",
                    c.color,
                    sunlit_io::bag::COLOR_FRAME,
                ),
            ] {
                let p: Publisher<msg::CameraInfo> =
                    node.publisher(t, "sensor_msgs", "CameraInfo", latched_qos())?;
                v.push((
                    p,
                    msg::CameraInfo::from_msg(&ros::camera_info_msg(&cam, h(f))),
                ));
            }
            Some((tf, v))
        }
        None => None,
    };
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
    let mut events: Vec<PlayEvent> = Vec::new();
    for (pi, (s, frame, _, cpub)) in pubs.iter().enumerate() {
        for (k, f) in rec.stream(*s).iter().enumerate() {
            let offset =
                ((f.timestamp_ns.saturating_sub(t_first)) as f64 / src_period * period) as u64;
            let h = ros::Header {
                stamp: ros::Time::default(),
                frame_id: (*frame).into(),
                seq: 0,
            };
            let img = rec.load_one(*s, &f.source)?;
            let m = match &img {
                StreamImage::Depth(d) => ros::image_from_u16(d, h.clone()),
                StreamImage::Ir(d) => ros::image_from_u16(d, h.clone()),
                StreamImage::Color(c) => ros::image_from_rgb(c, h.clone()),
            };
            // lossless PNG for every stream, so a compressed subscriber sees exactly the raw images
            let compressed = match cpub {
                Some(_) => {
                    use sunlit_io::image_io::PngImage;
                    let (format, data) = match &img {
                        StreamImage::Depth(d) => ("16UC1; png compressed", d.to_png()?),
                        StreamImage::Ir(d) => ("16UC1; png compressed", d.to_png()?),
                        StreamImage::Color(c) => ("rgb8; png compressed rgb8", c.to_png()?),
                    };
                    Some(msg::CompressedImage {
                        header: msg::Header {
                            stamp: msg::Time::default(),
                            frame_id: (*frame).into(),
                        },
                        format: format.into(),
                        data,
                    })
                }
                None => None,
            };
            events.push(PlayEvent {
                offset_ns: offset,
                publisher: pi,
                frame: k,
                raw: msg::Image::from_image_msg(m),
                compressed,
            });
        }
    }
    events.sort_by_key(|e| (e.offset_ns, e.publisher));
    // a subscriber of the first stream, raw or compressed
    let subscribers = || {
        let (_, _, p, c) = &pubs[0];
        p.get_subscription_count(node_ref(&node))
            + c.as_ref()
                .map_or(0, |c| c.get_subscription_count(node_ref(&node)))
    };
    let start_wait = Instant::now();
    while subscribers() == 0 && start_wait.elapsed().as_secs_f64() < a.wait_s {
        std::thread::sleep(Duration::from_millis(20));
    }
    eprintln!(
        "{} subscriber(s) after {:.1} s",
        subscribers(),
        start_wait.elapsed().as_secs_f64()
    );
    for p in node.check_matching() {
        eprintln!("warning: {p}");
    }
    let mut log = match &a.log {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?,
        )),
        None => None,
    };
    if let Some(l) = log.as_mut() {
        writeln!(l, "frame,stream,stamp_ns")?;
    }
    let cycle = events.last().map(|e| e.offset_ns).unwrap_or(0) + period as u64;
    let t0 = Instant::now();
    let mut published = 0usize;
    let mut tick = ((usize::MAX, 0u64), 0u64);
    for rep in 0..a.repeat {
        for ev in &events {
            let due = Duration::from_nanos(rep as u64 * cycle + ev.offset_ns);
            if let Some(w) = due.checked_sub(t0.elapsed()) {
                std::thread::sleep(w);
            }
            // like a live camera: stamped with the clock at capture (now); one stamp for all streams of a tick
            let key = (rep, ev.offset_ns);
            if tick.0 != key {
                let n = now_ns();
                tick = (key, n - n % 1000);
                if let Some((_, v)) = &infos {
                    for (p, info) in v {
                        let mut info = info.clone();
                        info.header.stamp = msg::Time::from_ns(tick.1);
                        p.publish(info).map_err(publish_err)?;
                    }
                }
            }
            let stamp = tick.1;
            let (s, _, p, cp) = &pubs[ev.publisher];
            let mut raw = ev.raw.clone();
            raw.header.stamp = msg::Time::from_ns(stamp);
            p.publish(raw).map_err(publish_err)?;
            if let (Some(cp), Some(c)) = (cp, &ev.compressed) {
                let mut c = c.clone();
                c.header.stamp = msg::Time::from_ns(stamp);
                cp.publish(c).map_err(publish_err)?;
            }
            published += 1;
            if let Some(l) = log.as_mut() {
                writeln!(l, "{},{},{}", ev.frame, s.dir_name(), stamp)?;
            }
        }
    }
    if let Some(mut l) = log {
        l.flush()?;
    }
    eprintln!("published {published} images");
    for p in node.check_matching() {
        eprintln!("warning: {p}");
    }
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
    /// Images and clouds: `[width, height]`, and the frame id.
    #[serde(skip_serializing_if = "Option::is_none")]
    size: Option<[u32; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    frame_id: Option<String>,
}

fn echo(a: &EchoArgs) -> anyhow::Result<()> {
    let mut node = Ros2Node::on(
        "/",
        "sunlit_echo",
        a.common.domain_id,
        &NetworkInterfaces::from_args(&a.common.interface),
    )?;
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
        q.clone(),
    )?;
    let reg_topic = topic(ns, "registered/image_depth");
    let cloud_topic = topic(ns, "cloud");
    let registered =
        node.subscription::<msg::Image>(&reg_topic, "sensor_msgs", "Image", q.clone())?;
    let cloud =
        node.subscription::<msg::PointCloud2>(&cloud_topic, "sensor_msgs", "PointCloud2", q)?;
    let mut out: Box<dyn Write> = match &a.out {
        Some(p) => {
            Box::new(std::fs::File::create(p).with_context(|| format!("creating {}", p.display()))?)
        }
        None => Box::new(std::io::stdout()),
    };
    let t0 = Instant::now();
    let mut last_check = t0;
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
                size: None,
                frame_id: None,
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
                size: None,
                frame_id: None,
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
                size: None,
                frame_id: None,
            };
            writeln!(out, "{}", serde_json::to_string(&line)?)?;
        }
        let sized = |topic, h: &msg::Header, size| EchoLine {
            topic,
            stamp_ns: h.stamp.to_ns(),
            recv_ns: now_ns(),
            boxes: None,
            points: None,
            state: None,
            size: Some(size),
            frame_id: Some(h.frame_id.clone()),
        };
        for m in take_all(&registered, &mut errors) {
            got = true;
            let line = sized(&reg_topic, &m.header, [m.width, m.height]);
            writeln!(out, "{}", serde_json::to_string(&line)?)?;
        }
        for m in take_all(&cloud, &mut errors) {
            got = true;
            let line = sized(&cloud_topic, &m.header, [m.width, m.height]);
            writeln!(out, "{}", serde_json::to_string(&line)?)?;
        }
        if last_check.elapsed() > Duration::from_secs(1) {
            for p in node.check_matching() {
                eprintln!("warning: {p}");
            }
            last_check = Instant::now();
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compressed_topics_and_their_camera_info() {
        assert!(is_compressed_topic("/kinect2/hd/image_color/compressed"));
        assert!(is_compressed_topic(
            "/camera/depth/image_raw/compressedDepth"
        ));
        assert!(!is_compressed_topic("/kinect2/sd/image_depth"));
        assert_eq!(
            with_compressed("/kinect2/sd/image_ir", true),
            "/kinect2/sd/image_ir/compressed"
        );
        assert_eq!(
            with_compressed("/a/image/compressed", true),
            "/a/image/compressed"
        );
        assert_eq!(with_compressed("/a/image", false), "/a/image");
        assert_eq!(
            ros_info_topic("/kinect2/hd/image_color/compressed"),
            "/kinect2/hd/camera_info"
        );
        assert_eq!(
            ros_info_topic("/camera/depth/image_raw/compressedDepth"),
            "/camera/depth/camera_info"
        );
    }
}
