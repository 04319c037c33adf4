//! `sunlit node` against the DDS stacks ROS 2 ships (feature `ros2`): Fast DDS (ROS 2's default middleware) and
//! Cyclone DDS, each through a test peer built by `scripts/setup-dds-peers.sh` from `tests/dds_peers/` (message
//! types from ROS 2's IDL through the stack's own IDL compiler, ROS 2's DDS names `rt/...` and
//! `pkg::msg::dds_::Name_`).
//!
//! - A peer is a Kinect v2 camera (512x424 `16UC1` depth + IR, `CameraInfo` with every frame, `/tf_static`) at
//!   30 Hz, best effort (`sensor_data`) and reliable, while `sunlit node run` (calibration from that `camera_info`)
//!   processes it; the same peer subscribes to every output and each field is checked against `sunlit run` offline
//!   on the same frames. RustDDS-to-RustDDS (`node play` → `node run` → `node echo`) runs beside it.
//! - `sunlit node play` into the peer: every image, `CameraInfo` and transform checked field by field.
//! - A `--reliable` node and a best-effort camera: the incompatible match is reported by topic and policy.
//!
//! Everything stays on loopback: Sunlit runs with `--interface lo`, the peers bind 127.0.0.1 with unicast discovery
//! and no shared memory; CI runs this file inside `scripts/netns-lo.sh` (a namespace with only `lo`). Without the
//! peers the tests skip with a note (CI sets `SUNLIT_REQUIRE_DDS_PEERS=1`). Latency and loss are printed, not
//! asserted (timings go in README); correctness of every message that arrived is asserted.
#![cfg(feature = "ros2")]

mod common;

use common::{generate, sunlit};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;
use sunlit_io::recording::{Recording, Stream, StreamImage};
use sunlit_testdata::TempDir;

const HZ: &str = "30";

fn peers() -> Option<PathBuf> {
    let dir = std::env::var_os("SUNLIT_DDS_PEERS")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/dds-peers"));
    let ok = ["peer_fastdds", "peer_cyclone"]
        .iter()
        .all(|p| dir.join(p).is_file());
    if ok {
        return Some(dir);
    }
    assert!(
        std::env::var("SUNLIT_REQUIRE_DDS_PEERS").is_err(),
        "DDS peers missing in {} (bash scripts/setup-dds-peers.sh)",
        dir.display()
    );
    eprintln!(
        "note: DDS interop skipped: no peers in {} (bash scripts/setup-dds-peers.sh)",
        dir.display()
    );
    None
}

/// Sunlit is told `--interface lo` everywhere; in CI the whole test also runs in a namespace with only `lo`.
fn check_loopback() {
    // /proc/self/net/dev lists this process's network namespace; /sys/class/net shows the namespace sysfs was
    // mounted in, which `unshare --net` does not remount.
    let ifaces: Vec<String> = std::fs::read_to_string("/proc/self/net/dev")
        .map(|t| {
            t.lines()
                .skip(2)
                .filter_map(|l| l.split_once(':').map(|(name, _)| name.trim().to_owned()))
                .collect()
        })
        .unwrap_or_default();
    let only_lo = !ifaces.is_empty() && ifaces.iter().all(|i| i == "lo");
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        assert!(
            only_lo,
            "CI runs the DDS tests in a loopback-only namespace (bash scripts/netns-lo.sh ...); interfaces here: {ifaces:?}"
        );
    }
}

fn spawn(prog: &Path, args: &[&str], log: &Path) -> Child {
    Command::new(prog)
        .args(args)
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(log).unwrap())
        .spawn()
        .unwrap_or_else(|e| panic!("start {}: {e}", prog.display()))
}

fn sunlit_bin() -> &'static Path {
    Path::new(env!("CARGO_BIN_EXE_sunlit"))
}

fn stop(mut c: Child) {
    let _ = c.kill();
    let _ = c.wait();
}

