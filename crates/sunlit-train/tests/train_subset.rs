//! Training on a small subset of the shared INRIA positives and negatives: the whole pipeline runs, is
//! deterministic for a seed, and learns something measurable.

use std::path::{Path, PathBuf};
use sunlit_core::{Image, Rgb8};
use sunlit_train::hog::HogFeatures;
use sunlit_train::model::{SunlitModel, TrainedModel};
use sunlit_train::train::{train, ImageSet, TrainOptions};

fn list(dir: &Path, n: usize, step: usize) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.retain(|p| p.extension().is_some_and(|e| e == "png" || e == "jpg"));
    v.sort();
    v.into_iter().step_by(step).take(n).collect()
}

fn load(p: &Path) -> Result<Image<Rgb8>, String> {
    let img = image::open(p).map_err(|e| e.to_string())?.to_rgb8();
    let (w, h) = img.dimensions();
    Image::from_vec(w as usize, h as usize, img.into_raw()).map_err(|e| e.to_string())
}

#[test]
fn subset_training_is_deterministic_and_learns() {
    let (Some(pos_dir), Some(neg_dir)) = (
        sunlit_testdata::shared("data/inria-person/pos"),
        sunlit_testdata::shared("data/negatives/images"),
    ) else {
        return;
    };
    // 200 consecutive crops (whole source groups) and 12 spread-out negative images.
    let pos = list(&pos_dir, 200, 1);
    let neg = list(&neg_dir, 12, 21);
    let name = |p: &PathBuf| p.file_name().unwrap().to_string_lossy().into_owned();
    let pl = |i: usize| load(&pos[i]);
    let nl = |i: usize| load(&neg[i]);
    let ps = ImageSet {
        names: pos.iter().map(name).collect(),
        load: &pl,
    };
    let ns = ImageSet {
        names: neg.iter().map(name).collect(),
        load: &nl,
    };
    let features = HogFeatures::new(&sunlit_hog::HogParams::default(), 1.2).unwrap();
    let spec = TrainOptions {
        rounds: 1,
        seed: 7,
        validation_fraction: 0.25,
        ..TrainOptions::default()
    }
    .validate()
    .unwrap();
    let run = || {
        let out = train(&features, &ps, &ns, &spec, "subset", &|_| {}).unwrap();
        SunlitModel::from_svm(
            "subset",
            sunlit_hog::HogParams::default(),
            &out.svm,
            Some(out.metadata),
        )
        .unwrap()
        .to_json()
        .unwrap()
    };
    let a = run();
    let b = run();
    assert_eq!(a, b, "same seed must give the same model bytes");
    let m = SunlitModel::from_json(&a).unwrap();
    let t = m.training.unwrap();
    // Mirrored copies are in the data: none added.
    assert_eq!(t.train.positive_windows, t.train.positive_crops);
    assert!(
        t.train.hard_negatives[0] > 0,
        "{:?}",
        t.train.hard_negatives
    );
    assert!(t.validation_data.positive_windows > 20);
    let miss = t.validation.miss_rate_at_1e_3_fppw.unwrap();
    assert!(
        miss < 0.6,
        "miss rate at 1e-3 FPPW on a tiny training set: {miss}"
    );
    eprintln!("{:?}\n{:?}\n{:?}", t.train, t.validation, t.solver);
}
