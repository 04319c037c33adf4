//! Cost of the lighting analysis and of each adaptive step at 640x480, beside the plain HOG detector on the
//! same frames in the same run (the budget: analysis + adaptation ≤ 20 % of detection).
//! Input: `shared/data/opencv-samples/basketball1.png` (640x480) under simulated light, model A (`a-...`) and
//! model B (`b-...`); without ../shared a deterministic texture of the same size.
use divan::{black_box, Bencher};
use std::sync::OnceLock;
use sunlit_core::{Image, Rgb8};
use sunlit_hog::{Detector, DetectorSpec, Model};
use sunlit_light::adapt::{denoise_gray, remove_veil, smooth_rgb};
use sunlit_light::{
    AdaptiveDetector, AdaptiveOptions, LightingSpec, LightingStats, SimCondition, SimModel, Tone,
};

fn main() {
    divan::main();
}

fn clean() -> &'static Image<Rgb8> {
    static IMG: OnceLock<Image<Rgb8>> = OnceLock::new();
    IMG.get_or_init(|| {
        let p = sunlit_testdata::shared_root().join("data/opencv-samples/basketball1.png");
        if let Ok(i) = image::open(&p) {
            let i = i.to_rgb8();
            let (w, h) = i.dimensions();
            let img = Image::from_vec(w as usize, h as usize, i.into_raw()).unwrap();
            if img.size() == (640, 480) {
                return img;
            }
        }
        let d = (0..640 * 480 * 3u64)
            .map(|i| (((i % 1920) * (i / 1920) / 7 + i / 3) % 256) as u8)
            .collect();
        Image::from_vec(640, 480, d).unwrap()
    })
}

/// `model-condition`, e.g. `b-dark`.
fn frame_named(name: &str) -> Image<Rgb8> {
    let (m, c) = name.split_once('-').unwrap();
    SimModel::parse(m)
        .unwrap()
        .degrade(clean(), SimCondition::parse(c).unwrap(), 1, &[])
        .unwrap()
}

fn frame(c: SimCondition) -> Image<Rgb8> {
    SimModel::Scene.degrade(clean(), c, 1, &[]).unwrap()
}

const FRAMES: [&str; 8] = [
    "a-clean",
    "a-dark",
    "a-direct",
    "a-overexposed",
    "b-clean",
    "b-dark",
    "b-direct",
    "b-overexposed",
];

fn adaptive() -> AdaptiveDetector {
    AdaptiveDetector::new(
        Model::builtin("opencv-default").unwrap(),
        DetectorSpec::default(),
        LightingSpec::default(),
        AdaptiveOptions::default(),
    )
    .unwrap()
}

#[divan::bench]
fn analysis_640x480(b: Bencher) {
    let img = frame(SimCondition::Direct);
    b.bench(|| LightingStats::measure(black_box(&img)).unwrap());
}

#[divan::bench]
fn denoise_tone_dark_640x480(b: Bencher) {
    let img = frame(SimCondition::Dark);
    let t = Tone::stretch(0.0, 90.0, 0.7).unwrap();
    b.bench(|| denoise_gray(black_box(&img), 2, &t));
}

#[divan::bench]
fn smooth_rgb_640x480(b: Bencher) {
    let img = frame(SimCondition::Direct);
    b.bench(|| smooth_rgb(black_box(&img)));
}

#[divan::bench]
fn camera_model_b_direct_640x480(b: Bencher) {
    b.bench(|| {
        SimModel::Camera
            .degrade(black_box(clean()), SimCondition::Direct, 1, &[])
            .unwrap()
    });
}

#[divan::bench]
fn veil_removal_640x480(b: Bencher) {
    let img = frame(SimCondition::Direct);
    b.bench(|| remove_veil(black_box(&img), 0.9));
}

#[divan::bench(args = FRAMES)]
fn plain_detect_640x480(b: Bencher, c: &str) {
    let img = frame_named(c);
    let d = Detector::new(
        Model::builtin("opencv-default").unwrap(),
        DetectorSpec::default(),
    )
    .unwrap();
    b.bench(|| d.detect_rgb(black_box(&img)).unwrap());
}

#[divan::bench(args = FRAMES)]
fn adaptive_detect_640x480(b: Bencher, c: &str) {
    let img = frame_named(c);
    let d = adaptive();
    b.bench(|| d.detect_rgb(black_box(&img)).unwrap());
}