fn wait_ok(mut c: Child, log: &Path) {
    let st = c.wait().unwrap();
    assert!(
        st.success(),
        "{}: {}",
        log.display(),
        std::fs::read_to_string(log).unwrap_or_default()
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn lines(p: &Path) -> Vec<Value> {
    std::fs::read_to_string(p)
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{}: {e}: {l}", p.display())))
        .collect()
}

fn fnv1a64(b: &[u8]) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    for &x in b {
        h ^= x as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("{h:016x}")
}

fn pct(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut v = v.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn stamp_ns(h: &Value) -> u64 {
    h["stamp"]["sec"].as_u64().unwrap() * 1_000_000_000 + h["stamp"]["nanosec"].as_u64().unwrap()
}

fn close(a: &Value, b: f64, what: &str) {
    let a = a
        .as_f64()
        .unwrap_or_else(|| panic!("{what}: not a number: {a}"));
    assert!(
        (a - b).abs() <= 1e-9 * b.abs().max(1.0),
        "{what}: {a} vs {b}"
    );
}

/// The demo recording at 30 Hz, what `sunlit run` finds on it offline, and the camera feed the peers publish.
struct Fixture {
    _tmp: TempDir,
    dir: PathBuf,
    rec: PathBuf,
    /// Offline `FrameResult`s by 0-based frame.
    offline: Vec<Value>,
    feed: PathBuf,
    calib: sunlit_camera::RgbdCalibration,
    /// Depth and IR of each frame as the wire carries them (little-endian u16), and their PNG files.
    depth: Vec<Vec<u8>>,
    ir: Vec<Vec<u8>>,
    pngs: Vec<(PathBuf, PathBuf)>,
}

/// `sunlit run REC --modality ir` into `out`: its `FrameResult`s.
fn run_offline(rec: &Path, out: &Path) -> Vec<Value> {
    let o = sunlit(&[
        "run",
        s(rec),
        "--modality",
        "ir",
        "--out",
        s(out),
        "--quiet",
        "--draw-every",
        "0",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    lines(&out.join("detections.jsonl"))
}

fn fixture(tag: &str) -> Fixture {
    let tmp = TempDir::new(tag);
    let dir = tmp.path().to_path_buf();
    let rec = generate(&dir, HZ);
    let offline = run_offline(&rec, &dir.join("offline"));
    let recording = Recording::open(&rec).unwrap();
    let le = |img: StreamImage| -> Vec<u8> {
        match img {
            StreamImage::Depth(d) => d.as_slice().iter().flat_map(|v| v.to_le_bytes()).collect(),
            StreamImage::Ir(d) => d.as_slice().iter().flat_map(|v| v.to_le_bytes()).collect(),
            StreamImage::Color(_) => unreachable!(),
        }
    };
    let (ds, is) = (
        recording.stream(Stream::Depth),
        recording.stream(Stream::Ir),
    );
    assert_eq!(ds.len(), is.len());
    assert_eq!(ds.len(), offline.len());
    let depth: Vec<Vec<u8>> = ds
        .iter()
        .map(|f| le(recording.load_one(Stream::Depth, &f.source).unwrap()))
        .collect();
    let ir: Vec<Vec<u8>> = is
        .iter()
        .map(|f| le(recording.load_one(Stream::Ir, &f.source).unwrap()))
        .collect();
    let calib = sunlit_io::calib::load_calibration(
        &rec.join("calibration.toml"),
        sunlit_io::calib::SizeHint::default(),
    )
    .unwrap();
    let feed = dir.join("feed");
    std::fs::create_dir_all(&feed).unwrap();
    let info = sunlit_io::ros::camera_info_msg(&calib.depth, Default::default());
    let cinfo = sunlit_io::ros::camera_info_msg(&calib.color, Default::default());
    let j = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:e}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let t = calib.color_from_depth.translation();
    let q = sunlit_io::bag::quaternion(calib.color_from_depth.rotation());
    std::fs::write(
        feed.join("feed.txt"),
        format!(
            "size {} {}\ndepth_frame {}\ncolor_frame {}\ndistortion_model {}\nd {} {}\nk {}\nr {}\np {}\n\
             color_size {} {}\ncolor_distortion_model {}\ncolor_d {} {}\ncolor_k {}\ncolor_r {}\ncolor_p {}\n\
             translation {}\nrotation {}\nframes {}\n",
            info.width,
            info.height,
            sunlit_io::bag::DEPTH_FRAME,
            sunlit_io::bag::COLOR_FRAME,
            info.distortion_model,
            info.d.len(),
            j(&info.d),
            j(&info.k),
            j(&info.r),
            j(&info.p),
            cinfo.width,
            cinfo.height,
            cinfo.distortion_model,
            cinfo.d.len(),
            j(&cinfo.d),
            j(&cinfo.k),
            j(&cinfo.r),
            j(&cinfo.p),
            j(t),
            j(&q),
            depth.len()
        ),
    )
    .unwrap();
    for (i, (d, r)) in depth.iter().zip(&ir).enumerate() {
        std::fs::write(feed.join(format!("depth_{i:04}.raw")), d).unwrap();
        std::fs::write(feed.join(format!("ir_{i:04}.raw")), r).unwrap();
    }
    let sorted = |s: &str| {
        let mut v: Vec<(u64, PathBuf)> = std::fs::read_dir(rec.join(s))
            .unwrap()
            .map(|e| e.unwrap().path())
            .map(|p| (p.file_stem().unwrap().to_str().unwrap().parse().unwrap(), p))
            .collect();
        v.sort();
        v.into_iter().map(|(_, p)| p).collect::<Vec<_>>()
    };
    let pngs = sorted("depth").into_iter().zip(sorted("ir")).collect();
    Fixture {
        _tmp: tmp,
        dir,
        rec,
        offline,
        feed,
        calib,
        depth,
        ir,
        pngs,
    }
}

/// `sunlit run` offline on exactly the frames the node processed, stamped as the node saw them (a recording of
/// those frames named by the camera's stamps): its results by stamp. The tracker, torso points and follow target
/// then see what the node saw, so every output must match, dropped frames or not.
fn offline_on(fx: &Fixture, frames: &[(u64, usize)], dir: &Path) -> BTreeMap<u64, Value> {
    let rec = dir.join("replay");
    for s in ["depth", "ir"] {
        std::fs::create_dir_all(rec.join(s)).unwrap();
    }
    for (stamp, f) in frames {
        let (d, i) = &fx.pngs[*f];
        std::fs::copy(d, rec.join("depth").join(format!("{stamp}.png"))).unwrap();
        std::fs::copy(i, rec.join("ir").join(format!("{stamp}.png"))).unwrap();
    }
    std::fs::copy(
        fx.rec.join("calibration.toml"),
        rec.join("calibration.toml"),
    )
    .unwrap();
    run_offline(&rec, &dir.join("replay-out"))
        .into_iter()
        .map(|v| (v["timestamp_ns"].as_u64().unwrap(), v))
        .collect()
}

/// `frame,stamp_ns` lines → stamp to 0-based frame.
fn frame_log(p: &Path, stream_col: bool) -> BTreeMap<u64, usize> {
    let mut m = BTreeMap::new();
    for l in std::fs::read_to_string(p).unwrap().lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        if stream_col && f[1] != "depth" {
            continue;
        }
        m.insert(
            f[if stream_col { 2 } else { 1 }].parse().unwrap(),
            f[0].parse().unwrap(),
        );
    }
    m
}

fn domain(k: u32) -> String {
    (20 + (std::process::id() % 40) * 5 + k).to_string()
}

/// One camera → node → listener run and its figures.
struct Row {
    name: String,
    published: usize,
    received_by_node: u64,
    processed: u64,
    dropped_behind: u64,
    outputs_received: usize,
    latency_ms: Vec<f64>,
    /// Camera stamp → received by the node's DDS reader (median, p95), from its stats.
    receive_ms: (f64, f64),
    full_check: bool,
}

impl Row {
    fn print(&self) {
        eprintln!(
            "{:<28} published {:>3}, node received {:>3} (stamp -> node's reader median {:.1} ms p95 {:.1} ms), \
             processed {:>3} (dropped behind {}), detections received {:>3} ({} lost after the node); \
             stamp -> detections received median {:.1} ms p95 {:.1} ms; {}",
            self.name,
            self.published,
            self.received_by_node,
            self.receive_ms.0,
            self.receive_ms.1,
            self.processed,
            self.dropped_behind,
            self.outputs_received,
            self.processed as i64 - self.outputs_received as i64,
            pct(&self.latency_ms, 0.5),
            pct(&self.latency_ms, 0.95),
            if self.full_check {
                "every output field checked against the offline run on the frames processed"
            } else {
                "latency only (node echo decodes boxes)"
            }
        );
    }
}

/// Checks one detections message (peer dump) against the offline result of its frame; `tracking` also checks
/// what depends on the history of frames (track ids, torso points).
fn check_detections(m: &Value, want: &Value, stamp: u64, tracking: bool) {
    let ctx = format!("frame {}", want["frame"]);
    assert_eq!(m["header"]["frame_id"], "kinect2_ir_optical_frame", "{ctx}");
    assert_eq!(stamp_ns(&m["header"]), stamp, "{ctx}");
    let kept: Vec<&Value> = want["detections"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|d| d["kept"] == true)
        .collect();
    let got = m["detections"].as_array().unwrap();
    assert_eq!(got.len(), kept.len(), "{ctx}: {m} vs offline {kept:?}");
    let tracked: BTreeMap<u64, &Value> = want["tracks"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|t| !t["camera_m"].is_null())
        .map(|t| (t["id"].as_u64().unwrap(), &t["camera_m"]))
        .collect();
    for (g, w) in got.iter().zip(kept) {
        let b: Vec<f64> = (0..4).map(|i| w["box"][i].as_f64().unwrap()).collect();
        assert_eq!(g["header"], m["header"], "{ctx}");
        let r = g["results"].as_array().unwrap();
        assert_eq!(r.len(), 1, "{ctx}");
        assert_eq!(r[0]["hypothesis"]["class_id"], "person", "{ctx}");
        close(
            &r[0]["hypothesis"]["score"],
            w["score"].as_f64().unwrap(),
            &ctx,
        );
        let pose = &r[0]["pose"]["pose"];
        assert!(
            r[0]["pose"]["covariance"]
                .as_array()
                .unwrap()
                .iter()
                .all(|c| c == 0.0),
            "{ctx}"
        );
        for (axis, v) in [("x", 0.0), ("y", 0.0), ("z", 0.0), ("w", 1.0)] {
            close(&pose["orientation"][axis], v, &ctx);
        }
        let bb = &g["bbox"];
        close(&bb["center"]["position"]["x"], b[0] + b[2] / 2.0, &ctx);
        close(&bb["center"]["position"]["y"], b[1] + b[3] / 2.0, &ctx);
        close(&bb["center"]["theta"], 0.0, &ctx);
        close(&bb["size_x"], b[2], &ctx);
        close(&bb["size_y"], b[3], &ctx);
        if tracking {
            let id = w["track_id"].as_u64();
            assert_eq!(
                g["id"],
                id.map(|i| i.to_string()).unwrap_or_default(),
                "{ctx}"
            );
            let p = id.and_then(|i| tracked.get(&i));
            for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                let want = p.map(|p| p[k].as_f64().unwrap()).unwrap_or(0.0);
                close(&pose["position"][axis], want, &ctx);
            }
        }
    }
}

/// people, markers, follow target and state of one frame against the offline result.
fn check_tracking(by_topic: &BTreeMap<&str, &Value>, want: &Value, stamp: u64) {
    let ctx = format!("frame {}", want["frame"]);
    let tracked: Vec<(u64, Vec<f64>)> = {
        let mut v: Vec<(u64, Vec<f64>)> = want["tracks"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|t| !t["camera_m"].is_null())
            .map(|t| {
                (
                    t["id"].as_u64().unwrap(),
                    (0..3).map(|i| t["camera_m"][i].as_f64().unwrap()).collect(),
                )
            })
            .collect();
        v.sort_by_key(|(id, _)| *id);
        v
    };
    let people = by_topic["/sunlit/people"];
    assert_eq!(people["header"]["frame_id"], "kinect2_ir_optical_frame");
    assert_eq!(stamp_ns(&people["header"]), stamp, "{ctx}");
    let poses = people["poses"].as_array().unwrap();
    assert_eq!(poses.len(), tracked.len(), "{ctx}: {people}");
    for (p, (_, c)) in poses.iter().zip(&tracked) {
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            close(&p["position"][axis], c[k], &ctx);
        }
        close(&p["orientation"]["w"], 1.0, &ctx);
    }
    let markers = by_topic["/sunlit/tracks/markers"]["markers"]
        .as_array()
        .unwrap();
    assert_eq!(markers.len(), 1 + 2 * tracked.len(), "{ctx}");
    assert_eq!(markers[0]["action"], 3, "{ctx}: DELETEALL first");
    let target = want["follow"]["track_id"].as_u64();
    for (k, (id, c)) in tracked.iter().enumerate() {
        let (cyl, text) = (&markers[1 + 2 * k], &markers[2 + 2 * k]);
        for m in [cyl, text] {
            assert_eq!(m["id"], *id, "{ctx}");
            assert_eq!(m["action"], 0, "{ctx}");
            assert_eq!(stamp_ns(&m["header"]), stamp, "{ctx}");
            assert_eq!(m["header"]["frame_id"], "kinect2_ir_optical_frame");
            assert_eq!(m["frame_locked"], false);
            assert_eq!(m["points"], serde_json::json!([]));
            assert_eq!(m["texture"]["data"]["len"], 0);
            assert_eq!(m["mesh_file"]["data"]["len"], 0);
            let is_target = target == Some(*id);
            close(&m["color"]["g"], 1.0, &ctx);
            close(&m["color"]["r"], if is_target { 0.0 } else { 1.0 }, &ctx);
        }
        assert_eq!(cyl["ns"], "sunlit_tracks");
        assert_eq!(cyl["type"], 3, "{ctx}: CYLINDER");
        close(&cyl["scale"]["z"], 1.7, &ctx);
        assert_eq!(text["ns"], "sunlit_track_ids");
        assert_eq!(text["type"], 9, "{ctx}: TEXT_VIEW_FACING");
        assert_eq!(text["text"], format!("#{id}"));
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            close(&cyl["pose"]["position"][axis], c[k], &ctx);
            let dy = if k == 1 { -1.0 } else { 0.0 };
            close(&text["pose"]["position"][axis], c[k] + dy, &ctx);
        }
    }
    let follow = &want["follow"];
    let state: Value =
        serde_json::from_str(by_topic["/sunlit/follow/state"]["data"].as_str().unwrap()).unwrap();
    assert_eq!(state["stamp_ns"], stamp, "{ctx}");
    assert_eq!(state["status"], follow["status"], "{ctx}");
    assert_eq!(state["track_id"], follow["track_id"], "{ctx}");
    assert_eq!(state["people_in_view"], follow["people_in_view"], "{ctx}");
    match follow["position_m"].as_array() {
        Some(p) => {
            let t = by_topic
                .get("/sunlit/follow/target")
                .unwrap_or_else(|| panic!("{ctx}: no follow/target"));
            assert_eq!(t["header"]["frame_id"], "sunlit_ground");
            assert_eq!(stamp_ns(&t["header"]), stamp, "{ctx}");
            close(&t["point"]["x"], p[1].as_f64().unwrap(), &ctx);
            close(&t["point"]["y"], -p[0].as_f64().unwrap(), &ctx);
            close(&t["point"]["z"], 0.0, &ctx);
        }
        None => assert!(!by_topic.contains_key("/sunlit/follow/target"), "{ctx}"),
    }
}

