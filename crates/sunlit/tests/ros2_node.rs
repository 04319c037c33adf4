//! `sunlit node` across processes on loopback DDS (feature `ros2`): `sunlit node play` publishes the generated
//! recording as camera topics (raw and compressed, with `CameraInfo` and `/tf_static`), `sunlit node run` detects
//! people, `sunlit node echo` records what arrives. The node is killed and restarted mid-stream; player and
//! listener keep running and the listener receives again. The first node reads `--calib` and the compressed
//! topics; the restarted one has no `--calib` (its calibration comes from `camera_info`) and reads raw images. Every
//! detection message must carry exactly the boxes `sunlit run` finds offline on that frame, and every output the
//! node published must arrive (no loss at the documented QoS). Latency and CPU are printed (not asserted: timings
//! go in benchmarks; see README for the release figures).
#![cfg(feature = "ros2")]

mod common;

use common::{generate, sunlit};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use sunlit_testdata::TempDir;

fn spawn(args: &[&str], log: &Path) -> Child {
    // discovery stays on loopback (CI also runs this file in a namespace with only `lo`)
    Command::new(env!("CARGO_BIN_EXE_sunlit"))
        .args(args)
        .args(["--interface", "lo"])
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(log).unwrap())
        .spawn()
        .expect("start sunlit")
}

fn stop(mut c: Child) {
    let _ = c.kill();
    let _ = c.wait();
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(
        &std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())),
    )
    .unwrap()
}

