//! Every parser on a sample file (numbers checked), bad input with line numbers, and a stable fuzz pass.

use sunlit_core::BBox;
use sunlit_eval::annotations::*;
use sunlit_eval::EvalError;

const MOT: &str = include_str!("data/mot_gt.txt");
const CVML: &str = include_str!("data/cvml.xml");
const SUNLIT: &str = include_str!("data/sunlit_gt.jsonl");
const DETECT: &str = include_str!("data/detect.jsonl");
const RUN: &str = include_str!("data/run_detections.jsonl");
const TRACKS: &str = include_str!("data/tracks.txt");
const CONDITIONS: &str = include_str!("data/conditions.txt");

#[test]
fn mot_gt_sample() {
    let gt = parse_ground_truth(MOT).unwrap();
    assert_eq!(gt.format, GtFormat::Mot);
    // frames 1..4 with frame 3 implied empty
    assert_eq!(
        gt.frames.iter().map(|f| f.frame).collect::<Vec<_>>(),
        [Some(1), Some(2), Some(3), Some(4)]
    );
    let f1 = &gt.frames[0];
    assert_eq!(f1.boxes.len(), 3);
    assert_eq!(f1.boxes[0].bbox, BBox::new(100.0, 50.0, 40.0, 100.0));
    assert_eq!((f1.boxes[0].id, f1.boxes[0].ignore), (Some(1), false));
    assert!(f1.boxes[2].ignore, "conf 0 is an ignore box");
    let f2 = &gt.frames[1];
    assert_eq!(f2.boxes.len(), 2, "class 3 (car) dropped");
    assert!(
        f2.boxes[1].ignore,
        "class 7 (static person) is an ignore box"
    );
    assert!(gt.frames[2].boxes.is_empty() && gt.frames[2].line == 0);
    assert_eq!(gt.frames[3].line, 7);
}

#[test]
fn cvml_sample() {
    let gt = parse_ground_truth(CVML).unwrap();
    assert_eq!(gt.format, GtFormat::Cvml);
    assert_eq!(gt.frames.len(), 3);
    assert_eq!(gt.frames[0].frame, Some(0));
    assert_eq!(gt.frames[0].line, 4);
    // centre (120, 100), 40 x 100 → top-left (100, 50)
    assert_eq!(
        gt.frames[0].boxes[0].bbox,
        BBox::new(100.0, 50.0, 40.0, 100.0)
    );
    assert_eq!(
        gt.frames[0].boxes[1].bbox,
        BBox::new(301.5, 62.0, 38.0, 96.0)
    );
    assert_eq!(gt.frames[0].boxes[1].id, Some(1));
    assert!(gt.frames[1].boxes.is_empty());
    assert_eq!(gt.frames[2].boxes[0].bbox.x, 106.0);
}

#[test]
fn sunlit_gt_sample() {
    let gt = parse_ground_truth(SUNLIT).unwrap();
    assert_eq!(gt.format, GtFormat::Sunlit);
    let f = &gt.frames[0];
    assert_eq!(
        (f.frame, f.image.as_deref(), f.condition.as_deref()),
        (Some(1), Some("seq/frame_0001.png"), Some("dark"))
    );
    assert_eq!(
        (f.illuminance_lux, f.modality.as_deref()),
        (Some(2.5), Some("ir"))
    );
    assert_eq!((f.boxes[0].ignore, f.boxes[1].ignore), (false, true));
    assert_eq!(f.ignore_regions, [BBox::new(400.0, 0.0, 100.0, 200.0)]);
    assert!(gt.frames[1].boxes.is_empty());
    assert!(gt.frames[2].boxes[0].ignore);
}

#[test]
fn prediction_samples() {
    let d = parse_predictions(DETECT).unwrap();
    assert_eq!(d.format, PredFormat::Detect);
    assert_eq!(d.frames[0].image.as_deref(), Some("seq/frame_0001.png"));
    assert_eq!(
        d.frames[0].boxes[0].window,
        BBox::new(90.0, 30.0, 64.0, 128.0)
    );
    assert_eq!(
        d.frames[0].boxes[0].bbox,
        BBox::new(102.0, 52.0, 40.0, 96.0)
    );
    assert_eq!(d.frames[0].boxes[1].score, 0.4);
    assert_eq!(d.frames[1].line, 2);
    let r = parse_predictions(RUN).unwrap();
    assert_eq!(r.format, PredFormat::Run);
    assert_eq!(
        r.frames[0].boxes.len(),
        1,
        "kept: false is not a prediction"
    );
    assert_eq!(r.frames[0].boxes[0].track_id, Some(1));
    assert_eq!(r.frames[0].modality.as_deref(), Some("fused"));
    let t = parse_predictions(TRACKS).unwrap();
    assert_eq!(t.format, PredFormat::MotResults);
    assert_eq!(t.frames.len(), 2);
    assert_eq!(t.frames[1].boxes[1].track_id, Some(4));
    assert_eq!(t.frames[1].boxes[0].bbox.x, 105.5);
    assert_eq!(t.frames[1].boxes[1].score, 0.4);
    assert_eq!(image_key("a/b/frame_0001.png"), "frame_0001");
    assert_eq!(image_key(r"c:\x\.hidden"), ".hidden");
}

