//! ROS bags end to end: the demo recording converted to ROS 2 MCAP and ROS 1 bags and back (bit-exact 16-bit
//! depth and IR), `sunlit run` on the bags giving the same people as on the folder, and damaged or wrong bags.

mod common;

use common::{generate, sunlit};
use std::path::{Path, PathBuf};
use sunlit_io::bag::{BagFormat, BagWriter, McapCompression};
use sunlit_io::image_io::{read_depth_mm, read_ir16};
use sunlit_io::ros::*;
use sunlit_testdata::TempDir;

fn ok(o: std::process::Output) -> String {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

fn run(rec: &Path, out: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "run",
        s(rec),
        "--out",
        s(out),
        "--quiet",
        "--draw-every",
        "0",
    ];
    args.extend_from_slice(extra);
    ok(sunlit(&args));
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// detections.jsonl without the wall-clock timings
fn detections(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("detections.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("timings_ms");
            v
        })
        .collect()
}

#[test]
fn bags_round_trip_bit_exactly_and_give_the_same_people() {
    let tmp = TempDir::new("cli-bags");
    let rec = generate(tmp.path(), "2");
    let folder_run = tmp.path().join("run-folder");
    let base = run(&rec, &folder_run, &[]);
    assert!(base["kept"].as_u64().unwrap() >= 10, "{base}");
    for (name, extra) in [
        ("r.mcap", &[][..]),
        ("z.mcap", &["--compression", "zstd"][..]),
        ("r.bag", &[][..]),
    ] {
        let bag = tmp.path().join(name);
        let mut args = vec!["convert", s(&rec), s(&bag), "--quiet"];
        args.extend_from_slice(extra);
        let out = ok(sunlit(&args));
        assert!(
            out.contains("65 images, 39 camera infos, 1 transforms"),
            "{out}"
        );
        // bag -> folder: every depth and IR frame bit-exact, same names (timestamps)
        let back = tmp.path().join(format!("back-{}", name.replace('.', "-")));
        ok(sunlit(&["convert", s(&bag), s(&back), "--quiet"]));
        for stream in ["depth", "ir"] {
            let (a, b) = (files(&rec.join(stream)), files(&back.join(stream)));
            assert_eq!(a.len(), 26);
            assert_eq!(
                a.iter().map(|p| p.file_name()).collect::<Vec<_>>(),
                b.iter().map(|p| p.file_name()).collect::<Vec<_>>()
            );
            for (x, y) in a.iter().zip(&b) {
                if stream == "depth" {
                    assert_eq!(read_depth_mm(x).unwrap(), read_depth_mm(y).unwrap());
                } else {
                    assert_eq!(read_ir16(x).unwrap(), read_ir16(y).unwrap());
                }
            }
        }
        assert_eq!(files(&back.join("color")).len(), 13);
        // the calibration came back through CameraInfo + /tf_static
        let cal = std::fs::read_to_string(back.join("calibration.toml")).unwrap();
        assert!(
            cal.contains("fx = 365.0") && cal.contains("translation_m = [-0.052"),
            "{cal}"
        );
        // sunlit run on the bag (calibration from the bag): the same people as on the folder
        let bag_run = tmp.path().join(format!("run-{name}"));
        let sb = run(&bag, &bag_run, &[]);
        for k in [
            "frames_processed",
            "detections",
            "kept",
            "rejected",
            "tracks",
            "follow_states",
        ] {
            assert_eq!(sb[k], base[k], "{name}: {k}");
        }
        for f in ["tracks.txt", "follow.csv"] {
            assert_eq!(
                std::fs::read_to_string(bag_run.join(f)).unwrap(),
                std::fs::read_to_string(folder_run.join(f)).unwrap(),
                "{name}: {f}"
            );
        }
        assert_eq!(detections(&bag_run), detections(&folder_run), "{name}");
    }
}

