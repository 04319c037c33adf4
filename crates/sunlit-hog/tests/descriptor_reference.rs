//! Descriptor parity with the OpenCV goldens in ../shared/data/opencv-reference.
mod common;
use common::*;
use sunlit_hog::HogParams;

#[test]
fn inria_crops_match_opencv_descriptors() {
    let Some(dir) = sunlit_testdata::shared("data/opencv-reference") else {
        return;
    };
    let Some(root) = sunlit_testdata::shared("data") else {
        return;
    };
    let reference = json(&dir.join("hog_descriptor_reference.json"));
    let spec = HogParams::default().validate().unwrap();
    let descs = reference["descriptors"].as_array().unwrap();
    assert_eq!(descs.len(), 8);
    let mut worst = 0f32;
    for d in descs {
        let img = load_rgb(&root.join(d["image"].as_str().unwrap()));
        let c: Vec<usize> = d["crop_xywh"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as usize)
            .collect();
        let crop = crop_rgb(&img, c[0], c[1], c[2], c[3]);
        let ours = spec.compute_rgb(&crop).unwrap();
        let golden = read_f32le(&dir.join(d["file"].as_str().unwrap()));
        let diff = max_abs_diff(&ours, &golden);
        eprintln!("{}: max |diff| {diff:.3e}", d["file"]);
        worst = worst.max(diff);
    }
    assert!(worst <= 1e-4, "descriptor max |diff| {worst} > 1e-4");
}
