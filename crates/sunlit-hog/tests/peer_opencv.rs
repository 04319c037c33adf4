//! Parity against OpenCV run at test time (the peers' Python): resize, descriptors, level-0 scores, raw and
//! grouped multi-scale detections on images chosen here (colour, grey, Kinect-style IR), and model file
//! interchange both ways.
mod common;
use std::path::{Path, PathBuf};

use common::*;
use sunlit_core::{Gray8, Image, Ir16, Rgb8};
use sunlit_hog::{ir_to_gray8, Detector, DetectorSpec, Grouping, IrMapping, Model};

fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/hog_peer.py")
}

fn run(py: &Path, args: &[&str]) -> serde_json::Value {
    let args: Vec<&dyn AsRef<std::ffi::OsStr>> = args
        .iter()
        .map(|a| a as &dyn AsRef<std::ffi::OsStr>)
        .collect();
    serde_json::from_slice(&sunlit_testdata::run_peer(py, &script(), &args)).expect("peer JSON")
}

fn save_gray(img: &Image<Gray8>, p: &Path) {
    image::GrayImage::from_raw(
        img.width() as u32,
        img.height() as u32,
        img.as_slice().to_vec(),
    )
    .unwrap()
    .save(p)
    .unwrap();
}

fn save_rgb(img: &Image<Rgb8>, p: &Path) {
    image::RgbImage::from_raw(
        img.width() as u32,
        img.height() as u32,
        img.as_slice().to_vec(),
    )
    .unwrap()
    .save(p)
    .unwrap();
}

fn rects(v: &serde_json::Value) -> Vec<[f64; 4]> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let a: Vec<f64> = r
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            [a[0], a[1], a[2], a[3]]
        })
        .collect()
}

#[test]
fn resize_is_bit_exact_with_cv2() {
    let Some(py) = sunlit_testdata::peer_python(&["cv2", "numpy"]) else {
        return;
    };
    let dir = sunlit_testdata::TempDir::new("hog-resize");
    let rgb = Image::<Rgb8>::from_vec(
        97,
        61,
        (0..97 * 61 * 3).map(|i| ((i * 7919) % 251) as u8).collect(),
    )
    .unwrap();
    let gray = Image::<Gray8>::from_vec(
        97,
        61,
        (0..97 * 61).map(|i| ((i * 104729) % 253) as u8).collect(),
    )
    .unwrap();
    let sizes = ["92x58", "61x39", "40x25", "131x77", "97x30", "3x2"];
    for (name, is_rgb) in [("rgb", true), ("gray", false)] {
        let sub = dir.path().join(name);
        std::fs::create_dir_all(&sub).unwrap();
        let src = sub.join("src.png");
        if is_rgb {
            save_rgb(&rgb, &src)
        } else {
            save_gray(&gray, &src)
        }
        let mut args = vec!["resize", src.to_str().unwrap(), sub.to_str().unwrap()];
        args.extend(sizes);
        run(&py, &args);
        for s in sizes {
            let (w, h) = s
                .split_once('x')
                .map(|(a, b)| (a.parse::<usize>().unwrap(), b.parse::<usize>().unwrap()))
                .unwrap();
            let theirs = std::fs::read(sub.join(format!("{s}.raw"))).unwrap();
            let ours = if is_rgb {
                sunlit_hog::resize_linear_exact_rgb(&rgb, w, h).into_vec()
            } else {
                sunlit_hog::resize_linear_exact_gray(&gray, w, h).into_vec()
            };
            let diff = ours.iter().zip(&theirs).filter(|(a, b)| a != b).count();
            assert_eq!(
                (ours.len(), diff),
                (theirs.len(), 0),
                "{name} {s}: {diff} pixels differ"
            );
        }
    }
}

/// Images chosen here: an INRIA positive (colour), the Azure Kinect colour frame (grey) and its IR frame
/// mapped to 8 bits by `ir_to_gray8` (grey).
/// A named test image: colour (`Ok`) or grey (`Err`).
type Case = (String, Result<Image<Rgb8>, Image<Gray8>>);