/// A DDS camera (`peer camera`) feeding `sunlit node run`; the same peer listens to the outputs.
fn camera_into_node(fx: &Fixture, peer: &Path, reliability: &str, d: &str, name: &str) -> Row {
    let tag = format!("{name}-{reliability}");
    let dir = fx.dir.join(&tag);
    std::fs::create_dir_all(&dir).unwrap();
    let stats = dir.join("stats.json");
    // reliable runs also publish the registered depth (the calibration then needs the colour camera_info and the
    // transform on /tf_static, written once, transient local, before the node's reader matched) and the cloud
    let registered = reliability == "reliable";
    let mut args = vec![
        "node",
        "run",
        "--domain-id",
        d,
        "--interface",
        "lo",
        "--modality",
        "ir",
        "--stats",
        s(&stats),
    ];
    if registered {
        args.extend([
            "--publish-registered-depth",
            "--publish-cloud",
            "--cloud-stride",
            "4",
        ]);
    }
    let node = spawn(sunlit_bin(), &args, &dir.join("node.err"));
    let (out, log, perr) = (
        dir.join("peer.jsonl"),
        dir.join("peer.csv"),
        dir.join("peer.err"),
    );
    let p = spawn(
        peer,
        &[
            "camera",
            "--domain",
            d,
            "--feed",
            s(&fx.feed),
            "--rate",
            HZ,
            "--reliability",
            reliability,
            "--out",
            s(&out),
            "--log",
            s(&log),
            "--wait",
            "20",
            "--linger",
            "3",
        ],
        &perr,
    );
    wait_ok(p, &perr);
    std::thread::sleep(Duration::from_millis(1200)); // a last stats write
    stop(node);
    let st: Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let frames = frame_log(&log, false);
    assert_eq!(frames.len(), fx.offline.len());
    assert_eq!(st["decode_errors"], 0, "{st}");
    assert_eq!(st["camera_info_rejected"], 0, "{st}");
    assert_eq!(st["qos_incompatible"], serde_json::json!({}), "{st}");
    let cal = st["calibration"].as_str().unwrap();
    assert!(cal.contains("/kinect2/sd/camera_info"), "{st}");
    if registered {
        assert!(cal.contains("/kinect2/hd/camera_info + /tf_static"), "{st}");
    }
    let processed = st["frames_processed"].as_u64().unwrap();
    let msgs = lines(&out);
    let mut by_stamp: BTreeMap<u64, BTreeMap<&str, &Value>> = BTreeMap::new();
    let mut latency = Vec::new();
    for l in &msgs {
        let topic = l["topic"].as_str().unwrap();
        let stamp = match topic {
            "/sunlit/tracks/markers" => l["msg"]["markers"][0]["header"].clone(),
            "/sunlit/follow/state" => {
                let v: Value = serde_json::from_str(l["msg"]["data"].as_str().unwrap()).unwrap();
                serde_json::json!({"stamp": {"sec": v["stamp_ns"].as_u64().unwrap() / 1_000_000_000,
                                             "nanosec": v["stamp_ns"].as_u64().unwrap() % 1_000_000_000}})
            }
            _ => l["msg"]["header"].clone(),
        };
        let stamp = stamp_ns(&stamp);
        if topic == "/sunlit/detections" {
            latency.push((l["recv_ns"].as_u64().unwrap() - stamp) as f64 / 1e6);
        }
        let prev = by_stamp.entry(stamp).or_default().insert(topic, &l["msg"]);
        assert!(prev.is_none(), "{topic} twice for stamp {stamp}");
    }
    let seen: Vec<(u64, usize)> = by_stamp
        .keys()
        .map(|stamp| {
            let f = *frames.get(stamp).unwrap_or_else(|| {
                panic!("{tag}: an output stamped {stamp}, not a published frame")
            });
            (*stamp, f)
        })
        .collect();
    let replay = offline_on(fx, &seen, &dir);
    let mut det_received = 0;
    let (mut registered_seen, mut clouds_seen) = (0, 0);
    for (stamp, frame) in &seen {
        let by_topic = &by_stamp[stamp];
        let det = by_topic
            .get("/sunlit/detections")
            .unwrap_or_else(|| panic!("{tag}: frame {frame}: outputs without detections"));
        det_received += 1;
        // the boxes are those of the offline run on the whole recording (per frame: the images arrived intact) ...
        check_detections(det, &fx.offline[*frame], *stamp, false);
        for t in [
            "/sunlit/people",
            "/sunlit/tracks/markers",
            "/sunlit/follow/state",
        ] {
            assert!(by_topic.contains_key(t), "{tag}: frame {frame}: no {t}");
        }
        // ... and every field of every output is the offline run's on the frames the node processed
        let want = &replay[stamp];
        check_detections(det, want, *stamp, true);
        check_tracking(by_topic, want, *stamp);
        if let Some(r) = by_topic.get("/sunlit/registered/image_depth") {
            registered_seen += 1;
            let (w, h) = (
                fx.calib.color.width() as u64,
                fx.calib.color.height() as u64,
            );
            assert_eq!(r["header"]["frame_id"], "kinect2_rgb_optical_frame");
            assert_eq!(
                (r["width"].as_u64(), r["height"].as_u64()),
                (Some(w), Some(h))
            );
            assert_eq!(r["encoding"], "16UC1");
            assert_eq!(r["step"], w * 2);
            assert_eq!(r["data"]["len"], w * h * 2);
            let i = by_topic["/sunlit/registered/camera_info"];
            assert_eq!(i["header"]["frame_id"], "kinect2_rgb_optical_frame");
            assert_eq!(
                (i["width"].as_u64(), i["height"].as_u64()),
                (Some(w), Some(h))
            );
            let k = &fx.calib.color.intrinsics;
            for (idx, v) in [(0, k.fx), (2, k.cx), (4, k.fy), (5, k.cy)] {
                close(&i["k"][idx], v, "registered/camera_info.k");
            }
        }
        if let Some(c) = by_topic.get("/sunlit/cloud") {
            clouds_seen += 1;
            assert_eq!(c["header"]["frame_id"], "kinect2_ir_optical_frame");
            let n = c["width"].as_u64().unwrap();
            assert!(n > 1000, "{tag}: a cloud of {n} points");
            assert_eq!(c["height"], 1);
            assert_eq!(c["point_step"], 16);
            assert_eq!(c["row_step"], 16 * n);
            assert_eq!(c["data"]["len"], 16 * n);
            assert_eq!(
                (c["is_bigendian"].clone(), c["is_dense"].clone()),
                (false.into(), true.into())
            );
            let fields: Vec<(String, u64, u64, u64)> = c["fields"]
                .as_array()
                .unwrap()
                .iter()
                .map(|f| {
                    let u = |k: &str| f[k].as_u64().unwrap();
                    (
                        f["name"].as_str().unwrap().to_string(),
                        u("offset"),
                        u("datatype"),
                        u("count"),
                    )
                })
                .collect();
            // x y z rgb, FLOAT32 (7) each, as PCL and rviz read them
            let want: Vec<(String, u64, u64, u64)> = ["x", "y", "z", "rgb"]
                .iter()
                .enumerate()
                .map(|(i, n)| (n.to_string(), 4 * i as u64, 7, 1))
                .collect();
            assert_eq!(fields, want, "{tag}");
        }
    }
    let skipped = st["extras_skipped_busy"].as_u64().unwrap_or(0);
    if registered {
        assert!(
            registered_seen > 0 && registered_seen as u64 + skipped >= processed,
            "{tag}: {registered_seen} registered depth images, {processed} processed, {skipped} skipped busy"
        );
        assert!(
            clouds_seen > 0 && clouds_seen as u64 + skipped >= processed,
            "{tag}: {clouds_seen} clouds, {processed} processed, {skipped} skipped busy"
        );
    }
    // reliable outputs: every processed frame's outputs arrived (the stats may lag the last frame by one write)
    assert!(
        det_received as u64 >= processed,
        "{tag}: {det_received} detections received, {processed} frames processed"
    );
    assert!(det_received > 0, "{tag}: nothing arrived: {st}");
    Row {
        name: tag,
        published: frames.len(),
        received_by_node: st["images_received"]["depth"].as_u64().unwrap_or(0),
        processed,
        dropped_behind: st["frames_dropped_behind"].as_u64().unwrap(),
        outputs_received: det_received,
        latency_ms: latency,
        receive_ms: receive_ms(&st),
        full_check: true,
    }
}

