//! `sunlit run --rerun FILE.rrd` (feature `rerun`): the log is read back with Rerun's own decoder and must hold
//! every stage's entities on every processed frame, and the people the run wrote to `tracks.txt`.
#![cfg(feature = "rerun")]

mod common;

use common::{generate, sunlit};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};
use std::collections::{BTreeMap, BTreeSet};
use sunlit_testdata::TempDir;

#[test]
fn run_logs_every_stage_to_an_rrd_file() {
    let tmp = TempDir::new("cli-rerun");
    let rec = generate(tmp.path(), "2");
    let run_dir = tmp.path().join("run");
    let rrd = tmp.path().join("run.rrd");
    let o = sunlit(&[
        "run",
        rec.to_str().unwrap(),
        "--modality",
        "both",
        "--out",
        run_dir.to_str().unwrap(),
        "--quiet",
        "--draw-every",
        "0",
        "--rerun",
        rrd.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    // Entity -> frames (on the `frame` timeline) it was logged at.
    let mut frames: BTreeMap<String, BTreeSet<i64>> = BTreeMap::new();
    let reader = std::io::BufReader::new(std::fs::File::open(&rrd).unwrap());
    for msg in DecoderApp::decode_eager(reader).expect("an rrd file") {
        let LogMsg::ArrowMsg(_, arrow) = msg.expect("decodes") else {
            continue;
        };
        let chunk = Chunk::from_arrow_msg(&arrow).expect("a chunk");
        let entry = frames.entry(chunk.entity_path().to_string()).or_default();
        if let Some(tl) = chunk.timelines().get(&"frame".into()) {
            entry.extend(tl.times_raw().iter().copied());
        }
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run_dir.join("summary.json")).unwrap())
            .unwrap();
    let processed = summary["frames_processed"].as_u64().unwrap() as usize;
    assert!(processed >= 10, "{processed}");
    for e in [
        "/world/tof/depth",
        "/world/tof/ir",
        "/world/cloud",
        "/world/people",
        "/follow/status",
    ] {
        let n = frames.get(e).map_or(0, |f| f.len());
        assert_eq!(
            n,
            processed,
            "{e} logged on {n} of {processed} frames; entities: {:?}",
            frames.keys()
        );
    }
    for e in [
        "/world/tof",
        "/world/color",
        "/world/color/image",
        "/world/tof/detections",
    ] {
        assert!(
            frames.contains_key(e),
            "{e} missing; entities: {:?}",
            frames.keys()
        );
    }
    // The frames with confirmed tracks in tracks.txt are frames the viewer got people on.
    let tracks = std::fs::read_to_string(run_dir.join("tracks.txt")).unwrap();
    let with_tracks: BTreeSet<i64> = tracks
        .lines()
        .filter_map(|l| l.split(',').next()?.parse().ok())
        .collect();
    assert!(!with_tracks.is_empty());
    assert!(with_tracks.is_subset(&frames["/world/people"]));
}

#[test]
fn an_unwritable_rrd_path_is_a_clear_error() {
    let tmp = TempDir::new("cli-rerun-bad");
    let rec = generate(tmp.path(), "2");
    let blocker = tmp.path().join("file");
    std::fs::write(&blocker, b"x").unwrap();
    let rrd = blocker.join("run.rrd");
    let o = sunlit(&[
        "run",
        rec.to_str().unwrap(),
        "--out",
        tmp.path().join("run").to_str().unwrap(),
        "--quiet",
        "--rerun",
        rrd.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("run.rrd") || err.contains("file"), "{err}");
    assert!(!o.status.success() && !err.contains("panicked"), "{err}");
}
