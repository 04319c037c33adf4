//! Parity with rosbags (PyPI; the peer ROS tooling reads bags with): rosbags reads the MCAP and ROS 1 bags Sunlit
//! writes (every message, same stamps, same image bytes, same CameraInfo and TF), and Sunlit reads the ROS 1 bag and
//! ROS 2 MCAP bag rosbags writes (16UC1 depth, big-endian mono16 IR, bgr8 colour, CameraInfo with ROS 1 `K` / ROS
//! 2 `k`). Needs the peers' venv (scripts/setup-peers.sh); skips with a note without it.

use std::path::{Path, PathBuf};
use sunlit_core::{DepthMm, Image, Ir16, Rgb8};
use sunlit_io::bag::{BagFormat, BagWriter, McapCompression};
use sunlit_io::calib::SizeHint;
use sunlit_io::recording::{Recording, Stream, StreamImage};
use sunlit_io::ros::*;
use sunlit_testdata::{peer_python, run_peer, TempDir};

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/rosbags_peer.py")
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

#[test]
fn rosbags_reads_what_sunlit_writes() {
    let Some(py) = peer_python(&["rosbags", "numpy"]) else {
        return;
    };
    let dir = TempDir::new("rosbags-read");
    let cam = sunlit_camera::CameraModel::new(
        sunlit_camera::Intrinsics::new(6, 4, 5.0, 5.5, 3.0, 2.0).unwrap(),
        sunlit_camera::Distortion::from_coeffs(&[0.1, -0.05, 0.0, 0.0, 0.01], "d").unwrap(),
    );
    for (name, format, comp) in [
        ("a.mcap", BagFormat::Mcap, McapCompression::None),
        ("z.mcap", BagFormat::Mcap, McapCompression::Zstd),
        ("r.bag", BagFormat::Ros1, McapCompression::None),
    ] {
        let p = dir.path().join(name);
        let mut w = BagWriter::create(&p, format, comp).unwrap();
        let wire = w.wire();
        let mut want = Vec::new();
        for k in 0..3u64 {
            let t = 1_700_000_000_123_456_789 + k * 33_333_333;
            let h = Header {
                stamp: Time::from_ns(t),
                frame_id: "kinect2_ir_optical_frame".into(),
                seq: k as u32,
            };
            let d = Image::<DepthMm>::from_fn(6, 4, |x, y| (x * 1000 + y * 10 + k as usize) as u16);
            let m = image_from_u16(&d, h.clone());
            w.write(
                "/kinect2/sd/image_depth",
                MsgKind::Image,
                t,
                &m.encode(wire),
            )
            .unwrap();
            want.push((t, hex(&m.data)));
            w.write(
                "/kinect2/sd/camera_info",
                MsgKind::CameraInfo,
                t,
                &camera_info_msg(&cam, h).encode(wire),
            )
            .unwrap();
        }
        let tf = TfMessage {
            transforms: vec![TransformStampedMsg {
                header: Header {
                    stamp: Time::from_ns(5),
                    frame_id: "a".into(),
                    seq: 0,
                },
                child_frame_id: "b".into(),
                translation: [0.1, 0.2, 0.3],
                rotation: [0.0, 0.0, 0.6, 0.8],
            }],
        };
        w.write("/tf_static", MsgKind::Tf, 5, &tf.encode(wire))
            .unwrap();
        w.finish().unwrap();
        let out = String::from_utf8(run_peer(&py, &script(), &[&"dump", &p])).unwrap();
        let lines: Vec<serde_json::Value> = out
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        let images: Vec<_> = lines
            .iter()
            .filter(|l| l["topic"] == "/kinect2/sd/image_depth")
            .collect();
        assert_eq!(images.len(), 3, "{name}: {out}");
        for (l, (t, data)) in images.iter().zip(&want) {
            assert_eq!(l["stamp"].as_u64(), Some(*t), "{name}");
            assert_eq!(l["encoding"], "16UC1");
            assert_eq!(l["data"].as_str(), Some(data.as_str()), "{name}");
        }
        let info = lines
            .iter()
            .find(|l| l["topic"] == "/kinect2/sd/camera_info")
            .unwrap();
        assert_eq!(
            info["k"],
            serde_json::json!([5.0, 0.0, 3.0, 0.0, 5.5, 2.0, 0.0, 0.0, 1.0]),
            "{name}"
        );
        let tfl = lines.iter().find(|l| l["topic"] == "/tf_static").unwrap();
        assert_eq!(
            tfl["transforms"][0]["q"],
            serde_json::json!([0.0, 0.0, 0.6, 0.8]),
            "{name}"
        );
        assert_eq!(tfl["transforms"][0]["child"], "b");
    }
}

