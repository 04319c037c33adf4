//! A Sunlit model exported to OpenCV YAML loads in `cv2.HOGDescriptor().load()` and scores a window as Sunlit does.

use sunlit_core::{Image, Rgb8};
use sunlit_train::features::WindowFeatures;
use sunlit_train::hog::HogFeatures;
use sunlit_train::model::{SunlitModel, TrainedModel};

#[test]
fn exported_yaml_loads_in_opencv_with_the_same_scores() {
    let (Some(py), Some(png)) = (
        sunlit_testdata::peer_python(&["cv2", "numpy"]),
        sunlit_testdata::shared("data/inria-person/pos/crop001001a.png"),
    ) else {
        return;
    };
    let weights: Vec<f32> = (0..3780)
        .map(|i| (((i * 37) % 101) as f32 - 50.0) * 1e-3)
        .collect();
    let model = SunlitModel::new(
        "export-test",
        sunlit_hog::HogParams::default(),
        weights,
        -0.75,
        None,
    )
    .unwrap();
    let dir = sunlit_testdata::TempDir::new("export");
    let yml = dir.path().join("m.yml");
    std::fs::write(&yml, model.to_hog_model().unwrap().to_opencv_yaml()).unwrap();
    let script =
        sunlit_testdata::workspace_root().join("crates/sunlit-train/tests/peers/load_hog_yaml.py");
    let stdout = sunlit_testdata::run_peer(&py, &script, &[&yml, &png]);
    let v: serde_json::Value = serde_json::from_slice(&stdout).unwrap();
    assert_eq!(v["ok"], true);
    assert_eq!(v["win"], serde_json::json!([64, 128]));
    assert_eq!(v["gamma"], true);
    assert_eq!(v["n"], 3781);
    assert!((v["bias"].as_f64().unwrap() + 0.75).abs() < 1e-7);

    let img = image::open(&png).unwrap().to_rgb8();
    let (w, h) = img.dimensions();
    let img = Image::<Rgb8>::from_vec(w as usize, h as usize, img.into_raw()).unwrap();
    let f = HogFeatures::new(&model.hog, 1.05).unwrap();
    let d = f.descriptors(&img, &[(16, 16)]).unwrap().remove(0);
    let ours = model.svm().score(&d);
    let theirs = v["score"].as_f64().unwrap();
    assert!(
        (ours - theirs).abs() < 1e-4,
        "sunlit {ours} vs opencv {theirs}"
    );
}
