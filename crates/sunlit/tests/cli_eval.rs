//! `sunlit eval` end to end: the paper table on stdout, reports and plots in --out, errors naming file and line.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

struct Dir(PathBuf);
impl Dir {
    fn new(tag: &str) -> Dir {
        let d = std::env::temp_dir().join(format!("sunlit-cli-eval-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Dir(d)
    }
    fn file(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}
impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn sunlit(args: &[&Path]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sunlit"))
        .arg("eval")
        .args(args)
        .output()
        .unwrap()
}

fn p(s: &str) -> &Path {
    Path::new(s)
}

const GT: &str = r#"{"frame":1,"condition":"dark","illuminance_lux":2,"boxes":[{"box":[0,0,40,100],"id":1}]}
{"frame":2,"condition":"dark","illuminance_lux":2,"boxes":[{"box":[0,0,40,100],"id":1}]}
{"frame":3,"condition":"direct","illuminance_lux":90000,"boxes":[{"box":[0,0,40,100],"id":1}]}
{"frame":4,"condition":"direct","illuminance_lux":90000}
"#;

fn run_line(frame: u32, modality: &str, boxes: &[[f64; 4]]) -> String {
    let d: Vec<String> = boxes
        .iter()
        .map(|b| format!(r#"{{"window":{b:?},"box":{b:?},"score":1.0,"modality":"{modality}","kept":true,"reject_reason":null,"track_id":null}}"#))
        .collect();
    format!(
        r#"{{"frame":{frame},"timestamp_ns":{frame}000,"modality":"{modality}","lighting":{{}},"detections":[{}]}}"#,
        d.join(",")
    ) + "\n"
}

#[test]
fn colour_and_ir_table_reports_and_plots() {
    let dir = Dir::new("ok");
    let gt = dir.file("gt.jsonl", GT);
    let person = [0.0, 0.0, 40.0, 100.0];
    // colour: misses both dark frames, finds the person in the sun; IR: finds all, false alarm in frame 4
    let color: String = [
        run_line(1, "color", &[]),
        run_line(2, "color", &[]),
        run_line(3, "color", &[person]),
        run_line(4, "color", &[]),
    ]
    .concat();
    let ir: String = [
        run_line(1, "ir", &[person]),
        run_line(2, "ir", &[person]),
        run_line(3, "ir", &[person]),
        run_line(4, "ir", &[[300.0, 0.0, 40.0, 100.0]]),
    ]
    .concat();
    let c = dir.file("color.jsonl", &color);
    let i = dir.file("ir.jsonl", &ir);
    let out = dir.0.join("out");
    let o = sunlit(&[
        p("--gt"),
        &gt,
        p("--pred-color"),
        &c,
        p("--pred-ir"),
        &i,
        p("--out"),
        &out,
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(
        lines[0].contains("ratio color / ir")
            && lines[0].contains("F1 color / ir")
            && lines[0].contains("lux"),
        "{stdout}"
    );
    // dark: colour ratio 0, IR 1; F1 colour 0 (2 misses), IR 1
    let cells = |l: &str| {
        l.split("  ")
            .map(str::trim)
            .filter(|c| !c.is_empty())
            .map(String::from)
            .collect::<Vec<_>>()
    };
    assert_eq!(
        cells(lines[1]),
        ["dark", "2", "2", "0.000 / 1.000", "0.000 / 1.000"],
        "{stdout}"
    );
    // direct: colour 2/2 frames, IR 1/2 (false alarm); F1 colour 1, IR 2/3
    assert_eq!(
        cells(lines[2]),
        ["direct", "90000", "2", "1.000 / 0.500", "1.000 / 0.667"],
        "{stdout}"
    );
    // overall: colour 2 of 4 frames, IR 3 of 4; F1 colour 2/4, IR 6/7
    assert_eq!(
        cells(lines[3]),
        ["overall", "–", "4", "0.500 / 0.750", "0.500 / 0.857"],
        "{stdout}"
    );
    for f in [
        "report.md",
        "report.json",
        "conditions.svg",
        "conditions.png",
        "pr.svg",
        "pr.png",
        "mr_fppi.svg",
        "mr_fppi.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(j["labels"], serde_json::json!(["color", "ir"]));
    assert_eq!(j["conditions"][1]["counts"][1]["ratio"], 0.5);
    assert_eq!(j["sets"][0]["overall"]["fn"], 2);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("| dark | 2 | 2 | 0.000 / 1.000 | 0.000 / 1.000 |"),
        "{md}"
    );
    assert_eq!(&std::fs::read(out.join("pr.png")).unwrap()[..4], b"\x89PNG");
    // no temporary files left behind
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 8);
}

#[test]
fn mot_ground_truth_with_tracks_and_conditions() {
    let dir = Dir::new("mot");
    let gt = dir.file(
        "gt.txt",
        "1,1,0,0,40,100,1,1,1\n2,1,2,0,40,100,1,1,1\n3,1,4,0,40,100,1,1,1\n",
    );
    let tracks = dir.file("tracks.txt", "1,7,0,0,40,100,0.9,1,0,4\n2,7,2,0,40,100,0.9,1,0,4\n3,8,4,0,40,100,0.9,1,0,4\n5,8,4,0,40,100,0.2,1,0,4\n");
    let cond = dir.file("cond.txt", "1-3 diffuse 5000\n4-5 dark 1\n");
    let o = sunlit(&[
        p("--gt"),
        &gt,
        p("--pred"),
        &tracks,
        p("--conditions"),
        &cond,
        p("--iou"),
        p("0.5"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    // tracks.txt: label from the file stem; one switch (7 → 8) and one false alarm over 3 objects:
    // MOTA 1 - 2/3; identities 1↔7 for 2 frames: IDF1 = 2·2 / (3 + 4)
    assert!(stdout.contains("tracks: TP 3 FP 1 FN 0"), "{stdout}");
    assert!(
        stdout.contains("MOTA 0.333") && stdout.contains("IDF1 0.571") && stdout.contains("IDsw 1"),
        "{stdout}"
    );
    // frame 5 is empty in the MOT file but exists through the conditions file; its false alarm spoils it
    assert!(
        stdout
            .lines()
            .any(|l| l.starts_with("dark") && l.contains("0.500")),
        "{stdout}"
    );
}

#[test]
fn bad_input_names_file_and_line_and_writes_nothing() {
    let dir = Dir::new("bad");
    let gt = dir.file("gt.txt", "1,1,0,0,40,100\n2,1,0,0,40,-5\n");
    let pred = dir.file("pred.txt", "1,1,0,0,40,100,1\n");
    let out = dir.0.join("out");
    let o = sunlit(&[p("--gt"), &gt, p("--pred"), &pred, p("--out"), &out]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("gt.txt") && err.contains("line 2") && err.contains("-5"),
        "{err}"
    );
    assert!(!out.exists());

    // a prediction for a frame the ground truth does not have
    let gt = dir.file("gt2.txt", "1,1,0,0,40,100\n2,1,0,0,40,100\n");
    let pred = dir.file("pred2.txt", "1,1,0,0,40,100,1\n9,1,0,0,40,100,1\n");
    let o = sunlit(&[p("--gt"), &gt, p("--pred"), &pred]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("pred2.txt") && err.contains("line 2") && err.contains("frame 9"),
        "{err}"
    );

    // malformed line in a JSON prediction file
    let pred = dir.file(
        "pred3.jsonl",
        "{\"frame\":1,\"detections\":[]}\n{\"frame\":2,\"detections\":[}\n",
    );
    let o = sunlit(&[p("--gt"), &gt, p("--pred"), &pred]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("pred3.jsonl") && err.contains("line 2"),
        "{err}"
    );

    // bad options
    let o = sunlit(&[p("--gt"), &gt, p("--pred"), &pred, p("--iou"), p("1.5")]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("iou"));
    let o = sunlit(&[
        p("--gt"),
        &gt,
        p("--pred"),
        &pred,
        p("--match"),
        p("middle"),
    ]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("box"));
}