fn image(t: u64, w: u32, h: u32, enc: &str, bpp: u32) -> ImageMsg<'static> {
    ImageMsg {
        header: Header {
            stamp: Time::from_ns(t),
            frame_id: "ir".into(),
            seq: 0,
        },
        height: h,
        width: w,
        encoding: enc.into(),
        is_bigendian: false,
        step: w * bpp,
        data: vec![7u8; (w * h * bpp) as usize].into(),
    }
}

#[test]
fn bad_bags_are_clear_errors_or_counted_skips() {
    let tmp = TempDir::new("cli-bags-bad");
    let out = tmp.path().join("out");
    // unknown encoding on every frame: nothing can be processed -> error naming the encoding
    let p = tmp.path().join("yuv.mcap");
    let mut w = BagWriter::create(&p, BagFormat::Mcap, McapCompression::None).unwrap();
    for k in 0..3u64 {
        let m = image(1_000_000_000 + k, 8, 6, "yuv422", 2);
        w.write(
            "/kinect2/sd/image_depth_rect",
            MsgKind::Image,
            k,
            &m.encode(w.wire()),
        )
        .unwrap();
    }
    w.finish().unwrap();
    let o = sunlit(&[
        "run",
        s(&p),
        "--out",
        s(&out),
        "--quiet",
        "--calib",
        "/nonexistent",
    ]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("yuv422") || e.contains("decoded"), "{e}");

    // a CameraInfo that disagrees with the image size
    let p = tmp.path().join("info.bag");
    let mut w = BagWriter::create(&p, BagFormat::Ros1, McapCompression::None).unwrap();
    let cam = sunlit_camera::CameraModel::new(
        sunlit_camera::Intrinsics::new(640, 480, 500.0, 500.0, 320.0, 240.0).unwrap(),
        Default::default(),
    );
    for k in 0..3u64 {
        let t = 1_000_000_000 + k * 66_000_000;
        let m = image(t, 512, 424, "16UC1", 2);
        w.write(
            "/kinect2/sd/image_depth_rect",
            MsgKind::Image,
            t,
            &m.encode(w.wire()),
        )
        .unwrap();
        w.write(
            "/kinect2/sd/image_ir_rect",
            MsgKind::Image,
            t,
            &m.encode(w.wire()),
        )
        .unwrap();
        let info = camera_info_msg(&cam, m.header.clone());
        w.write(
            "/kinect2/sd/camera_info",
            MsgKind::CameraInfo,
            t,
            &info.encode(w.wire()),
        )
        .unwrap();
    }
    w.finish().unwrap();
    let o = sunlit(&[
        "run",
        s(&p),
        "--out",
        s(&out),
        "--quiet",
        "--modality",
        "ir",
    ]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("640x480") && e.contains("512x424") && e.contains("/kinect2/sd/camera_info"),
        "{e}"
    );

    // a topic of the wrong type
    let o = sunlit(&[
        "run",
        s(&p),
        "--out",
        s(&out),
        "--depth-topic",
        "/kinect2/sd/camera_info",
    ]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("sensor_msgs/CameraInfo") && e.contains("expected sensor_msgs/Image"),
        "{e}"
    );
    // a topic that is not there names the ones that are
    let o = sunlit(&["run", s(&p), "--out", s(&out), "--depth-topic", "/nope"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("/kinect2/sd/image_ir_rect"),
        "{e}"
    );

    // a truncated bag: converts what is there, says what was lost
    let rec = generate(tmp.path(), "2");
    let full = tmp.path().join("full.bag");
    ok(sunlit(&["convert", s(&rec), s(&full), "--quiet"]));
    let bytes = std::fs::read(&full).unwrap();
    let cut = tmp.path().join("cut.bag");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let back = tmp.path().join("cut-back");
    let o = sunlit(&["convert", s(&cut), s(&back), "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("truncated"), "{e}");
    let n = files(&back.join("depth")).len();
    assert!(n > 2 && n < 26, "{n}");
}