/// All three test images, or `None` (a skip) without the shared data: a comparison over fewer images would
/// pass while checking less than it says.
fn cases() -> Option<Vec<Case>> {
    let inria = sunlit_testdata::shared("data/inria-person/pos/crop001007a.png")?;
    let basketball = sunlit_testdata::shared("data/opencv-reference/basketball2.png")?;
    let ir = sunlit_testdata::shared("data/azure-kinect/ir_0.png")?;
    let img = load_rgb(&inria);
    // Enlarge so several pyramid levels exist.
    let mut v = vec![(
        "inria".to_string(),
        Ok(sunlit_hog::resize_linear_exact_rgb(&img, 240, 400)),
    )];
    let rgb = load_rgb(&basketball);
    v.push(("basketball2-gray".to_string(), Err(opencv_gray(&rgb))));
    let img = image::open(&ir).unwrap().to_luma16();
    let (w, h) = img.dimensions();
    let ir = Image::<Ir16>::from_vec(w as usize, h as usize, img.into_raw()).unwrap();
    v.push((
        "azure-ir".to_string(),
        Err(ir_to_gray8(&ir, &IrMapping::default())),
    ));
    Some(v)
}

#[test]
fn detection_matches_cv2_at_test_time() {
    let Some(cases) = cases() else {
        return;
    };
    let Some(py) = sunlit_testdata::peer_python(&["cv2", "numpy"]) else {
        return;
    };
    let dir = sunlit_testdata::TempDir::new("hog-detect");
    let (mut raw, mut grouped, mut meanshift) =
        (Tally::default(), Tally::default(), Tally::default());
    let (mut worst_desc, mut worst_score) = (0f32, 0f64);
    assert_eq!(cases.len(), 3);
    for (name, img) in &cases {
        let png = dir.path().join(format!("{name}.png"));
        match img {
            Ok(rgb) => save_rgb(rgb, &png),
            Err(g) => save_gray(g, &png),
        }
        for (model_name, peer) in [("opencv-default", "default"), ("opencv-daimler", "daimler")] {
            let model = Model::builtin(model_name).unwrap();
            let r = run(&py, &["detect", png.to_str().unwrap(), peer]);
            let spec = model.spec().clone();
            // Descriptors of three windows of level 0.
            let map = match img {
                Ok(rgb) => spec.block_map_rgb(rgb, (0, 0), (8, 8)),
                Err(g) => spec.block_map_gray(g, (0, 0), (8, 8)),
            }
            .unwrap();
            let nx = r["nx"].as_u64().unwrap() as usize;
            let mut d = vec![0f32; spec.descriptor_len()];
            for (k, idx) in r["desc_index"].as_array().unwrap().iter().enumerate() {
                let i = idx.as_u64().unwrap() as usize;
                map.window_descriptor(&spec, (i % nx) * 8, (i / nx) * 8, &mut d)
                    .unwrap();
                let theirs: Vec<f32> = r["desc"][k]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|v| v.as_f64().unwrap() as f32)
                    .collect();
                worst_desc = worst_desc.max(max_abs_diff(&d, &theirs));
            }
            let det = Detector::new(model.clone(), DetectorSpec::default()).unwrap();
            let scores = match img {
                Ok(rgb) => det.level_scores_rgb(rgb, 0),
                Err(g) => det.level_scores_gray(g, 0),
            }
            .unwrap();
            let theirs: Vec<f64> = r["level0"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            assert_eq!(scores.scores.len(), theirs.len());
            for (a, b) in scores.scores.iter().zip(&theirs) {
                worst_score = worst_score.max((*a as f64 - b).abs());
            }
            for (grouping, key) in [
                (Grouping::None, "raw"),
                (Grouping::default(), "grouped"),
                (Grouping::MeanShift { threshold: 2.0 }, "meanshift"),
                (Grouping::MeanShift { threshold: 0.0 }, "meanshift0"),
            ] {
                let det = Detector::new(
                    model.clone(),
                    DetectorSpec::builder().grouping(grouping).build().unwrap(),
                )
                .unwrap();
                let found = match img {
                    Ok(rgb) => det.detect_rgb(rgb),
                    Err(g) => det.detect_gray(g),
                }
                .unwrap();
                let ours: Vec<[f64; 4]> = found.iter().map(|d| d.window.to_array()).collect();
                let m = match_boxes(&ours, &rects(&r[key]), 0.9);
                eprintln!(
                    "{name} {model_name} {key}: matched {}/{} (ours {})",
                    m.0, m.2, m.1
                );
                match key {
                    "raw" => raw.add(m),
                    "grouped" => grouped.add(m),
                    _ => meanshift.add(m),
                }
            }
        }
    }
    eprintln!("descriptor max |diff| {worst_desc:.2e}, level-0 score max |diff| {worst_score:.2e}; raw {:.1}% matched {:.1}% extra of {}; grouped {:.1}% matched {:.1}% extra of {}; meanshift {:.1}% matched {:.1}% extra of {}",
        100.0 * raw.recall(), 100.0 * raw.extra(), raw.theirs, 100.0 * grouped.recall(), 100.0 * grouped.extra(), grouped.theirs,
        100.0 * meanshift.recall(), 100.0 * meanshift.extra(), meanshift.theirs);
    // OpenCV found people (or the recall of zero boxes would be a vacuous 1.0)
    assert!(
        raw.theirs > 20 && grouped.theirs > 3 && meanshift.theirs > 3,
        "{} {} {}",
        raw.theirs,
        grouped.theirs,
        meanshift.theirs
    );
    assert!(worst_desc <= 1e-4, "descriptor diff {worst_desc}");
    assert!(worst_score <= 1e-3, "score diff {worst_score}");
    assert!(raw.recall() >= 0.95 && raw.extra() <= 0.05);
    assert!(grouped.recall() >= 0.95 && grouped.extra() <= 0.05);
    assert!(meanshift.recall() >= 0.95 && meanshift.extra() <= 0.05);
}