fn receive_ms(st: &Value) -> (f64, f64) {
    let (m, p) = (
        st["median_receive_ms"].as_f64().unwrap(),
        st["p95_receive_ms"].as_f64().unwrap(),
    );
    // one clock on one machine: a sample is received after it was stamped, and within a second here
    assert!(m > 0.0 && p >= m && p < 1000.0, "{st}");
    (m, p)
}

/// RustDDS to RustDDS on the same frames: `node play` → `node run` → `node echo`.
fn rustdds_baseline(fx: &Fixture, d: &str) -> Row {
    let dir = fx.dir.join("rustdds");
    std::fs::create_dir_all(&dir).unwrap();
    let (stats, echo_out, play_log) = (
        dir.join("stats.json"),
        dir.join("echo.jsonl"),
        dir.join("play.csv"),
    );
    let common = ["--domain-id", d, "--interface", "lo"];
    let echo = spawn(
        sunlit_bin(),
        &[&["node", "echo", "--out", s(&echo_out)], &common[..]].concat(),
        &dir.join("echo.err"),
    );
    let node = spawn(
        sunlit_bin(),
        &[
            &["node", "run", "--modality", "ir", "--stats", s(&stats)],
            &common[..],
        ]
        .concat(),
        &dir.join("node.err"),
    );
    std::thread::sleep(Duration::from_secs(2));
    let perr = dir.join("play.err");
    let play = spawn(
        sunlit_bin(),
        &[
            &[
                "node",
                "play",
                s(&fx.rec),
                "--rate",
                HZ,
                "--log",
                s(&play_log),
                "--wait-s",
                "20",
            ],
            &common[..],
        ]
        .concat(),
        &perr,
    );
    wait_ok(play, &perr);
    std::thread::sleep(Duration::from_secs(3));
    stop(node);
    stop(echo);
    let st: Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let frames = frame_log(&play_log, true);
    let mut latency = Vec::new();
    for l in lines(&echo_out) {
        if l["topic"] == "/sunlit/detections" {
            let stamp = l["stamp_ns"].as_u64().unwrap();
            assert!(frames.contains_key(&stamp));
            latency.push((l["recv_ns"].as_u64().unwrap() - stamp) as f64 / 1e6);
        }
    }
    Row {
        name: "rustdds (node play)".into(),
        published: frames.len(),
        received_by_node: st["images_received"]["depth"].as_u64().unwrap_or(0),
        processed: st["frames_processed"].as_u64().unwrap(),
        dropped_behind: st["frames_dropped_behind"].as_u64().unwrap(),
        outputs_received: latency.len(),
        latency_ms: latency,
        receive_ms: receive_ms(&st),
        full_check: false,
    }
}

