//! Detection parity with the OpenCV goldens (hog_detect_reference.json): level-0 score maps, raw multi-scale
//! hits (groupThreshold 0, hitThreshold 0 and -1) and grouped results, colour and grey, both built-in models.
mod common;
use common::*;
use sunlit_hog::{Detector, DetectorSpec, Grouping, Model};

fn rects(v: &serde_json::Value) -> Vec<[f64; 4]> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let a = r.as_array().unwrap();
            [
                a[0].as_f64().unwrap(),
                a[1].as_f64().unwrap(),
                a[2].as_f64().unwrap(),
                a[3].as_f64().unwrap(),
            ]
        })
        .collect()
}

#[test]
fn detections_match_opencv_goldens() {
    let Some(dir) = sunlit_testdata::shared("data/opencv-reference") else {
        return;
    };
    let reference = json(&dir.join("hog_detect_reference.json"));
    let (mut raw, mut grouped) = (Tally::default(), Tally::default());
    let mut worst_map = 0f32;
    let mut maps = 0;
    for im in reference["images"].as_array().unwrap() {
        let name = im["image"].as_str().unwrap();
        let rgb = load_rgb(&dir.join(name));
        let gray = opencv_gray(&rgb);
        for run in im["runs"].as_array().unwrap() {
            let model = match run["model"].as_str().unwrap() {
                "default64x128" => Model::builtin("opencv-default").unwrap(),
                "daimler48x96" => Model::builtin("opencv-daimler").unwrap(),
                m => panic!("unknown model {m}"),
            };
            let bgr = run["input"] == "bgr";
            if let Some(file) = run["file"].as_str() {
                let det = Detector::new(model, DetectorSpec::default()).unwrap();
                let map = if bgr {
                    det.level_scores_rgb(&rgb, 0)
                } else {
                    det.level_scores_gray(&gray, 0)
                }
                .unwrap();
                assert_eq!(
                    (map.nx as u64, map.ny as u64),
                    (run["nx"].as_u64().unwrap(), run["ny"].as_u64().unwrap())
                );
                let golden = read_f32le(&dir.join(file));
                let d = max_abs_diff(&map.scores, &golden);
                eprintln!("{file}: level-0 score max |diff| {d:.2e}");
                worst_map = worst_map.max(d);
                maps += 1;
                continue;
            }
            let Some(gt) = run["groupThreshold"].as_u64() else {
                continue;
            };
            let grouping = if gt == 0 {
                Grouping::None
            } else {
                Grouping::OpenCv {
                    threshold: gt as usize,
                    eps: 0.2,
                }
            };
            let spec = DetectorSpec::builder()
                .hit_threshold(run["hitThreshold"].as_f64().unwrap())
                .grouping(grouping)
                .build()
                .unwrap();
            let det = Detector::new(model, spec).unwrap();
            let found = if bgr {
                det.detect_rgb(&rgb)
            } else {
                det.detect_gray(&gray)
            }
            .unwrap();
            let ours: Vec<[f64; 4]> = found.iter().map(|d| d.window.to_array()).collect();
            let theirs = rects(&run["rects"]);
            let m = match_boxes(&ours, &theirs, 0.9);
            eprintln!(
                "{name} {} {} thr {} group {gt}: matched {}/{} (ours {})",
                run["input"], run["model"], run["hitThreshold"], m.0, m.2, m.1
            );
            if gt == 0 {
                raw.add(m)
            } else {
                grouped.add(m)
            }
        }
    }
    assert_eq!(maps, 6);
    eprintln!("raw: {:.1}% matched, {:.1}% extra of {}; grouped: {:.1}% matched, {:.1}% extra of {}; worst score diff {worst_map:.2e}",
        100.0 * raw.recall(), 100.0 * raw.extra(), raw.theirs, 100.0 * grouped.recall(), 100.0 * grouped.extra(), grouped.theirs);
    assert!(
        worst_map <= 1e-3,
        "level-0 score map max |diff| {worst_map}"
    );
    assert!(
        raw.recall() >= 0.95 && raw.extra() <= 0.05,
        "raw hits: recall {} extra {}",
        raw.recall(),
        raw.extra()
    );
    assert!(
        grouped.recall() >= 0.95 && grouped.extra() <= 0.05,
        "grouped: recall {} extra {}",
        grouped.recall(),
        grouped.extra()
    );
}
