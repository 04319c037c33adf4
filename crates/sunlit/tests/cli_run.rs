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
    assert_eq!(depth.len(), 26, "13 s at 2 fps");
    // one corrupt depth frame, one missing IR frame
    std::fs::write(&depth[3], b"\x89PNG\r\n\x1a\n truncated").unwrap();
    let ir_name = depth[5].file_name().unwrap().to_owned();
    std::fs::remove_file(rec.join("ir").join(ir_name)).unwrap();

    let run_dir = tmp.path().join("run");
    // the whole IR pyramid, so the posters are detected and the depth filter has something to reject
    let o = sunlit(&[
        "run",
        rec.to_str().unwrap(),
        "--modality",
        "ir",
        "--hog-search",
        "all",
        "--out",
        run_dir.to_str().unwrap(),
        "--quiet",
        "--draw-every",
        "0",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&run_dir);
    assert_eq!(s["frames_planned"], 26);
    assert_eq!(s["frames_skipped"], 1, "{s}");
    assert!(
        s["skipped"][0]
            .as_str()
            .unwrap()
            .contains(depth[3].file_name().unwrap().to_str().unwrap()),
        "{s}"
    );
    assert_eq!(s["frames_processed"], 25);
    assert_eq!(s["warnings"]["no IR frame"], 1, "{s}");
    // people are kept, posters are rejected as too small (the cut-out) and too tall (the wall figure)
    assert!(s["kept_by_modality"]["ir"].as_u64().unwrap() >= 10, "{s}");
    // depth detection is on by default: it ran on every frame (the one without IR too) and found people in most
    assert_eq!(s["depth_statuses"]["ok"], 25, "{s}");
    assert!(
        s["kept_by_modality"]["depth"].as_u64().unwrap() >= 25,
        "{s}"
    );
    assert!(s["rejected"]["too_small"].as_u64().unwrap() >= 5, "{s}");
    assert!(s["rejected"]["too_tall"].as_u64().unwrap() >= 5, "{s}");
    assert!(s["tracks"].as_u64().unwrap() >= 1, "{s}");
    let det_lines = std::fs::read_to_string(run_dir.join("detections.jsonl")).unwrap();
    assert_eq!(det_lines.lines().count(), 25);
    let tracks = std::fs::read_to_string(run_dir.join("tracks.txt")).unwrap();
    let first: Vec<&str> = tracks.lines().next().unwrap().split(',').collect();
    assert_eq!(first.len(), 10, "frame,id,x,y,w,h,conf,X,Y,Z");
    let follow = std::fs::read_to_string(run_dir.join("follow.csv")).unwrap();
    assert!(
        follow.lines().any(|l| l.contains(",following,")),
        "{follow}"
    );
}

/// Kept detections of `modality` in a `detections.jsonl`.
fn kept_of(lines: &str, modality: &str) -> u64 {
    lines
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .map(|r| {
            r["detections"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|d| d["modality"] == modality && d["kept"] == true)
                .count() as u64
        })
        .sum()
}

