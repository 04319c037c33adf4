//! rosbag2 compatibility of the MCAP files Sunlit writes, checked with Foxglove's `mcap` reader (PyPI `mcap`: CRCs,
//! records, summary) and `mcap-ros2-support` decoding every message from the `ros2msg` schemas embedded in the file
//! alone (no ROS install, no rosbags type store), and with rosbags opening a bag folder through its
//! `metadata.yaml`. Every field of every message is compared with what was written. Needs the peers' venv
//! (scripts/setup-peers.sh); skips with a note without it.

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use sunlit_camera::{CameraModel, Distortion, Intrinsics, RgbdCalibration, RigidTransform};
use sunlit_core::{DepthMm, Image, Ir16, Rgb8};
use sunlit_io::bag::{write_bag, write_rosbag2, BagFormat, McapCompression};
use sunlit_io::recording::{Recording, RecordingWriter, Stream};
use sunlit_io::ros::{camera_info_msg, Header};
use sunlit_testdata::{peer_python, run_peer, TempDir};

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/mcap_ros2_peer.py")
}

fn crc(b: &[u8]) -> u32 {
    crc32fast::hash(b)
}

fn calib() -> RgbdCalibration {
    let cam = |w, h, f, d: &[f64]| {
        CameraModel::new(
            Intrinsics::new(
                w,
                h,
                f,
                f * 1.01,
                w as f64 / 2.0 - 0.5,
                h as f64 / 2.0 + 0.25,
            )
            .unwrap(),
            Distortion::from_coeffs(d, "d").unwrap(),
        )
    };
    let (c, s) = (0.02f64.cos(), 0.02f64.sin());
    RgbdCalibration {
        color: cam(10, 6, 9.5, &[0.01, -0.02, 0.001, 0.0005, 0.003]),
        depth: cam(8, 6, 7.25, &[0.09, -0.27, 0.0, 0.0, 0.09]),
        color_from_depth: RigidTransform::new(
            [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
            [-0.052, 0.001, 0.002],
            "t",
        )
        .unwrap(),
        depth_shift_mm: 0.0,
    }
}

/// Image bytes by (topic, log time): length and CRC-32.
type Expected = BTreeMap<(String, u64), (usize, u32)>;

/// A recording of 4 frames (depth + IR 8x6, colour 10x6 at half rate) and its calibration; what a bag of it must
/// hold, by (topic, log time): the image bytes' length and CRC-32.
fn recording(dir: &Path) -> (PathBuf, Expected) {
    let root = dir.join("rec");
    let mut w = RecordingWriter::create(&root).unwrap();
    let mut want = BTreeMap::new();
    let le = |v: &[u16]| -> Vec<u8> { v.iter().flat_map(|x| x.to_le_bytes()).collect() };
    for k in 0..4u64 {
        let t = 1_700_000_000_000_000_000 + k * 33_333_333;
        let d = Image::<DepthMm>::from_fn(8, 6, |x, y| (x * 1000 + y * 10 + k as usize) as u16);
        let ir = Image::<Ir16>::from_fn(8, 6, |x, y| (x * 300 + y * 7 + 60_000) as u16);
        w.write_stream(Stream::Depth, t, Some(&d)).unwrap();
        w.write_stream(Stream::Ir, t, Some(&ir)).unwrap();
        let b = le(d.as_slice());
        want.insert(("/kinect2/sd/image_depth".into(), t), (b.len(), crc(&b)));
        let b = le(ir.as_slice());
        want.insert(("/kinect2/sd/image_ir".into(), t), (b.len(), crc(&b)));
        if k % 2 == 0 {
            let rgb: Vec<u8> = (0..60)
                .flat_map(|i| [(i % 10) as u8 * 20, (i / 10) as u8 * 30, k as u8])
                .collect();
            let c = Image::<Rgb8>::from_vec(10, 6, rgb).unwrap();
            w.write_stream(Stream::Color, t + 1_000_000, Some(&c))
                .unwrap();
            let b = c.as_slice().to_vec();
            want.insert(
                ("/kinect2/hd/image_color".into(), t + 1_000_000),
                (b.len(), crc(&b)),
            );
        }
    }
    sunlit_io::calib::write_calibration_toml(&root.join("calibration.toml"), &calib()).unwrap();
    (root, want)
}

fn lines(out: &[u8]) -> Vec<Value> {
    String::from_utf8_lossy(out)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// Every decoded message against what was written: images (header, size, encoding, step, bytes), CameraInfo of
/// both cameras (every field), the transform on `/tf_static`.
fn check_messages(msgs: &[&Value], want_images: &Expected) {
    let c = calib();
    let infos = [
        (
            "/kinect2/sd/camera_info",
            c.depth,
            "kinect2_ir_optical_frame",
        ),
        (
            "/kinect2/hd/camera_info",
            c.color,
            "kinect2_rgb_optical_frame",
        ),
    ];
    let mut seen_images = 0;
    let mut seen = BTreeMap::<String, usize>::new();
    for m in msgs {
        let topic = m["topic"].as_str().unwrap();
        let t = m["log_time"].as_u64().unwrap();
        let msg = &m["msg"];
        *seen.entry(topic.into()).or_default() += 1;
        let stamp = |h: &Value| {
            h["stamp"]["sec"].as_u64().unwrap() * 1_000_000_000
                + h["stamp"]["nanosec"].as_u64().unwrap()
        };
        match m["type"].as_str().unwrap() {
            "sensor_msgs/msg/Image" => {
                let (len, crc) = want_images[&(topic.to_string(), t)];
                assert_eq!(stamp(&msg["header"]), t, "{topic}");
                let color = topic.contains("color");
                assert_eq!(
                    msg["header"]["frame_id"],
                    if color {
                        "kinect2_rgb_optical_frame"
                    } else {
                        "kinect2_ir_optical_frame"
                    }
                );
                let (w, h, enc, bpp) = if color {
                    (10, 6, "rgb8", 3)
                } else {
                    (8, 6, "16UC1", 2)
                };
                assert_eq!(
                    (msg["width"].as_u64(), msg["height"].as_u64()),
                    (Some(w), Some(h)),
                    "{topic}"
                );
                assert_eq!(msg["encoding"], enc);
                assert_eq!(msg["is_bigendian"], 0);
                assert_eq!(msg["step"], w * bpp);
                assert_eq!(msg["data"]["len"], len, "{topic} at {t}");
                assert_eq!(msg["data"]["crc32"], crc, "{topic} at {t}");
                seen_images += 1;
            }
            "sensor_msgs/msg/CameraInfo" => {
                let (_, cam, frame) = infos.iter().find(|(n, ..)| *n == topic).unwrap();
                let w = camera_info_msg(
                    cam,
                    Header {
                        frame_id: (*frame).into(),
                        ..Default::default()
                    },
                );
                assert_eq!(msg["header"]["frame_id"], *frame);
                assert_eq!(stamp(&msg["header"]), t);
                assert_eq!(msg["width"], w.width);
                assert_eq!(msg["height"], w.height);
                assert_eq!(msg["distortion_model"], w.distortion_model.as_str());
                for (k, v) in [
                    ("d", &w.d[..]),
                    ("k", &w.k[..]),
                    ("r", &w.r[..]),
                    ("p", &w.p[..]),
                ] {
                    let got: Vec<f64> = msg[k]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|x| x.as_f64().unwrap())
                        .collect();
                    assert_eq!(got, v, "{topic}.{k}");
                }
                assert_eq!(msg["binning_x"], 0);
                assert_eq!(msg["binning_y"], 0);
                assert_eq!(
                    msg["roi"],
                    serde_json::json!({"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": false})
                );
            }
            "tf2_msgs/msg/TFMessage" => {
                assert_eq!(topic, "/tf_static");
                let tr = &msg["transforms"][0];
                assert_eq!(msg["transforms"].as_array().unwrap().len(), 1);
                assert_eq!(tr["header"]["frame_id"], "kinect2_rgb_optical_frame");
                assert_eq!(tr["child_frame_id"], "kinect2_ir_optical_frame");
                let t = c.color_from_depth.translation();
                let q = sunlit_io::bag::quaternion(c.color_from_depth.rotation());
                let tt = &tr["transform"]["translation"];
                let rr = &tr["transform"]["rotation"];
                assert_eq!(
                    [tt["x"].as_f64(), tt["y"].as_f64(), tt["z"].as_f64()],
                    t.map(Some)
                );
                assert_eq!(
                    [
                        rr["x"].as_f64(),
                        rr["y"].as_f64(),
                        rr["z"].as_f64(),
                        rr["w"].as_f64()
                    ],
                    q.map(Some)
                );
            }
            other => panic!("unexpected type {other}"),
        }
    }
    assert_eq!(seen_images, want_images.len());
    assert_eq!(seen["/tf_static"], 1);
    assert_eq!(seen["/kinect2/sd/camera_info"], 4);
    assert_eq!(seen["/kinect2/hd/camera_info"], 2);
}

#[test]
fn mcap_decodes_every_message_sunlit_writes_from_its_embedded_schemas() {
    let Some(py) = peer_python(&["mcap", "mcap_ros2"]) else {
        return;
    };
    let dir = TempDir::new("mcap-ros2");
    let (root, want) = recording(dir.path());
    let rec = Recording::open(&root).unwrap();
    for (name, comp) in [
        ("none.mcap", McapCompression::None),
        ("zstd.mcap", McapCompression::Zstd),
        ("lz4.mcap", McapCompression::Lz4),
    ] {
        let p = dir.path().join(name);
        write_bag(&rec, Some(&calib()), &p, BagFormat::Mcap, comp, |_| {
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
        let out = lines(&run_peer(&py, &script(), &[&"mcap", &p]));
        let (summary, msgs): (Vec<&Value>, Vec<&Value>) =
            out.iter().partition(|v| v.get("summary").is_some());
        let s = &summary[0]["summary"];
        assert_eq!(s["messages"], msgs.len(), "{name}");
        assert_eq!(s["channels"]["/kinect2/sd/image_depth"], 4, "{name}: {s}");
        check_messages(&msgs, &want);
        // per-channel sequence numbers count up from 1
        let mut last = BTreeMap::<&str, u64>::new();
        for m in &msgs {
            let q = m["sequence"].as_u64().unwrap();
            let prev = last.insert(m["topic"].as_str().unwrap(), q).unwrap_or(0);
            assert_eq!(q, prev + 1, "{name}: {}", m["topic"]);
        }
    }
}

#[test]
fn a_rosbag2_folder_opens_through_its_metadata() {
    let Some(py) = peer_python(&["mcap", "mcap_ros2", "rosbags"]) else {
        return;
    };
    let dir = TempDir::new("rosbag2-folder");
    let (root, want) = recording(dir.path());
    let rec = Recording::open(&root).unwrap();
    let bag = dir.path().join("walk");
    write_rosbag2(&rec, Some(&calib()), &bag, McapCompression::Zstd, |_| {
        std::ops::ControlFlow::Continue(())
    })
    .unwrap();
    let mut files: Vec<String> = std::fs::read_dir(&bag)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files, ["metadata.yaml", "walk_0.mcap"]);
    // an existing folder is not overwritten
    assert!(
        write_rosbag2(&rec, Some(&calib()), &bag, McapCompression::None, |_| {
            std::ops::ControlFlow::Continue(())
        })
        .is_err()
    );

    let out = lines(&run_peer(&py, &script(), &[&"rosbag2", &bag]));
    let meta = &out[0]["metadata"];
    let first = 1_700_000_000_000_000_000u64;
    let last = first + 3 * 33_333_333;
    assert_eq!(meta["storage"], "mcap");
    assert_eq!(meta["version"], 5);
    assert_eq!(meta["files"], serde_json::json!(["walk_0.mcap"]));
    assert_eq!(meta["message_count"], out.len() - 1);
    assert_eq!(meta["start_time"], first);
    // rosbags reports the end as the last message's time + 1
    assert_eq!(meta["end_time"].as_u64().unwrap(), last + 1, "{meta}");
    let t = &meta["topics"];
    for (topic, ty, n) in [
        ("/kinect2/sd/image_depth", "sensor_msgs/msg/Image", 4),
        ("/kinect2/sd/image_ir", "sensor_msgs/msg/Image", 4),
        ("/kinect2/hd/image_color", "sensor_msgs/msg/Image", 2),
        ("/kinect2/sd/camera_info", "sensor_msgs/msg/CameraInfo", 4),
        ("/kinect2/hd/camera_info", "sensor_msgs/msg/CameraInfo", 2),
        ("/tf_static", "tf2_msgs/msg/TFMessage", 1),
    ] {
        assert_eq!(t[topic]["type"], ty, "{meta}");
        assert_eq!(t[topic]["count"], n, "{topic}: {meta}");
    }
    // rosbags parsed the recorded QoS: reliable everywhere, /tf_static transient local (latched on replay)
    for (topic, durability) in [
        ("/tf_static", "TRANSIENT_LOCAL"),
        ("/kinect2/sd/image_depth", "VOLATILE"),
    ] {
        let q = t[topic]["qos"].as_str().unwrap();
        assert!(
            q.contains("RELIABLE") && q.contains(durability),
            "{topic}: {q}"
        );
    }
    let msgs: Vec<&Value> = out[1..].iter().collect();
    check_messages(&msgs, &want);
    // and the file inside is a valid MCAP on its own
    let out = lines(&run_peer(
        &py,
        &script(),
        &[&"mcap", &bag.join("walk_0.mcap")],
    ));
    assert_eq!(
        out.last().unwrap()["summary"]["messages"],
        meta["message_count"]
    );
}
