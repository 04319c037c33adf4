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

fn read_rgb(p: &std::path::Path) -> Image<Rgb8> {
    let i = image::open(p).unwrap().to_rgb8();
    let (w, h) = i.dimensions();
    Image::from_vec(w as usize, h as usize, i.into_raw()).unwrap()
}

#[test]
fn a_person_beside_or_partly_inside_a_bloom_is_kept() {
    // INRIA people in a veiled frame (blacks lifted: a glare frame) with a clipped bloom touching the side of
    // their box. Wherever the plain detector finds the person, the adaptive one must too.
    let Some(dir) = sunlit_testdata::shared("data/inria-person/pos") else {
        return;
    };
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    let d = detector();
    let (mut found, mut kept, mut penalised) = (0, 0, 0);
    for p in files.iter().step_by(97).take(16) {
        let crop = read_rgb(p);
        let (cw, ch) = crop.size();
        let (fw, fh) = (cw + 160, ch + 80);
        let (ox, oy) = (40, 40);
        // The labelled window is the crop's centre 64x128.
        let person = sunlit_core::BBox::new((ox + 16) as f64, (oy + 16) as f64, 64.0, 128.0);
        let (bx, by, r) = ((ox + cw - 8) as f64, (oy + 60) as f64, 30.0);
        let mut frame = Image::<Rgb8>::filled(fw, fh, 0);
        for y in 0..fh {
            for x in 0..fw {
                let inside = x >= ox && x < ox + cw && y >= oy && y < oy + ch;
                let src = if inside {
                    crop.pixel(x - ox, y - oy).unwrap().to_vec()
                } else {
                    vec![(90 + (x * 7 + y * 3) % 40) as u8; 3]
                };
                let bloom = ((x as f64 - bx).powi(2) + (y as f64 - by).powi(2)).sqrt() < r;
                let px = &mut frame.as_mut_slice()[(y * fw + x) * 3..][..3];
                for c in 0..3 {
                    px[c] = if bloom { 255 } else { src[c] / 2 + 90 };
                }
            }
        }
        let hit =
            |dets: &[sunlit_core::Detection]| dets.iter().any(|x| x.window.iou(&person) >= 0.5);
        if !hit(&d.plain().detect_rgb(&frame).unwrap()) {
            continue;
        }
        found += 1;
        let r = d.detect_rgb(&frame).unwrap();
        assert_eq!(r.condition, LightingCondition::Glare, "{}", p.display());
        penalised += usize::from(r.applied.contains(&"glare_mask"));
        kept += usize::from(hit(&r.detections));
    }
    assert!(found >= 4, "plain found {found}");
    assert!(penalised >= 1);
    assert_eq!(kept, found, "kept {kept} of {found}");
}

#[test]
fn a_night_frame_the_camera_brightened_is_dark() {
    // Model B at deep night: the gain makes it look normally exposed; the smeared noise gives it away.
    let mut dark = 0;
    for seed in 0..8 {
        let img = scene(seed);
        let (w, h) = img.size();
        let mut s = CameraShot::sample(SimCondition::Dark, w, h, seed, &[]);
        s.light_stops = -7.5;
        let spec = LightingSpec::default();
        let night = LightingStats::measure(&capture_with(&img, &s, &[]).unwrap()).unwrap();
        dark += usize::from(spec.classify(&night) == LightingCondition::Dark);
        let clean = LightingStats::measure(&capture(&img, SimCondition::Clean, seed, &[]).unwrap())
            .unwrap();
        assert_ne!(
            spec.classify(&clean),
            LightingCondition::Dark,
            "{seed}: {clean:?}"
        );
    }
    assert!(dark >= 6, "{dark} of 8");
}

#[test]
fn in_a_camera_s_night_frame_adaptive_detection_keeps_more_people() {
    let Some(p) = sunlit_testdata::shared("data/opencv-samples/basketball1.png") else {
        return;
    };
    let img = read_rgb(&p);
    let d = detector();
    let truth = d.plain().detect_rgb(&img).unwrap();
    let (mut plain_hits, mut auto_hits) = (0, 0);
    for seed in 0..4 {
        let (w, h) = img.size();
        let mut s = CameraShot::sample(SimCondition::Dark, w, h, seed, &[]);
        s.light_stops = -6.5;
        let night = capture_with(&img, &s, &[]).unwrap();
        let hit = |dets: &[sunlit_core::Detection]| {
            truth
                .iter()
                .filter(|t| dets.iter().any(|x| x.window.iou(&t.window) >= 0.5))
                .count()
        };
        plain_hits += hit(&d.plain().detect_rgb(&night).unwrap());
        let r = d.detect_rgb(&night).unwrap();
        assert_eq!(
            r.condition,
            LightingCondition::Dark,
            "{seed}: {:?}",
            r.stats
        );
        auto_hits += hit(&r.detections);
    }
    assert!(
        auto_hits >= plain_hits,
        "auto {auto_hits} plain {plain_hits}"
    );
}