#[test]
fn conditions_sample_and_apply() {
    let c = parse_conditions(CONDITIONS).unwrap();
    assert_eq!(c.len(), 3);
    assert_eq!(
        (
            c[0].first,
            c[0].last,
            c[0].condition.as_str(),
            c[0].illuminance_lux
        ),
        (1, 2, "dark", Some(3.0))
    );
    assert_eq!((c[1].first, c[1].last, c[1].line), (3, 3, 3));
    assert_eq!(c[2].illuminance_lux, None);
    let mut gt = parse_ground_truth("1,1,0,0,10,20\n").unwrap();
    gt.apply_conditions(&c);
    // frames 2..4 had nobody in them; the conditions file makes them frames
    assert_eq!(gt.frames.len(), 4);
    assert_eq!(
        gt.frames
            .iter()
            .map(|f| f.condition.as_deref().unwrap())
            .collect::<Vec<_>>(),
        ["dark", "dark", "direct", "diffuse"]
    );
}

#[test]
fn doubtful_lines_are_counted_warnings() {
    let gt = parse_mot_gt("1,1,0,0,10,20\n1,1,5,0,10,20\n").unwrap();
    assert_eq!(gt.frames[0].boxes.len(), 2);
    assert_eq!(gt.warnings.len(), 1);
    assert_eq!(gt.warnings[0].line, 2);
    let p = parse_mot_results("1,4,0,0,10,20,1\n2,4,0,0,10,20,1\n2,4,9,0,10,20,1\n").unwrap();
    assert_eq!(p.warnings.iter().map(|w| w.line).collect::<Vec<_>>(), [3]);
    let cvml = "<dataset><frame number=\"1\"><objectlist>\n<object id=\"3\">\n</object></objectlist></frame></dataset>";
    let gt = parse_cvml(cvml).unwrap();
    assert_eq!(gt.warnings.len(), 1);
    assert_eq!(gt.warnings[0].line, 3);
    assert!(gt.warnings[0].message.contains("object 3"));
    assert!(parse_cvml(CVML).unwrap().warnings.is_empty());
}

fn line_of(r: Result<impl std::fmt::Debug, EvalError>) -> Option<usize> {
    r.unwrap_err().line()
}

