//! `sunlit run` and `sunlit demo` end to end: a generated recording, damaged on purpose.

mod common;

use common::{generate, sunlit};
use std::path::Path;
use sunlit_testdata::TempDir;

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn run_on_a_damaged_recording_skips_and_counts() {
    let tmp = TempDir::new("cli-run");
    let rec = generate(tmp.path(), "2");
    let mut depth: Vec<_> = std::fs::read_dir(rec.join("depth"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    depth.sort();
    assert_eq!(depth.len(), 12);
    // one corrupt depth frame, one missing IR frame
    std::fs::write(&depth[3], b"\x89PNG\r\n\x1a\n truncated").unwrap();
    let ir_name = depth[5].file_name().unwrap().to_owned();
    std::fs::remove_file(rec.join("ir").join(ir_name)).unwrap();

    let run_dir = tmp.path().join("run");
    let o = sunlit(&[
        "run",
        rec.to_str().unwrap(),
        "--modality",
        "ir",
        "--out",
        run_dir.to_str().unwrap(),
        "--quiet",
        "--draw-every",
        "0",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&run_dir);
    assert_eq!(s["frames_planned"], 12);
    assert_eq!(s["frames_skipped"], 1, "{s}");
    assert!(
        s["skipped"][0]
            .as_str()
            .unwrap()
            .contains(depth[3].file_name().unwrap().to_str().unwrap()),
        "{s}"
    );
    assert_eq!(s["frames_processed"], 11);
    assert_eq!(s["warnings"]["no IR frame"], 1, "{s}");
    // people are kept, posters are rejected as too small (the cut-out) and too tall (the wall figure)
    assert!(s["kept"].as_u64().unwrap() >= 10, "{s}");
    assert!(s["rejected"]["too_small"].as_u64().unwrap() >= 5, "{s}");
    assert!(s["rejected"]["too_tall"].as_u64().unwrap() >= 5, "{s}");
    assert!(s["tracks"].as_u64().unwrap() >= 1, "{s}");
    let det_lines = std::fs::read_to_string(run_dir.join("detections.jsonl")).unwrap();
    assert_eq!(det_lines.lines().count(), 11);
    let tracks = std::fs::read_to_string(run_dir.join("tracks.txt")).unwrap();
    let first: Vec<&str> = tracks.lines().next().unwrap().split(',').collect();
    assert_eq!(first.len(), 10, "frame,id,x,y,w,h,conf,X,Y,Z");
    let follow = std::fs::read_to_string(run_dir.join("follow.csv")).unwrap();
    assert!(
        follow.lines().any(|l| l.contains(",following,")),
        "{follow}"
    );
}

#[test]
fn empty_or_missing_recording_is_a_clear_error() {
    let tmp = TempDir::new("cli-run-empty");
    let o = sunlit(&[
        "run",
        tmp.path().to_str().unwrap(),
        "--out",
        tmp.path().join("o").to_str().unwrap(),
        "--quiet",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no frames"), "{err}");
    let o = sunlit(&["run", tmp.path().join("nope").to_str().unwrap(), "--quiet"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope"));
}

#[test]
fn recording_without_calibration_names_what_is_missing() {
    let tmp = TempDir::new("cli-run-nocal");
    let rec = generate(tmp.path(), "1");
    std::fs::remove_file(rec.join("calibration.toml")).unwrap();
    let o = sunlit(&[
        "run",
        rec.to_str().unwrap(),
        "--out",
        tmp.path().join("r").to_str().unwrap(),
        "--quiet",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no calibration here"), "{err}");
    assert!(!tmp.path().join("r").join("summary.json").exists());
}