/// One fixture for the three parts (the offline run is the expensive step).
#[test]
fn sunlit_node_with_fast_dds_and_cyclone_dds() {
    let Some(peers) = peers() else { return };
    check_loopback();
    let fx = fixture("dds-interop");
    cameras_feed_the_node(&fx, &peers);
    the_node_plays_into_the_peers(&fx, &peers);
    a_reliable_node_names_the_best_effort_camera(&fx, &peers);
}

/// A Fast DDS and a Cyclone DDS camera, best effort and reliable, feed `sunlit node run`; RustDDS beside them.
fn cameras_feed_the_node(fx: &Fixture, peers: &Path) {
    let mut rows = Vec::new();
    let mut k = 0;
    for (name, bin) in [("fastdds", "peer_fastdds"), ("cyclone", "peer_cyclone")] {
        for rel in ["best_effort", "reliable"] {
            rows.push(camera_into_node(
                fx,
                &peers.join(bin),
                rel,
                &domain(k),
                name,
            ));
            k += 1;
        }
    }
    rows.push(rustdds_baseline(fx, &domain(k)));
    eprintln!(
        "camera at {HZ} Hz, Kinect v2 512x424 depth + IR (434 kB each), IR modality, load {:?}:",
        std::fs::read_to_string("/proc/loadavg")
            .unwrap_or_default()
            .trim()
    );
    for r in &rows {
        r.print();
    }
    // a reliable camera loses nothing on the way to the node
    for r in rows.iter().filter(|r| r.name.ends_with("-reliable")) {
        assert_eq!(r.received_by_node as usize, r.published, "{}", r.name);
    }
}