#[test]
fn bad_input_names_the_line() {
    // malformed lines
    assert_eq!(
        line_of(parse_mot_gt("1,1,0,0,10,20\n1,1,0,0,10\n")),
        Some(2)
    );
    assert_eq!(
        line_of(parse_mot_gt("1,1,0,0,10,20\n\n# c\nx,1,0,0,10,20\n")),
        Some(4)
    );
    assert!(matches!(
        parse_mot_gt("1,1.5,0,0,10,20").unwrap_err(),
        EvalError::Field { field: "id", .. }
    ));
    assert!(matches!(
        parse_mot_gt("-1,1,0,0,10,20").unwrap_err(),
        EvalError::Field { field: "frame", .. }
    ));
    assert!(matches!(
        parse_mot_gt("1,1,0,0,inf,20").unwrap_err(),
        EvalError::Field { field: "width", .. }
    ));
    // a typo in a frame number must not make millions of empty frames
    assert_eq!(
        line_of(parse_mot_gt("1,1,0,0,10,20\n100000000,1,0,0,10,20\n")),
        Some(2)
    );
    // negative sizes
    assert_eq!(
        parse_mot_gt("1,1,0,0,10,-20").unwrap_err(),
        EvalError::NegativeSize {
            line: 1,
            w: 10.0,
            h: -20.0
        }
    );
    assert!(matches!(
        parse_mot_results("\n3,1,0,0,-1,2\n").unwrap_err(),
        EvalError::NegativeSize { line: 2, .. }
    ));
    assert!(matches!(
        parse_sunlit_gt("{\"frame\":1}\n{\"frame\":2,\"boxes\":[{\"box\":[0,0,0,5]}]}")
            .unwrap_err(),
        EvalError::NegativeSize { line: 2, .. }
    ));
    assert!(matches!(
        parse_cvml(&CVML.replace("w=\"40\" xc=\"126\"", "w=\"-40\" xc=\"126\"")).unwrap_err(),
        EvalError::NegativeSize { line: 22, .. }
    ));
    assert!(matches!(
        parse_prediction_jsonl(
            "{\"image\":\"a.png\",\"detections\":[{\"box\":[0,0,-3,5],\"score\":1}]}"
        )
        .unwrap_err(),
        EvalError::NegativeSize { line: 1, .. }
    ));
    // JSON errors, missing keys, duplicates
    assert!(matches!(
        parse_sunlit_gt("{\"frame\":1}\n{\"frame\":").unwrap_err(),
        EvalError::Json { line: 2, .. }
    ));
    assert!(matches!(
        parse_sunlit_gt("{\"boxes\":[]}").unwrap_err(),
        EvalError::Field {
            line: 1,
            field: "frame",
            ..
        }
    ));
    assert!(matches!(
        parse_sunlit_gt("{\"frame\":1}\n{\"frame\":1}").unwrap_err(),
        EvalError::DuplicateFrame { line: 2, .. }
    ));
    // the same frame labelled on both cameras is fine
    let both = "{\"frame\":1,\"modality\":\"ir\"}\n{\"frame\":1,\"modality\":\"color\"}";
    assert_eq!(parse_sunlit_gt(both).unwrap().frames.len(), 2);
    assert!(matches!(
        parse_prediction_jsonl("{\"detections\":[]}").unwrap_err(),
        EvalError::Field { field: "frame", .. }
    ));
    assert!(matches!(
        parse_prediction_jsonl("{\"frame\":1,\"detections\":[{\"score\":1}]}").unwrap_err(),
        EvalError::Field { field: "box", .. }
    ));
    // XML
    assert!(matches!(
        parse_cvml("<dataset>\n<frame number=\"x\">").unwrap_err(),
        EvalError::Field {
            line: 2,
            field: "number",
            ..
        }
    ));
    assert!(matches!(
        parse_cvml("<dataset>\n\n<box xc=\"1\" yc=\"1\" w=\"1\" h=\"1\"/>").unwrap_err(),
        EvalError::Xml { line: 3, .. }
    ));
    assert!(matches!(
        parse_cvml("<dataset><frame number=\"1\"><object><box xc=\"1\" w=\"1\" h=\"1\"/>")
            .unwrap_err(),
        EvalError::Field { field: "yc", .. }
    ));
    assert!(matches!(
        parse_cvml("<dataset>\n<frame number=\"1\"").unwrap_err(),
        EvalError::Xml { line: 2, .. }
    ));
    assert!(matches!(
        parse_cvml("<frame number=1>").unwrap_err(),
        EvalError::Xml { .. }
    ));
    // conditions
    assert_eq!(line_of(parse_conditions("1-2 dark\n5-3 sun\n")), Some(2));
    assert_eq!(line_of(parse_conditions("1 dark 2 extra\n")), Some(1));
    assert_eq!(line_of(parse_conditions("1 dark -2\n")), Some(1));
}

/// Small deterministic mutator: flips, inserts, deletes, duplicates and truncates bytes of a real sample.
fn mutate(seed: &mut u64, base: &[u8]) -> Vec<u8> {
    let mut next = || {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        *seed
    };
    let mut v = base.to_vec();
    const SPICE: &[u8] = b",-.0123456789e{}[]\":<>/= \n\x00\xffinfNaN";
    for _ in 0..1 + next() % 8 {
        if v.is_empty() {
            v.push(b'1');
        }
        let i = (next() as usize) % v.len();
        match next() % 6 {
            0 => v[i] ^= 1 << (next() % 8),
            1 => v.insert(i, SPICE[(next() as usize) % SPICE.len()]),
            2 => {
                v.remove(i);
            }
            3 => v.truncate(i),
            4 => {
                let j = (i + (next() as usize) % 16).min(v.len());
                let chunk = v[i..j].to_vec();
                v.splice(i..i, chunk);
            }
            _ => v[i] = SPICE[(next() as usize) % SPICE.len()],
        }
    }
    v
}

/// The body of the cargo-fuzz targets (`fuzz/`), run on stable: every parser on mutated samples must return
/// (Ok or a line-numbered error), never panic.
fn fuzz_one(data: &[u8]) {
    let Ok(s) = std::str::from_utf8(data) else {
        return;
    };
    for r in [
        parse_mot_gt(s).err(),
        parse_cvml(s).err(),
        parse_sunlit_gt(s).err(),
        parse_ground_truth(s).err(),
    ]
    .into_iter()
    .flatten()
    {
        // errors render, and name a line where the format has lines
        assert!(!r.to_string().is_empty());
    }
    let _ = parse_prediction_jsonl(s);
    let _ = parse_mot_results(s);
    let _ = parse_conditions(s);
    if let (Ok(gt), Ok(p)) = (parse_ground_truth(s), parse_predictions(s)) {
        let set = sunlit_eval::evaluate::PredictionSet::new("x", p);
        let _ = sunlit_eval::evaluate::evaluate(&gt, &[set], &Default::default());
    }
}

