//! Self-contained: bad frames give a valid report and no detections; the analysis tells simulated conditions
//! apart on a small synthetic set; with ../shared, on real photographs too.
use sunlit_core::{Gray8, Image, Rgb8};
use sunlit_hog::{DetectorSpec, Model};
use sunlit_light::*;

fn detector() -> AdaptiveDetector {
    AdaptiveDetector::new(
        Model::builtin("opencv-default").unwrap(),
        DetectorSpec::default(),
        LightingSpec::default(),
        AdaptiveOptions::default(),
    )
    .unwrap()
}

fn finite(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        serde_json::Value::Null => false,
        serde_json::Value::Array(a) => a.iter().all(finite),
        serde_json::Value::Object(o) => o.values().all(finite),
        _ => true,
    }
}

#[test]
fn black_white_and_single_colour_frames_give_a_report_and_nothing() {
    let d = detector();
    for (name, img) in [
        ("black", Image::<Rgb8>::filled(640, 480, 0)),
        ("white", Image::<Rgb8>::filled(640, 480, 255)),
        (
            "red",
            Image::from_vec(320, 240, [200u8, 10, 10].repeat(320 * 240)).unwrap(),
        ),
        ("grey", Image::<Rgb8>::filled(64, 128, 128)),
    ] {
        let r = d.detect_rgb(&img).unwrap();
        assert!(r.detections.is_empty(), "{name}: {:?}", r.detections);
        let json = serde_json::to_value(&r).unwrap();
        assert!(finite(&json), "{name}: {json}");
        let g = d.detect_gray(&img.to_gray()).unwrap();
        assert!(g.detections.is_empty(), "{name} grey");
    }
    assert!(d.detect_rgb(&Image::new(0, 0)).is_err());
    assert!(d.detect_gray(&Image::<Gray8>::new(10, 10)).is_err()); // smaller than the window
                                                                   // Thin frames: the analysis copes.
    for (w, h) in [(1, 1), (1, 5000), (5000, 1)] {
        let s = LightingStats::measure(&Image::filled(w, h, 77)).unwrap();
        assert!(finite(&serde_json::to_value(&s).unwrap()));
    }
}

/// A textured synthetic scene: sky band, ground, blocks of varied reflectance (no shared data needed).
fn scene(seed: u64) -> Image<Rgb8> {
    let (w, h) = (320usize, 240usize);
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    let blocks: Vec<(usize, usize, usize, usize, [u8; 3])> = (0..12)
        .map(|_| {
            let r = next();
            (
                (r % 300) as usize,
                (r / 300 % 200) as usize,
                20 + (r / 60_000 % 60) as usize,
                20 + (r / 3_600_000 % 90) as usize,
                [
                    (r >> 40) as u8 / 2 + 30,
                    (r >> 48) as u8 / 2 + 30,
                    (r >> 56) as u8 / 2 + 30,
                ],
            )
        })
        .collect();
    let mut d = Vec::with_capacity(w * h * 3);
    for y in 0..h {
        for x in 0..w {
            let mut p = if y < h / 4 {
                [150, 170, 200]
            } else {
                [90 + (x % 7) as u8 * 3, 100, 70]
            };
            for b in &blocks {
                if x >= b.0 && x < b.0 + b.2 && y >= b.1 && y < b.1 + b.3 {
                    p = b.4;
                }
            }
            d.extend_from_slice(&p);
        }
    }
    Image::from_vec(w, h, d).unwrap()
}

fn accuracy(images: &[Image<Rgb8>]) -> (f64, Vec<(SimCondition, LightingCondition)>) {
    let spec = LightingSpec::default();
    let conds = [
        SimCondition::Clean,
        SimCondition::Dark,
        SimCondition::Direct,
        SimCondition::Overexposed,
    ];
    let (mut ok, mut n, mut wrong) = (0, 0, Vec::new());
    for (i, img) in images.iter().enumerate() {
        for c in conds {
            let got = spec
                .classify(&LightingStats::measure(&simulate(img, c, i as u64).unwrap()).unwrap());
            n += 1;
            if got == c.expected() {
                ok += 1;
            } else {
                wrong.push((c, got));
            }
        }
    }
    (ok as f64 / n as f64, wrong)
}