/// `sunlit node play` into each peer: every image, camera_info and transform arrives as published.
fn the_node_plays_into_the_peers(fx: &Fixture, peers: &Path) {
    let info = |cam: &sunlit_camera::CameraModel, frame: &str| {
        sunlit_io::ros::camera_info_msg(
            cam,
            sunlit_io::ros::Header {
                frame_id: frame.into(),
                ..Default::default()
            },
        )
    };
    let infos = [
        (
            "/kinect2/sd/camera_info",
            info(&fx.calib.depth, sunlit_io::bag::DEPTH_FRAME),
        ),
        (
            "/kinect2/hd/camera_info",
            info(&fx.calib.color, sunlit_io::bag::COLOR_FRAME),
        ),
    ];
    for (k, (name, bin)) in [("fastdds", "peer_fastdds"), ("cyclone", "peer_cyclone")]
        .into_iter()
        .enumerate()
    {
        let d = domain(10 + k as u32);
        let dir = fx.dir.join(format!("play-{name}"));
        std::fs::create_dir_all(&dir).unwrap();
        let (out, perr, play_log) = (
            dir.join("peer.jsonl"),
            dir.join("peer.err"),
            dir.join("play.csv"),
        );
        let n = fx.offline.len().to_string();
        // as a ROS 2 camera consumer subscribes: best effort (sensor_data)
        let p = spawn(
            &peers.join(bin),
            &[
                "listen",
                "--domain",
                &d,
                "--out",
                s(&out),
                "--reliability",
                "best_effort",
                "--duration",
                "30",
                "--min-samples",
                &n,
            ],
            &perr,
        );
        std::thread::sleep(Duration::from_secs(1));
        let err = dir.join("play.err");
        let play = spawn(
            sunlit_bin(),
            &[
                "node",
                "play",
                s(&fx.rec),
                "--domain-id",
                &d,
                "--interface",
                "lo",
                "--rate",
                HZ,
                "--log",
                s(&play_log),
                "--wait-s",
                "20",
            ],
            &err,
        );
        wait_ok(play, &err);
        wait_ok(p, &perr);
        let play_err = std::fs::read_to_string(&err).unwrap();
        assert!(!play_err.contains("incompatible"), "{play_err}");
        // stamp -> frame, for depth and IR
        let mut frame_of: BTreeMap<(String, u64), usize> = BTreeMap::new();
        for l in std::fs::read_to_string(&play_log).unwrap().lines().skip(1) {
            let f: Vec<&str> = l.split(',').collect();
            frame_of.insert(
                (f[1].to_string(), f[2].parse().unwrap()),
                f[0].parse().unwrap(),
            );
        }
        let (mut got, mut latency, mut infos_seen, mut tf_seen) = (
            BTreeMap::<&str, usize>::new(),
            Vec::new(),
            BTreeMap::<&str, usize>::new(),
            0,
        );
        let msgs = lines(&out);
        for l in &msgs {
            let m = &l["msg"];
            match l["topic"].as_str().unwrap() {
                t @ ("/kinect2/sd/image_depth" | "/kinect2/sd/image_ir") => {
                    let stream = if t.ends_with("depth") { "depth" } else { "ir" };
                    let stamp = stamp_ns(&m["header"]);
                    let f = frame_of[&(stream.to_string(), stamp)];
                    let data = if stream == "depth" {
                        &fx.depth[f]
                    } else {
                        &fx.ir[f]
                    };
                    assert_eq!(m["header"]["frame_id"], sunlit_io::bag::DEPTH_FRAME);
                    assert_eq!(
                        (m["width"].as_u64(), m["height"].as_u64()),
                        (Some(512), Some(424))
                    );
                    assert_eq!(m["encoding"], "16UC1");
                    assert_eq!(m["is_bigendian"], 0);
                    assert_eq!(m["step"], 1024);
                    assert_eq!(m["data"]["len"], data.len(), "{name} {t} frame {f}");
                    assert_eq!(m["data"]["fnv1a64"], fnv1a64(data), "{name} {t} frame {f}");
                    *got.entry(stream).or_default() += 1;
                    if stream == "depth" {
                        latency.push((l["recv_ns"].as_u64().unwrap() - stamp) as f64 / 1e6);
                    }
                }
                t @ ("/kinect2/sd/camera_info" | "/kinect2/hd/camera_info") => {
                    let (_, w) = infos.iter().find(|(n, _)| *n == t).unwrap();
                    assert_eq!(m["header"]["frame_id"], w.header.frame_id.as_str());
                    assert_eq!(
                        (m["width"].as_u64(), m["height"].as_u64()),
                        (Some(w.width as u64), Some(w.height as u64))
                    );
                    assert_eq!(m["distortion_model"], w.distortion_model.as_str());
                    for (key, v) in [
                        ("d", &w.d[..]),
                        ("k", &w.k[..]),
                        ("r", &w.r[..]),
                        ("p", &w.p[..]),
                    ] {
                        let a = m[key].as_array().unwrap();
                        assert_eq!(a.len(), v.len(), "{t}.{key}");
                        for (x, y) in a.iter().zip(v) {
                            assert_eq!(x.as_f64().unwrap(), *y, "{t}.{key}");
                        }
                    }
                    assert_eq!(m["binning_x"], w.binning_x);
                    assert_eq!(m["binning_y"], w.binning_y);
                    assert_eq!(m["roi"]["width"], w.roi.width);
                    assert_eq!(m["roi"]["height"], w.roi.height);
                    assert_eq!(m["roi"]["do_rectify"], w.roi.do_rectify);
                    *infos_seen.entry(t).or_default() += 1;
                }
                "/tf_static" => {
                    let tr = m["transforms"].as_array().unwrap();
                    assert_eq!(tr.len(), 1);
                    assert_eq!(tr[0]["header"]["frame_id"], sunlit_io::bag::COLOR_FRAME);
                    assert_eq!(tr[0]["child_frame_id"], sunlit_io::bag::DEPTH_FRAME);
                    let t = fx.calib.color_from_depth.translation();
                    let q = sunlit_io::bag::quaternion(fx.calib.color_from_depth.rotation());
                    for (i, a) in ["x", "y", "z"].iter().enumerate() {
                        assert_eq!(tr[0]["transform"]["translation"][a].as_f64().unwrap(), t[i]);
                    }
                    for (i, a) in ["x", "y", "z", "w"].iter().enumerate() {
                        assert_eq!(tr[0]["transform"]["rotation"][a].as_f64().unwrap(), q[i]);
                    }
                    tf_seen += 1;
                }
                other => panic!("unexpected topic {other}"),
            }
        }
        let published = frame_of.keys().filter(|(s, _)| s == "depth").count();
        eprintln!(
            "node play -> {name} at {HZ} Hz (best-effort reader): depth {} of {published}, IR {} of {published}, camera_info {:?}, \
             /tf_static {tf_seen}; latency stamp -> received median {:.1} ms p95 {:.1} ms",
            got.get("depth").copied().unwrap_or(0),
            got.get("ir").copied().unwrap_or(0),
            infos_seen,
            pct(&latency, 0.5),
            pct(&latency, 0.95)
        );
        assert!(
            got.get("depth").copied().unwrap_or(0) > published / 2,
            "{name}: {got:?} of {published}"
        );
        assert_eq!(tf_seen, 1, "{name}: /tf_static (transient local) once");
        assert!(infos_seen.len() == 2, "{name}: {infos_seen:?}");
    }
}