#[test]
fn fuzz_parsers_on_mutated_samples() {
    // SUNLIT_EVAL_FUZZ_ITERS raises the count for a longer local run
    let iters: usize = std::env::var("SUNLIT_EVAL_FUZZ_ITERS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1500);
    // A watchdog turns a hang (e.g. quadratic work on a huge frame number) into a failure naming the input.
    static CUR: std::sync::Mutex<Option<(std::time::Instant, Vec<u8>)>> =
        std::sync::Mutex::new(None);
    std::thread::spawn(|| loop {
        std::thread::sleep(std::time::Duration::from_secs(2));
        let g = CUR.lock().unwrap();
        let Some(c) = g.as_ref() else { continue };
        if c.0.elapsed().as_secs() > 20 {
            eprintln!("fuzz case hangs: {:?}", String::from_utf8_lossy(&c.1));
            std::process::exit(3);
        }
    });
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    for base in [MOT, CVML, SUNLIT, DETECT, RUN, TRACKS, CONDITIONS] {
        for _ in 0..iters {
            let m = mutate(&mut seed, base.as_bytes());
            *CUR.lock().unwrap() = Some((std::time::Instant::now(), m.clone()));
            fuzz_one(&m);
        }
    }
    *CUR.lock().unwrap() = None;
}

#[test]
fn a_misspelt_key_in_sunlit_gt_is_an_error_not_an_empty_frame() {
    let e = parse_ground_truth(r#"{"frame":1,"boxez":[{"box":[0,0,10,20]}]}"#).unwrap_err();
    assert_eq!(e.line(), Some(1));
    assert!(e.to_string().contains("boxez"), "{e}");
    let e = parse_ground_truth(r#"{"frame":1,"boxes":[{"box":[0,0,10,20],"visibel":false}]}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("visibel"), "{e}");
    // the right keys still read
    let gt =
        parse_ground_truth(r#"{"frame":1,"boxes":[{"box":[0,0,10,20],"visible":false}]}"#).unwrap();
    assert!(gt.frames[0].boxes[0].ignore);
}

#[test]
fn absurd_boxes_are_errors_naming_the_line() {
    for text in [
        "1,1,0,0,1e308,10\n",
        "1,1,-2e6,0,10,10\n",
        "1,1,0,0,10,10\n2,1,0,3e6,10,10\n",
    ] {
        let e = parse_ground_truth(text).unwrap_err();
        assert!(e.to_string().contains("beyond"), "{text}: {e}");
        let e2 = parse_predictions(text).unwrap_err();
        assert_eq!(e.line(), e2.line());
    }
    let e =
        parse_predictions(r#"{"image":"a.png","detections":[{"box":[0,0,1e300,5],"score":1}]}"#)
            .unwrap_err()
            .to_string();
    assert!(e.contains("line 1") && e.contains("beyond"), "{e}");
}

#[test]
fn empty_files_are_an_error_for_ground_truth_and_a_warning_for_predictions() {
    for text in ["", "\n\n", "# only a comment\n"] {
        let e = parse_ground_truth(text).unwrap_err().to_string();
        assert!(e.contains("no ground-truth frames"), "{e}");
        let p = parse_predictions(text).unwrap();
        assert!(p.frames.is_empty());
        assert_eq!(p.warnings.len(), 1);
        assert!(
            p.warnings[0].message.contains("no predictions"),
            "{:?}",
            p.warnings
        );
    }
}

#[test]
fn boxes_per_frame_are_limited() {
    use sunlit_core::Limits;
    use sunlit_eval::annotations::{parse_ground_truth_with, parse_predictions_with};
    let l = Limits {
        max_boxes_per_frame: 3,
        ..Limits::DEFAULT
    };
    let text: String = (0..4).map(|k| format!("2,{k},0,0,10,20\n")).collect();
    let e = parse_ground_truth_with(&text, &l).unwrap_err();
    assert_eq!(e.line(), Some(1));
    assert!(e.to_string().contains("4 boxes in one frame"), "{e}");
    assert!(parse_predictions_with(&text, &l).is_err());
    let ok: String = (0..3).map(|k| format!("2,{k},0,0,10,20\n")).collect();
    assert_eq!(
        parse_ground_truth_with(&ok, &l).unwrap().frames[1]
            .boxes
            .len(),
        3
    );
}
