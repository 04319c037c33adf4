//! Region-of-interest search gives the same windows and scores as a full search restricted to the region;
//! up-scaling returns input-image coordinates.
use sunlit_core::{BBox, Gray8, Image};
use sunlit_hog::{Detector, DetectorSpec, Grouping, Model, Roi};

fn texture(w: usize, h: usize) -> Image<Gray8> {
    Image::from_fn(w, h, |x, y| {
        ((((x * x + 3 * y * y) / 7 + x * y / 3) ^ (x / 5 + y / 9)) % 256) as u8
    })
}

#[test]
fn roi_hits_are_the_full_hits_inside_the_roi() {
    let img = texture(320, 260);
    let model = Model::builtin("opencv-default").unwrap();
    let full = Detector::new(
        model.clone(),
        DetectorSpec::builder().hit_threshold(-2.5).build().unwrap(),
    )
    .unwrap();
    let all = full.raw_hits_gray(&img).unwrap();
    assert!(all.len() > 50, "texture gives {} hits at -2.5", all.len());
    let roi = Roi {
        x: 40,
        y: 20,
        w: 200,
        h: 200,
    };
    let r = Detector::new(
        model,
        DetectorSpec::builder()
            .hit_threshold(-2.5)
            .roi(Some(roi))
            .build()
            .unwrap(),
    )
    .unwrap();
    let part = r.raw_hits_gray(&img).unwrap();
    let inside = |b: &BBox, m: f64| {
        b.x >= roi.x as f64 + m
            && b.y >= roi.y as f64 + m
            && b.right() <= (roi.x + roi.w) as f64 - m
            && b.bottom() <= (roi.y + roi.h) as f64 - m
    };
    for h in &part {
        assert!(inside(&h.window, -2.0), "{:?} outside the ROI", h.window);
        let same = all
            .iter()
            .find(|a| a.window == h.window && a.scale == h.scale)
            .expect("ROI hit not in the full search");
        assert!(
            (same.score - h.score).abs() < 1e-5,
            "{} vs {}",
            same.score,
            h.score
        );
    }
    let expected = all.iter().filter(|a| inside(&a.window, 2.0)).count();
    assert!(
        part.len() >= expected && expected > 0,
        "{} ROI hits, {expected} full hits well inside",
        part.len()
    );
    assert!(part.len() < all.len());
}

#[test]
fn upscale_maps_back_to_input_coordinates() {
    let img = texture(200, 150);
    let model = Model::builtin("opencv-default").unwrap();
    let spec = DetectorSpec::builder()
        .upscale(2.0)
        .hit_threshold(-6.0)
        .grouping(Grouping::None)
        .build()
        .unwrap();
    let det = Detector::new(model, spec).unwrap();
    let found = det.detect_gray(&img).unwrap();
    assert!(!found.is_empty());
    for d in &found {
        // Smallest window at 2x upscale is 32x64 input pixels; everything is clipped to the 200x150 input.
        assert!(
            d.window.w >= 31.9 && d.window.h >= 63.9
                || d.window.right() >= 199.0
                || d.window.bottom() >= 149.0,
            "{:?}",
            d.window
        );
        assert!(d.window.right() <= 200.0 + 1e-9 && d.window.bottom() <= 150.0 + 1e-9);
        assert!(d.person.w < d.window.w + 1e-9 && d.person.h <= d.window.h + 1e-9);
    }
    assert_eq!(det.levels(200, 150)[0].width, 400);
}