fn pct(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// The tests share the CPU with the node they time: one at a time.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn node_across_processes_survives_a_restart() {
    let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let tmp = TempDir::new("ros2-node");
    // Camera rate: the demo's 15 Hz, or SUNLIT_NODE_HZ (e.g. 30, the latency condition).
    let hz = std::env::var("SUNLIT_NODE_HZ").unwrap_or_else(|_| "15".into());
    let rec = generate(tmp.path(), &hz);
    let calib = rec.join("calibration.toml");
    // offline reference: kept boxes per frame
    let offline = tmp.path().join("offline");
    let o = sunlit(&[
        "run",
        s(&rec),
        "--modality",
        "ir",
        "--out",
        s(&offline),
        "--quiet",
        "--draw-every",
        "0",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut want: BTreeMap<usize, Vec<[f64; 4]>> = BTreeMap::new();
    for l in std::fs::read_to_string(offline.join("detections.jsonl"))
        .unwrap()
        .lines()
    {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        let frame = v["frame"].as_u64().unwrap() as usize - 1;
        let boxes = v["detections"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|d| d["kept"] == true)
            .map(|d| {
                let b = d["box"].as_array().unwrap();
                [0, 1, 2, 3].map(|i| b[i].as_f64().unwrap())
            })
            .collect();
        want.insert(frame, boxes);
    }
    let hz_f: f64 = hz.parse().expect("SUNLIT_NODE_HZ is a number");
    assert_eq!(
        want.len(),
        (sunlit_pipeline::demo::DURATION_S * hz_f).round() as usize
    );

    let domain = (150 + std::process::id() % 80).to_string();
    let d = domain.as_str();
    let echo_out = tmp.path().join("echo.jsonl");
    let echo = spawn(
        &["node", "echo", "--domain-id", d, "--out", s(&echo_out)],
        &tmp.path().join("echo.err"),
    );
    let stats1 = tmp.path().join("stats1.json");
    let node_args = |stats: &Path, extra: &[&str]| -> Vec<String> {
        [
            "node",
            "run",
            "--domain-id",
            d,
            "--modality",
            "ir",
            "--stats",
            s(stats),
        ]
        .iter()
        .chain(extra)
        .map(|x| x.to_string())
        .collect()
    };
    // SUNLIT_NODE_OPTIONAL=N: the restarted node also publishes registered depth and the point cloud (every Nth
    // depth pixel in x and y)
    let stride = std::env::var("SUNLIT_NODE_OPTIONAL").unwrap_or_default();
    let optional = stride.parse::<u32>().is_ok_and(|n| n >= 1);
    let a1 = node_args(&stats1, &["--calib", s(&calib), "--compressed"]);
    let node1 = spawn(
        &a1.iter().map(String::as_str).collect::<Vec<_>>(),
        &tmp.path().join("node1.err"),
    );
    std::thread::sleep(Duration::from_secs(2));
    let play_log = tmp.path().join("play.csv");
    let play = spawn(
        &[
            "node",
            "play",
            s(&rec),
            "--domain-id",
            d,
            "--rate",
            &hz,
            "--repeat",
            "3",
            "--log",
            s(&play_log),
            "--compressed",
        ],
        &tmp.path().join("play.err"),
    );
    // 3 x 6 s of camera: kill the node after ~5 s, restart it after a second
    std::thread::sleep(Duration::from_secs(5));
    stop(node1);
    let killed_at = Instant::now();
    std::thread::sleep(Duration::from_secs(1));
    let restart_wall_ns = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    let stats2 = tmp.path().join("stats2.json");
    let extra2: &[&str] = if optional {
        &[
            "--publish-registered-depth",
            "--publish-cloud",
            "--cloud-stride",
            &stride,
        ]
    } else {
        &[]
    };
    let a2 = node_args(&stats2, extra2);
    let node2 = spawn(
        &a2.iter().map(String::as_str).collect::<Vec<_>>(),
        &tmp.path().join("node2.err"),
    );
    let mut play = play;
    let status = play.wait().unwrap();
    assert!(
        status.success(),
        "{}",
        std::fs::read_to_string(tmp.path().join("play.err")).unwrap()
    );
    std::thread::sleep(Duration::from_secs(3));
    stop(node2);
    stop(echo);
    eprintln!("killed at +{:?}", killed_at.elapsed());

    // stamp -> frame of the recording
    let mut frame_of: BTreeMap<u64, usize> = BTreeMap::new();
    for l in std::fs::read_to_string(&play_log).unwrap().lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        if f[1] == "depth" {
            frame_of.insert(f[2].parse().unwrap(), f[0].parse().unwrap());
        }
    }
    assert_eq!(frame_of.len(), 3 * want.len()); // played three times
    let (mut lat1, mut lat2) = (Vec::new(), Vec::new());
    let mut after_restart = 0;
    let mut det_msgs = 0;
    let (mut clouds, mut registered) = (Vec::new(), 0);
    for l in std::fs::read_to_string(&echo_out).unwrap().lines() {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        if v["topic"] == "/sunlit/cloud" {
            assert_eq!(v["frame_id"], "kinect2_ir_optical_frame");
            assert_eq!(v["size"][1], 1, "unorganised cloud");
            clouds.push(v["size"][0].as_u64().unwrap());
        }
        if v["topic"] == "/sunlit/registered/image_depth" {
            assert_eq!(v["frame_id"], "kinect2_rgb_optical_frame");
            assert_eq!(v["size"], serde_json::json!([480, 270]));
            registered += 1;
        }
        if v["topic"] != "/sunlit/detections" {
            continue;
        }
        det_msgs += 1;
        let stamp = v["stamp_ns"].as_u64().unwrap();
        let recv = v["recv_ns"].as_u64().unwrap();
        let ms = (recv - stamp) as f64 / 1e6;
        if stamp > restart_wall_ns {
            after_restart += 1;
            lat2.push(ms);
        } else {
            lat1.push(ms);
        }
        let frame = frame_of[&stamp];
        let got: Vec<[f64; 4]> = v["boxes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| [0, 1, 2, 3].map(|i| b[i].as_f64().unwrap()))
            .collect();
        let w = &want[&frame];
        assert_eq!(
            got.len(),
            w.len(),
            "frame {frame}: {got:?} vs offline {w:?}"
        );
        for (g, w) in got.iter().zip(w) {
            for i in 0..4 {
                assert!(
                    (g[i] - w[i]).abs() < 1e-6,
                    "frame {frame}: {got:?} vs offline {w:?}"
                );
            }
        }
    }
    let (s1, s2) = (json(&stats1), json(&stats2));
    let processed =
        s1["frames_processed"].as_u64().unwrap() + s2["frames_processed"].as_u64().unwrap();
    assert!(
        after_restart >= 10,
        "only {after_restart} messages after the restart"
    );
    // the stats file is written once a second: the killed node may have processed a few frames after its last write
    assert!(
        det_msgs as u64 >= processed,
        "{det_msgs} detection messages received, {processed} frames processed"
    );
    // the restarted node had no --calib: it waited for camera_info, then ran on it
    assert!(
        s2["calibration"]
            .as_str()
            .unwrap()
            .contains("/kinect2/sd/camera_info"),
        "{s2}"
    );
    assert!(s1["calibration"]
        .as_str()
        .unwrap()
        .ends_with("calibration.toml"));
    assert_eq!(s2["camera_info_rejected"], 0, "{s2}");
    assert_eq!(s1["decode_errors"], 0, "{s1}");
    if optional {
        assert!(
            clouds.len() >= 10 && registered >= 10,
            "{} clouds, {registered} registered",
            clouds.len()
        );
        assert!(clouds.iter().all(|&n| n > 1000), "{clouds:?}");
    }
    let received = s2["images_received"]["depth"].as_u64().unwrap();
    eprintln!(
        "node: {det_msgs} detection messages, {after_restart} after the restart; second node received {received} depth frames, processed {}, dropped behind {}, \
         without calibration {}; latency median {:.1} ms p95 {:.1} ms (restarted node, raw, camera_info calibration{}); \
         first node (compressed, --calib) median {:.1} ms; CPU {:.0} % (median processing {:.1} ms)",
        s2["frames_processed"],
        s2["frames_dropped_behind"],
        s2["frames_without_calibration"],
        pct(&mut lat2.clone(), 0.5),
        pct(&mut lat2, 0.95),
        if optional {
            format!(", + registered depth + cloud with stride {stride}; extras skipped busy {}", s2["extras_skipped_busy"])
        } else {
            String::new()
        },
        pct(&mut lat1, 0.5),
        s2["cpu_percent"].as_f64().unwrap(),
        s2["median_process_ms"].as_f64().unwrap()
    );
}

/// Without `--calib`, a `CameraInfo` whose size disagrees with the images is rejected (counted, warned once) and
/// no frame is processed with it; the node keeps running.
#[test]
fn node_rejects_camera_info_of_the_wrong_size() {
    let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let tmp = TempDir::new("ros2-node-info");
    let rec = generate(tmp.path(), "15");
    let good = std::fs::read_to_string(rec.join("calibration.toml")).unwrap();
    assert!(good.contains("width = 512"), "{good}");
    let wrong = tmp.path().join("wrong.toml");
    std::fs::write(&wrong, good.replace("width = 512", "width = 640")).unwrap();
    // a domain apart from the other test's (150..230)
    let domain = (10 + std::process::id() % 100).to_string();
    let stats = tmp.path().join("stats.json");
    let err = tmp.path().join("node.err");
    let mut node = spawn(
        &[
            "node",
            "run",
            "--domain-id",
            &domain,
            "--modality",
            "ir",
            "--stats",
            s(&stats),
        ],
        &err,
    );
    std::thread::sleep(Duration::from_secs(2));
    let mut play = spawn(
        &[
            "node",
            "play",
            s(&rec),
            "--domain-id",
            &domain,
            "--rate",
            "15",
            "--calib",
            s(&wrong),
        ],
        &tmp.path().join("play.err"),
    );
    assert!(play.wait().unwrap().success());
    std::thread::sleep(Duration::from_secs(2));
    assert!(
        node.try_wait().unwrap().is_none(),
        "the node must keep running"
    );
    stop(node);
    let st = json(&stats);
    assert_eq!(st["frames_processed"], 0, "{st}");
    assert!(st["camera_info_rejected"].as_u64().unwrap() > 10, "{st}");
    assert!(
        st["frames_without_calibration"].as_u64().unwrap() > 10,
        "{st}"
    );
    let log = std::fs::read_to_string(&err).unwrap();
    assert_eq!(log.matches("camera_info rejected").count(), 1, "{log}");
    assert!(log.contains("640x424"), "{log}");
}