#[test]
fn model_files_interchange_with_cv2() {
    let Some(py) = sunlit_testdata::peer_python(&["cv2", "numpy"]) else {
        return;
    };
    let dir = sunlit_testdata::TempDir::new("hog-models");
    for name in Model::builtin_names() {
        let m = Model::builtin(name).unwrap();
        let sum: f64 = m.weights().iter().map(|&w| w as f64).sum::<f64>() + m.bias() as f64;
        for (ext, text) in [("yml", m.to_opencv_yaml()), ("xml", m.to_opencv_xml())] {
            let p = dir.path().join(format!("{name}.{ext}"));
            std::fs::write(&p, text).unwrap();
            let r = run(&py, &["load", p.to_str().unwrap()]);
            assert_eq!(r["ok"], true, "{name}.{ext}");
            assert_eq!(r["n"].as_u64().unwrap() as usize, m.weights().len() + 1);
            assert_eq!(r["winSize"][0].as_u64().unwrap() as usize, m.window().0);
            assert_eq!(r["gamma"].as_bool().unwrap(), m.params().gamma_correction);
            assert!(
                (r["sum"].as_f64().unwrap() - sum).abs() < 1e-4,
                "{name}.{ext}: sum {} vs {sum}",
                r["sum"]
            );
            assert!((r["last"].as_f64().unwrap() - m.bias() as f64).abs() < 1e-6);
        }
    }
    run(&py, &["save", dir.path().to_str().unwrap()]);
    let y =
        Model::from_opencv_yaml(&std::fs::read_to_string(dir.path().join("default.yml")).unwrap())
            .unwrap();
    let x =
        Model::from_opencv_xml(&std::fs::read_to_string(dir.path().join("daimler.xml")).unwrap())
            .unwrap();
    assert_eq!(
        y.weights(),
        Model::builtin("opencv-default").unwrap().weights()
    );
    assert_eq!(
        x.weights(),
        Model::builtin("opencv-daimler").unwrap().weights()
    );
    assert!(!x.params().gamma_correction && y.params().gamma_correction);
}
