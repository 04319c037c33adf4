//! `sunlit node echo`: Sunlit's outputs as JSON lines (for tests and tools), waiting on the subscriptions rather
//! than polling them.

use super::{now_ns, topic, Common};
use anyhow::Context as _;
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use sunlit_io::ros2::msg;
use sunlit_io::ros2::{output_qos, take_all};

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

pub fn echo(a: &EchoArgs) -> anyhow::Result<()> {
    let mut node = a.common.node("/", "sunlit_echo")?;
    let mut waiter = sunlit_io::ros2::Waiter::new()?;
    let ns = &a.common.namespace;
    let q = output_qos();
    let mut det = node.subscription::<msg::Detection2DArray>(
        &topic(ns, "detections"),
        "vision_msgs",
        "Detection2DArray",
        q.clone(),
    )?;
    let mut people = node.subscription::<msg::PoseArray>(
        &topic(ns, "people"),
        "geometry_msgs",
        "PoseArray",
        q.clone(),
    )?;
    let mut state = node.subscription::<msg::StringMsg>(
        &topic(ns, "follow/state"),
        "std_msgs",
        "String",
        q.clone(),
    )?;
    let mut markers = node.subscription::<msg::MarkerArray>(
        &topic(ns, "tracks/markers"),
        "visualization_msgs",
        "MarkerArray",
        q.clone(),
    )?;
    let reg_topic = topic(ns, "registered/image_depth");
    let cloud_topic = topic(ns, "cloud");
    let mut registered =
        node.subscription::<msg::Image>(&reg_topic, "sensor_msgs", "Image", q.clone())?;
    let mut cloud =
        node.subscription::<msg::PointCloud2>(&cloud_topic, "sensor_msgs", "PointCloud2", q)?;
    waiter.add(&mut det)?;
    waiter.add(&mut people)?;
    waiter.add(&mut state)?;
    waiter.add(&mut markers)?;
    waiter.add(&mut registered)?;
    waiter.add(&mut cloud)?;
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
            super::warn_matching(&mut node);
            last_check = Instant::now();
        }
        if got {
            out.flush()?;
        } else {
            if a.duration_s.is_some_and(|d| t0.elapsed().as_secs_f64() > d) {
                return Ok(());
            }
            // markers are subscribed (so the node sees a reader) but not printed
            take_all(&markers, &mut errors);
            waiter.wait(Duration::from_millis(100))?;
        }
    }
}
