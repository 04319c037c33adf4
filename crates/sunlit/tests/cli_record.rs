//! `sunlit record` end to end: re-recording a generated recording (then `sunlit run` finds the same people), the
//! synthetic live camera (limits, Ctrl-C), bad input, and — with feature `freenect2` built against the stand-in —
//! a Kinect v2 through the FFI path.

mod common;

use common::{generate, sunlit};
use std::path::{Path, PathBuf};
use sunlit_io::recording::{Recording, Stream};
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

fn fails(o: std::process::Output) -> String {
    assert!(
        !o.status.success(),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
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

fn run(rec: &Path, out: &Path) -> serde_json::Value {
    ok(sunlit(&[
        "run",
        s(rec),
        "--out",
        s(out),
        "--quiet",
        "--draw-every",
        "0",
    ]));
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

fn count(dir: &Path) -> usize {
    std::fs::read_dir(dir).map(|d| d.count()).unwrap_or(0)
}

#[test]
fn a_re_recorded_recording_gives_the_same_people() {
    let tmp = TempDir::new("cli-record-from");
    let rec = generate(tmp.path(), "2");
    let out = tmp.path().join("again");
    let msg = ok(sunlit(&["record", "--from", s(&rec), s(&out), "--quiet"]));
    assert!(
        msg.contains("26 frames") && msg.contains("color 13, depth 26, ir 26"),
        "{msg}"
    );
    assert!(out.join("calibration.toml").exists());
    let (a, b) = (tmp.path().join("run-a"), tmp.path().join("run-b"));
    let (sa, sb) = (run(&rec, &a), run(&out, &b));
    assert!(sa["kept"].as_u64().unwrap() >= 10, "{sa}");
    for k in [
        "frames_processed",
        "detections",
        "kept",
        "rejected",
        "tracks",
        "follow_states",
    ] {
        assert_eq!(sa[k], sb[k], "{k}");
    }
    assert_eq!(detections(&a), detections(&b));
    assert_eq!(
        std::fs::read_to_string(a.join("tracks.txt")).unwrap(),
        std::fs::read_to_string(b.join("tracks.txt")).unwrap()
    );

    // a subset of streams and frames
    let part = tmp.path().join("part");
    let msg = ok(sunlit(&[
        "record",
        "--from",
        s(&rec),
        s(&part),
        "--streams",
        "depth,ir",
        "--frames",
        "4",
        "--quiet",
    ]));
    assert!(
        msg.contains("4 frames") && msg.contains("color 0, depth 4, ir 4"),
        "{msg}"
    );
    assert_eq!(
        (count(&part.join("color")), count(&part.join("depth"))),
        (0, 4)
    );

    // re-timed: played at its own pace (2 fps), stamped with the wall clock
    let retimed = tmp.path().join("retimed");
    let before = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64;
    let t0 = std::time::Instant::now();
    ok(sunlit(&[
        "record",
        "--from",
        s(&rec),
        s(&retimed),
        "--retime",
        "--frames",
        "3",
        "--quiet",
    ]));
    assert!(t0.elapsed().as_millis() >= 1000, "paced at 2 fps");
    let r = Recording::open(&retimed).unwrap();
    let d = r.stream(Stream::Depth);
    assert_eq!(d.len(), 3);
    assert!(d[0].timestamp_ns >= before, "wall clock");
    assert_eq!(d[1].timestamp_ns - d[0].timestamp_ns, 500_000_000);
}

#[test]
fn bad_input_is_a_clear_error() {
    let tmp = TempDir::new("cli-record-bad");
    let rec = generate(tmp.path(), "1");
    // the output exists and is not empty: nothing is overwritten
    let e = fails(sunlit(&["record", "--from", s(&rec), s(&rec), "--quiet"]));
    assert!(e.contains(s(&rec)) && e.contains("not empty"), "{e}");
    // an output that cannot be created
    let file = tmp.path().join("plain-file");
    std::fs::write(&file, b"x").unwrap();
    let e = fails(sunlit(&[
        "record",
        "--from",
        s(&rec),
        s(&file.join("sub")),
        "--quiet",
    ]));
    assert!(e.contains("plain-file"), "{e}");
    // no source, an unknown device, a missing recording
    let out = tmp.path().join("o");
    let e = fails(sunlit(&["record", s(&out)]));
    assert!(e.contains("--from") || e.contains("--device"), "{e}");
    let e = fails(sunlit(&["record", "--device", "webcam", s(&out)]));
    assert!(e.contains("webcam"), "{e}");
    let e = fails(sunlit(&[
        "record",
        "--from",
        s(&tmp.path().join("nope")),
        s(&out),
    ]));
    assert!(e.contains("nope"), "{e}");
    let e = fails(sunlit(&[
        "record",
        "--device",
        "synthetic",
        "--frames",
        "0",
        s(&out),
    ]));
    assert!(e.contains("--frames"), "{e}");
    #[cfg(not(feature = "freenect2"))]
    {
        let e = fails(sunlit(&["record", "--device", "kinect2", s(&out)]));
        assert!(e.contains("--features freenect2"), "{e}");
    }
    assert!(!out.exists(), "a failed start leaves no folder");
}

#[test]
fn the_synthetic_camera_records_and_runs_live() {
    let tmp = TempDir::new("cli-record-synth");
    let out = tmp.path().join("live");
    let msg = ok(sunlit(&[
        "record",
        "--device",
        "synthetic",
        "--frames",
        "3",
        s(&out),
        "--quiet",
    ]));
    assert!(msg.contains("3 frames from synthetic camera"), "{msg}");
    let rec = Recording::open(&out).unwrap();
    let depth = rec.stream(Stream::Depth);
    assert_eq!((depth.len(), rec.stream(Stream::Color).len()), (3, 3));
    // stamped at 15 fps from the wall clock
    let step = depth[1].timestamp_ns - depth[0].timestamp_ns;
    assert!((66_000_000..67_000_000).contains(&step), "{step}");
    let cal = sunlit_io::calib::load_calibration(&out, Default::default()).unwrap();
    assert_eq!(cal.depth.width(), 512);
    let timed = tmp.path().join("timed");
    let msg = ok(sunlit(&[
        "record",
        "--device",
        "synthetic",
        "--seconds",
        "0.2",
        s(&timed),
        "--quiet",
    ]));
    assert!(count(&timed.join("depth")) >= 1, "{msg}");
    let e = fails(sunlit(&[
        "record",
        "--device",
        "synthetic",
        "--seconds",
        "nan",
        s(&timed),
    ]));
    assert!(e.contains("--seconds"), "{e}");

    // sunlit run straight from the camera
    let run_dir = tmp.path().join("run");
    ok(sunlit(&[
        "run",
        "--device",
        "synthetic",
        "--frames",
        "2",
        "--modality",
        "ir",
        "--out",
        s(&run_dir),
        "--quiet",
        "--draw-every",
        "0",
    ]));
    let sm: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(sm["frames_processed"], 2, "{sm}");
    assert_eq!(sm["recording"], "synthetic camera");
    let e = fails(sunlit(&["run", "--frames", "2", s(&out)]));
    assert!(e.contains("--device"), "{e}");
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_at_a_frame_boundary() {
    let tmp = TempDir::new("cli-record-ctrlc");
    let out = tmp.path().join("live");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_sunlit"))
        .args(["record", "--device", "synthetic", s(&out), "--quiet"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while count(&out.join("ir")) < 2 {
        assert!(t0.elapsed().as_secs() < 60, "no frames recorded");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let msg = ok(child.wait_with_output().unwrap());
    assert!(msg.contains("stopped by Ctrl-C"), "{msg}");
    // whole frames only: every stream has each timestamp, and no temporary file is left
    let names = |d: &str| -> Vec<PathBuf> {
        let mut v: Vec<PathBuf> = std::fs::read_dir(out.join(d))
            .unwrap()
            .map(|e| PathBuf::from(e.unwrap().file_name()))
            .collect();
        v.sort();
        v
    };
    let ir = names("ir");
    assert!(ir.len() >= 2);
    assert_eq!(names("depth"), ir);
    assert_eq!(names("color"), ir);
    assert!(
        ir.iter().all(|p| p.extension().is_some_and(|e| e == "png")),
        "{ir:?}"
    );
}

#[cfg(feature = "freenect2")]
#[test]
fn a_kinect2_records_through_libfreenect2() {
    if !sunlit_io::kinect2::BUILT_WITH_STANDIN {
        eprintln!("note: built against the real libfreenect2; this test needs the stand-in (SUNLIT_FREENECT2_STANDIN=1)");
        return;
    }
    let tmp = TempDir::new("cli-record-kinect2");
    let out = tmp.path().join("k2");
    let msg = ok(sunlit(&[
        "record",
        "--device",
        "kinect2",
        "--frames",
        "3",
        s(&out),
        "--quiet",
    ]));
    assert!(
        msg.contains("3 frames from Kinect v2 STANDIN00001"),
        "{msg}"
    );
    let rec = Recording::open(&out).unwrap();
    let (plans, _) = rec
        .pair(Stream::Depth, &[Stream::Ir, Stream::Color], 0)
        .unwrap();
    assert_eq!(plans.len(), 3);
    let f = rec.load(&plans[2]).unwrap();
    assert_eq!(f.color.unwrap().size(), (1920, 1080));
    assert_eq!(f.depth_mm.unwrap().get(3, 0), Some(0));
    assert_eq!(f.ir.unwrap().get(2, 0), Some(65535));
    let cal = sunlit_io::calib::load_calibration(&out, Default::default()).unwrap();
    assert_eq!(cal.depth.intrinsics.fx, 365.456);
    assert!((cal.color_from_depth.translation()[0] - 0.052).abs() < 1e-9);

    // no device, an unknown serial, a pipeline this libfreenect2 lacks: clear errors, no folder left
    let none = tmp.path().join("none");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_sunlit"))
        .args(["record", "--device", "kinect2", s(&none)])
        .env("SUNLIT_FREENECT2_STANDIN_DEVICES", "0")
        .output()
        .unwrap();
    let e = fails(o);
    assert!(e.contains("no Kinect v2 found"), "{e}");
    let e = fails(sunlit(&[
        "record",
        "--device",
        "kinect2",
        "--serial",
        "X1",
        s(&none),
    ]));
    assert!(e.contains("X1"), "{e}");
    let e = fails(sunlit(&[
        "record",
        "--device",
        "kinect2",
        "--pipeline",
        "cuda",
        s(&none),
    ]));
    assert!(e.contains("pipeline"), "{e}");
    assert!(!none.exists());
    // a device that stops delivering: what was recorded stays, and the exit is non-zero
    let stall = tmp.path().join("stall");
    let e = fails(sunlit(&[
        "record",
        "--device",
        "kinect2",
        "--serial",
        "STANDIN00002",
        "--device-timeout-ms",
        "300",
        s(&stall),
        "--quiet",
    ]));
    assert!(e.contains("stopped delivering"), "{e}");
    assert!(count(&stall.join("depth")) >= 1);
}