#[test]
fn analysis_tells_simulated_conditions_apart_on_synthetic_scenes() {
    let imgs: Vec<_> = (0..8).map(scene).collect();
    let (acc, wrong) = accuracy(&imgs);
    assert!(acc >= 0.85, "accuracy {acc}: {wrong:?}");
}

#[test]
fn analysis_tells_simulated_conditions_apart_on_photographs() {
    let Some(dir) = sunlit_testdata::shared("data/negatives/images") else {
        return;
    };
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    let imgs: Vec<Image<Rgb8>> = files
        .iter()
        .step_by(files.len() / 16 + 1)
        .map(|p| {
            let i = image::open(p).unwrap().to_rgb8();
            let i = image::imageops::thumbnail(&i, 640, 480);
            let (w, h) = i.dimensions();
            Image::from_vec(w as usize, h as usize, i.into_raw()).unwrap()
        })
        .collect();
    // Raw photographs (no people pasted) are harder than the validation scenes: some are hazy with bright
    // highlights and read as glare when clean. Measured 0.81 at the default thresholds.
    let (acc, wrong) = accuracy(&imgs);
    assert!(
        acc >= 0.75,
        "accuracy {acc} on {} photos: {wrong:?}",
        imgs.len()
    );
}

/// INRIA positives, each doubled in size on a plain 320x400 canvas, with their person windows: the dataset's
/// labels (the centre 64x128 of each 96x160 crop), an independent truth, not any detector's output.
fn inria_people() -> Option<Vec<(Image<Rgb8>, sunlit_core::BBox)>> {
    let mut out = Vec::new();
    for name in [
        "crop001007a",
        "crop001030c",
        "crop001102a",
        "crop001220a",
        "crop001564a",
        "person_086a",
    ] {
        let p = sunlit_testdata::shared(&format!("data/inria-person/pos/{name}.png"))?;
        let i = image::open(p).unwrap().to_rgb8();
        let i = image::imageops::resize(&i, 192, 320, image::imageops::FilterType::Triangle);
        let (ox, oy) = (64, 40);
        let mut canvas = image::RgbImage::from_pixel(320, 400, image::Rgb([118, 118, 118]));
        image::imageops::overlay(&mut canvas, &i, ox, oy);
        let img = Image::from_vec(320, 400, canvas.into_raw()).unwrap();
        let label = sunlit_core::BBox::new(ox as f64 + 32.0, oy as f64 + 32.0, 128.0, 256.0);
        out.push((img, label));
    }
    Some(out)
}

/// Whether a detection window overlaps the labelled window at IoU ≥ 0.5.
fn found(dets: &[sunlit_core::Detection], label: &sunlit_core::BBox) -> bool {
    dets.iter().any(|d| d.window.iou(label) >= 0.5)
}

#[test]
fn adaptive_detection_finds_a_person_in_the_dark_that_plain_detection_misses_less_often() {
    // Labelled people (above): the plain detector finds most of them in the clean images; in simulated darkness
    // the adaptive path must find labelled people, and at least as many as the plain detector.
    let Some(people) = inria_people() else {
        return;
    };
    let d = detector();
    let clean = people
        .iter()
        .filter(|(img, l)| found(&d.plain().detect_rgb(img).unwrap(), l))
        .count();
    let (mut plain_hits, mut auto_hits) = (0, 0);
    for (k, (img, label)) in people.iter().enumerate() {
        for seed in 0..2 {
            let dark = simulate(img, SimCondition::Dark, seed + 10 * k as u64).unwrap();
            plain_hits += found(&d.plain().detect_rgb(&dark).unwrap(), label) as usize;
            let r = d.detect_rgb(&dark).unwrap();
            assert_eq!(r.condition, LightingCondition::Dark);
            assert!(r.applied.contains(&"denoise"));
            auto_hits += found(&r.detections, label) as usize;
        }
    }
    eprintln!(
        "labelled people found: clean {clean}/{}, dark plain {plain_hits}, dark adaptive {auto_hits} (of {})",
        people.len(),
        2 * people.len()
    );
    assert!(
        clean >= 4,
        "the plain detector finds {clean} of the labelled people in clean images"
    );
    assert!(
        auto_hits >= 6,
        "adaptive found {auto_hits} labelled people in the dark frames"
    );
    assert!(
        auto_hits >= plain_hits,
        "auto {auto_hits} plain {plain_hits}"
    );
}