/// A node that insists on reliable camera topics never matches a best-effort camera: it says so, naming the topic
/// and the policy, and counts it.
fn a_reliable_node_names_the_best_effort_camera(fx: &Fixture, peers: &Path) {
    let fx_dir = fx.dir.join("qos");
    std::fs::create_dir_all(&fx_dir).unwrap();
    let d = domain(20);
    let (stats, err) = (fx_dir.join("stats.json"), fx_dir.join("node.err"));
    let node = spawn(
        sunlit_bin(),
        &[
            "node",
            "run",
            "--domain-id",
            &d,
            "--interface",
            "lo",
            "--modality",
            "ir",
            "--reliable",
            "--stats",
            s(&stats),
        ],
        &err,
    );
    let perr = fx_dir.join("peer.err");
    let p = spawn(
        &peers.join("peer_fastdds"),
        &[
            "camera",
            "--domain",
            &d,
            "--feed",
            s(&fx.feed),
            "--rate",
            HZ,
            "--reliability",
            "best_effort",
            "--out",
            s(&fx_dir.join("peer.jsonl")),
            "--wait",
            "4",
            "--linger",
            "1",
        ],
        &perr,
    );
    wait_ok(p, &perr);
    std::thread::sleep(Duration::from_millis(1500));
    stop(node);
    let log = std::fs::read_to_string(&err).unwrap();
    let st: Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(st["frames_processed"], 0, "{st}");
    assert!(
        log.contains(
            "incompatible reliability on /kinect2/sd/image_depth: a publisher offers best effort, this subscription requests reliable"
        ),
        "{log}"
    );
    for t in [
        "/kinect2/sd/image_depth",
        "/kinect2/sd/image_ir",
        "/kinect2/sd/camera_info",
    ] {
        assert_eq!(st["qos_incompatible"][t], 1, "{t}: {st}");
        assert_eq!(
            log.matches(&format!("reliability on {t}:")).count(),
            1,
            "{log}"
        );
    }
}