/// The `PointCloud2` `sunlit node --publish-cloud` sends (Sunlit's CDR bytes; the same as ros2-client's serde
/// layout, see `ros2.rs`) deserialises in rosbags with the documented fields, and rosbags writes it back byte for byte.
#[test]
fn rosbags_reads_our_point_cloud2() {
    let Some(py) = peer_python(&["rosbags", "numpy"]) else {
        return;
    };
    let dir = TempDir::new("rosbags-cloud");
    let cloud = sunlit_register::PointCloud {
        points: vec![[0.25, -0.5, 1.5], [1.0, 2.0, 3.0], [0.0, 0.0, 0.5]],
        colors: Some(vec![[10, 20, 30], [255, 255, 255], [0, 1, 2]]),
    };
    let h = Header {
        stamp: Time::from_ns(1_700_000_000_000_000_001),
        frame_id: "kinect2_ir_optical_frame".into(),
        seq: 0,
    };
    let p = dir.path().join("cloud.cdr");
    std::fs::write(&p, point_cloud2_msg(&cloud, h).encode(Wire::Cdr)).unwrap();
    let out = run_peer(
        &py,
        &script(),
        &[&"cdr", &"sensor_msgs/msg/PointCloud2", &p],
    );
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    assert_eq!(v["same_bytes"], true, "{v}");
    assert_eq!(v["frame_id"], "kinect2_ir_optical_frame");
    assert_eq!(
        (&v["height"], &v["width"], &v["point_step"], &v["row_step"]),
        (&1.into(), &3.into(), &16.into(), &48.into())
    );
    assert_eq!(
        (&v["is_dense"], &v["is_bigendian"]),
        (&true.into(), &false.into())
    );
    assert_eq!(
        v["fields"],
        serde_json::json!([
            ["x", 0, 7, 1],
            ["y", 4, 7, 1],
            ["z", 8, 7, 1],
            ["rgb", 12, 7, 1]
        ])
    );
    assert_eq!(
        v["points"],
        serde_json::json!([
            [0.25, -0.5, 1.5, 0x0a141e],
            [1.0, 2.0, 3.0, 0xffffff],
            [0.0, 0.0, 0.5, 0x000102]
        ])
    );
}

#[test]
fn sunlit_reads_what_rosbags_writes() {
    let Some(py) = peer_python(&["rosbags", "numpy"]) else {
        return;
    };
    let dir = TempDir::new("rosbags-write");
    let ros1 = dir.path().join("p.bag");
    let ros2 = dir.path().join("p2");
    run_peer(&py, &script(), &[&"write", &ros1, &ros2]);
    let mcap = std::fs::read_dir(&ros2)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "mcap"))
        .expect("rosbags wrote an .mcap");
    for p in [ros1, mcap] {
        let rec = Recording::open(&p).unwrap();
        assert!(
            rec.listing_warnings.is_empty(),
            "{:?}",
            rec.listing_warnings
        );
        assert_eq!(rec.stream(Stream::Depth).len(), 4);
        for (k, f) in rec.stream(Stream::Depth).iter().enumerate() {
            assert_eq!(f.timestamp_ns, 2_000_000_000 + k as u64 * 33_000_000);
            let StreamImage::Depth(d) = rec.load_one(Stream::Depth, &f.source).unwrap() else {
                panic!()
            };
            assert_eq!(
                d,
                Image::<DepthMm>::from_fn(6, 4, |x, y| (1000 + 100 * k + 10 * y + x) as u16)
            );
            let g = &rec.stream(Stream::Ir)[k];
            let StreamImage::Ir(ir) = rec.load_one(Stream::Ir, &g.source).unwrap() else {
                panic!()
            };
            assert_eq!(
                ir,
                Image::<Ir16>::from_fn(6, 4, |x, y| (50000 + k + 7 * y + x) as u16)
            );
            let c = &rec.stream(Stream::Color)[k];
            let StreamImage::Color(c) = rec.load_one(Stream::Color, &c.source).unwrap() else {
                panic!()
            };
            // bgr8 [x, y, k] becomes rgb [k, y, x]
            let want = Image::<Rgb8>::from_vec(
                5,
                3,
                (0..3)
                    .flat_map(|y| (0..5).flat_map(move |x| [k as u8, y as u8, x as u8]))
                    .collect(),
            )
            .unwrap();
            assert_eq!(c, want, "{}", p.display());
        }
        // the depth camera from CameraInfo (ROS 1 K / ROS 2 k); colour has no CameraInfo -> a clear error
        let e = rec
            .bag_calibration(SizeHint::default())
            .unwrap()
            .unwrap_err()
            .to_string();
        assert!(e.contains("/kinect2/hd/camera_info"), "{e}");
        let src = rec.bag().unwrap();
        let i = src.bag.messages_on("/kinect2/sd/camera_info")[0];
        let wire = src.bag.connection_of(i).wire.unwrap();
        let info = src
            .bag
            .with_message(i, |b| CameraInfoMsg::decode(b, wire))
            .unwrap()
            .unwrap();
        let m = camera_info_from_msg(&info).unwrap().model;
        assert_eq!(
            (m.intrinsics.fx, m.intrinsics.cx, m.distortion.k1),
            (5.0, 3.0, 0.1)
        );
    }
}