#[test]
fn depth_detections_are_scored_apart_by_eval() {
    let tmp = TempDir::new("cli-run-depth");
    let rec = generate(tmp.path(), "2");
    let run_dir = tmp.path().join("run");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    // the whole IR pyramid beside depth detection, so the file holds both detectors' detections
    let o = sunlit(&[
        "run",
        &s(&rec),
        "--modality",
        "ir",
        "--hog-search",
        "all",
        "--out",
        &s(&run_dir),
        "--quiet",
        "--draw-every",
        "0",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dets = run_dir.join("detections.jsonl");
    let lines = std::fs::read_to_string(&dets).unwrap();
    let first: serde_json::Value = serde_json::from_str(lines.lines().next().unwrap()).unwrap();
    assert_eq!(first["depth_status"], "ok", "{first}");
    let d = first["detections"]
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["modality"] == "depth")
        .expect("a depth detection in the first frame");
    assert!(
        d["depth"]["confirmed_by"].is_array() && d["depth"]["range_m"].is_f64(),
        "{d}"
    );
    let (ir, depth) = (kept_of(&lines, "ir"), kept_of(&lines, "depth"));
    assert!(ir > 10 && depth > 25, "{ir} {depth}");

    // IR and depth detections share the depth grid of gt_ir.txt; --modality scores each apart, exactly as a file
    // holding only that modality's detections is scored
    let only = |m: &str| {
        let path = tmp.path().join(format!("only-{m}.jsonl"));
        let text: String = lines
            .lines()
            .map(|l| {
                let mut r: serde_json::Value = serde_json::from_str(l).unwrap();
                r["detections"]
                    .as_array_mut()
                    .unwrap()
                    .retain(|d| d["modality"] == m);
                r.to_string() + "\n"
            })
            .collect();
        std::fs::write(&path, text).unwrap();
        path
    };
    let (only_ir, only_depth) = (only("ir"), only("depth"));
    let ev = tmp.path().join("eval");
    let o = sunlit(&[
        "eval",
        "--gt",
        &s(&rec.join("gt_ir.txt")),
        "--pred",
        &s(&dets),
        "--modality",
        "ir",
        "--pred",
        &s(&dets),
        "--modality",
        "depth",
        "--pred",
        &s(&dets),
        "--pred",
        &s(&only_ir),
        "--pred",
        &s(&only_depth),
        "--out",
        &s(&ev),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ev.join("report.json")).unwrap()).unwrap();
    assert_eq!(j["labels"][0], "ir", "{}", j["labels"]);
    assert_eq!(j["labels"][1], "depth", "{}", j["labels"]);
    let scored = |k: usize| {
        let o = &j["sets"][k]["overall"];
        (o["tp"].as_u64().unwrap() + o["fp"].as_u64().unwrap(), o)
    };
    assert_eq!(scored(0).1, scored(3).1);
    assert_eq!(scored(1).1, scored(4).1);
    // the unfiltered file mixes both detectors' boxes: more predictions than either
    assert!(scored(2).0 > scored(0).0.max(scored(1).0));
    // depth finds the worker at 1.0-1.5 m, whom no HOG window fits
    let recall = |k: usize| {
        let o = scored(k).1;
        o["tp"].as_f64().unwrap() / (o["tp"].as_f64().unwrap() + o["fn"].as_f64().unwrap())
    };
    assert!(recall(1) > recall(0) + 0.2, "{} {}", recall(1), recall(0));

    // tracks.txt names no modality: asking for one is an error that says so
    let o = sunlit(&[
        "eval",
        "--gt",
        &s(&rec.join("gt_ir.txt")),
        "--pred",
        &s(&run_dir.join("tracks.txt")),
        "--modality",
        "depth",
    ]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("modality") && e.contains("tracks.txt"), "{e}");

    // by default full-image IR HOG looks only for people beyond the depth range, which no IR level can see
    // on this grid: the same people in depth, no full-image IR detection
    let fast = tmp.path().join("fast");
    let o = sunlit(&[
        "run",
        &s(&rec),
        "--modality",
        "ir",
        "--out",
        &s(&fast),
        "--quiet",
        "--draw-every",
        "0",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fast_lines = std::fs::read_to_string(fast.join("detections.jsonl")).unwrap();
    assert_eq!(kept_of(&fast_lines, "ir"), 0);
    assert_eq!(kept_of(&fast_lines, "depth"), depth);

    // --depth-detect off: today's path, no depth detection at all
    let off = tmp.path().join("off");
    let o = sunlit(&[
        "run",
        &s(&rec),
        "--modality",
        "ir",
        "--depth-detect",
        "off",
        "--out",
        &s(&off),
        "--quiet",
        "--draw-every",
        "0",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let off_lines = std::fs::read_to_string(off.join("detections.jsonl")).unwrap();
    assert_eq!(kept_of(&off_lines, "depth"), 0);
    assert_eq!(kept_of(&off_lines, "ir"), ir);
    assert!(summary(&off).get("depth_statuses").is_none());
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

/// `--out` is one transaction: an older run's folder is replaced whole (no stale frames beside new ones), a folder
/// holding a file Sunlit did not write is refused before any work and left as it was, and an output inside the
/// input recording is refused.
#[test]
fn outputs_replace_an_older_run_whole_and_never_a_users_files() {
    let tmp = TempDir::new("cli-run-out");
    let rec = generate(tmp.path(), "5");
    let out = tmp.path().join("out");
    let s = |p: &Path| p.to_str().unwrap().to_owned();
    let run = |extra: &[&str]| {
        let mut args = vec![
            "run".to_owned(),
            s(&rec),
            "--out".into(),
            s(&out),
            "--quiet".into(),
        ];
        args.extend(extra.iter().map(|a| a.to_string()));
        sunlit(&args.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let o = run(&["--draw-every", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let frames = std::fs::read_dir(out.join("frames")).unwrap().count();
    assert!(frames > 1, "{frames}");
    // a second run without pictures: the older run's pictures go with it
    let o = run(&["--draw-every", "0"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.join("frames").exists());
    assert!(summary(&out)["frames_processed"].as_u64().unwrap() > 0);
    // a user's file in the folder: refused, naming it, and nothing there changes
    std::fs::write(out.join("notes.md"), "mine").unwrap();
    let before = std::fs::read(out.join("detections.jsonl")).unwrap();
    let o = run(&[]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("notes.md"), "{e}");
    assert_eq!(std::fs::read(out.join("detections.jsonl")).unwrap(), before);
    assert!(out.join("notes.md").exists());
    // inside the input
    let inside = rec.join("out");
    let o = sunlit(&["run", &s(&rec), "--out", &s(&inside), "--quiet"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("inside the input"), "{e}");
    assert!(!inside.exists());
    // nothing staged is left beside the outputs
    let left: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("partial") || n.contains(".old"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

/// Ctrl-C ends `sunlit run` at a frame boundary: exit 0, every output line whole, and a `summary.json` that says
/// the run was interrupted.
#[cfg(unix)]
#[test]
fn ctrl_c_ends_a_run_with_whole_lines_and_an_interrupted_summary() {
    let tmp = TempDir::new("cli-run-int");
    let rec = generate(tmp.path(), "5");
    // a long recording: the demo's frames (named by their timestamps) listed 40 times over in a frames.csv
    let mut rows: Vec<(String, u64, String)> = Vec::new();
    for stream in ["depth", "ir", "color"] {
        for e in std::fs::read_dir(rec.join(stream)).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            let t: u64 = name.split('.').next().unwrap().parse().unwrap();
            rows.push((stream.into(), t, format!("{stream}/{name}")));
        }
    }
    let span = rows.iter().map(|r| r.1).max().unwrap() + 200_000_000;
    let mut long = String::from("stream,timestamp_ns,file\n");
    for k in 0..40u64 {
        for (stream, t, file) in &rows {
            long.push_str(&format!("{stream},{},{file}\n", t + k * span));
        }
    }
    std::fs::write(rec.join("frames.csv"), long).unwrap();
    let out = tmp.path().join("out");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_sunlit"))
        .args([
            "run",
            rec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // interrupt once it is writing (the staging folder holds lines)
    let started = std::time::Instant::now();
    let staged_lines = || {
        std::fs::read_dir(tmp.path())
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains("partial"))
            .any(|e| std::fs::metadata(e.path().join("follow.csv")).is_ok_and(|m| m.len() > 200))
    };
    while !staged_lines() {
        assert!(
            started.elapsed().as_secs() < 120,
            "the run never started writing"
        );
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    // SAFETY: kill() with a child's pid and SIGINT has no memory effects here.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGINT);
    }
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out);
    assert_eq!(s["interrupted"], true, "{s}");
    let done = s["frames_processed"].as_u64().unwrap();
    assert!(
        done > 0 && done < s["frames_planned"].as_u64().unwrap(),
        "{s}"
    );
    let jsonl = std::fs::read_to_string(out.join("detections.jsonl")).unwrap();
    assert!(jsonl.ends_with('\n'));
    for line in jsonl.lines() {
        serde_json::from_str::<serde_json::Value>(line).unwrap();
    }
    assert_eq!(jsonl.lines().count() as u64, done);
    let follow = std::fs::read_to_string(out.join("follow.csv")).unwrap();
    assert!(follow.ends_with('\n'));
    assert_eq!(follow.lines().count() as u64, done + 1);
}

/// README's first command, whole: `sunlit demo` into a fresh folder (its `run/` does not exist yet) generates the
/// recording, runs every configuration and writes the scores. Once failed on a fresh clone: the runs' outputs are
/// staged beside their folder, whose parent the demo had not made.
#[test]
fn the_demo_runs_whole_into_a_fresh_folder() {
    let tmp = TempDir::new("cli-demo-fresh");
    let out = tmp.path().join("fresh").join("demo");
    let o = sunlit(&[
        "demo",
        "--out",
        out.to_str().unwrap(),
        "--fps",
        "5",
        "--color-size",
        "480x270",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let scores: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("run/scores.json")).unwrap()).unwrap();
    assert!(
        scores.as_object().is_some_and(|m| !m.is_empty()),
        "{scores}"
    );
    assert!(out.join("run/both/tracks.txt").is_file());
}

/// `sunlit demo` again over its own recording replaces it whole; over a folder holding the user's files it stops
/// before writing anything, and their files stay.
#[test]
fn the_demo_replaces_its_own_recording_and_refuses_anyone_elses() {
    let tmp = TempDir::new("cli-demo-again");
    let out = tmp.path().join("demo");
    let gen = |out: &std::path::Path| {
        sunlit(&[
            "demo",
            "--out",
            out.to_str().unwrap(),
            "--fps",
            "2",
            "--color-size",
            "320x180",
            "--generate-only",
        ])
    };
    let o = gen(&out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec = out.join("recording");
    let first = std::fs::read_dir(rec.join("depth")).unwrap().count();
    assert!(first > 0 && rec.join("calibration.toml").is_file());
    let o = gen(&out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read_dir(rec.join("depth")).unwrap().count(), first);
    // no staging folder is left beside it
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, ["recording"], "{left:?}");

    std::fs::write(rec.join("notes.txt"), "mine").unwrap();
    let o = gen(&out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("notes.txt") && err.contains("did not write"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(rec.join("notes.txt")).unwrap(),
        "mine"
    );
    assert_eq!(std::fs::read_dir(rec.join("depth")).unwrap().count(), first);
}
