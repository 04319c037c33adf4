//! Scoring around a known box: every window scored equals the whole-pyramid detector's score for the same window,
//! at the one or two levels that match the box's scale.
use proptest::prelude::*;
use sunlit_core::{BBox, Gray8, Image, Rgb8};
use sunlit_hog::{AroundScores, AroundSpec, Detector, DetectorSpec, Model};

fn texture_rgb(w: usize, h: usize, seed: usize) -> Image<Rgb8> {
    let mut data = Vec::with_capacity(w * h * 3);
    for y in 0..h {
        for x in 0..w {
            let v = ((x * x + 3 * y * y + seed) / 7 + x * y / 3) ^ (x / 5 + y / 9 + seed);
            data.extend_from_slice(&[
                (v % 256) as u8,
                ((v / 3 + x) % 256) as u8,
                ((v / 7 + y) % 256) as u8,
            ]);
        }
    }
    Image::from_vec(w, h, data).unwrap()
}

fn gray(img: &Image<Rgb8>) -> Image<Gray8> {
    let s = img.as_slice();
    Image::from_fn(img.width(), img.height(), |x, y| {
        s[3 * (y * img.width() + x) + 1]
    })
}

/// Every window of `around` against the full level maps, bit for bit; `stride` is the detector's window stride.
fn check_equal(
    around: &AroundScores,
    stride: (usize, usize),
    full: impl Fn(usize) -> sunlit_hog::ScoreMap,
) {
    for lv in &around.levels {
        let f = full(lv.level);
        let at = (
            f.origin.0 + (lv.first.0 * stride.0) as isize,
            f.origin.1 + (lv.first.1 * stride.1) as isize,
        );
        assert_eq!(lv.map.origin, at, "level {}", lv.level);
        assert!(lv.first.0 + lv.map.nx <= f.nx && lv.first.1 + lv.map.ny <= f.ny);
        for j in 0..lv.map.ny {
            for i in 0..lv.map.nx {
                let a = lv.map.scores[j * lv.map.nx + i];
                let b = f.scores[(lv.first.1 + j) * f.nx + lv.first.0 + i];
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "level {} window ({i}, {j}) + {:?}: {a} vs {b}",
                    lv.level,
                    lv.first
                );
            }
        }
    }
}

#[test]
fn scores_equal_the_whole_pyramid_for_the_same_windows() {
    let img = texture_rgb(400, 330, 3);
    let g = gray(&img);
    for spec in [
        DetectorSpec::default(),
        DetectorSpec::builder()
            .padding(16, 16)
            .scale(1.1)
            .build()
            .unwrap(),
        DetectorSpec::builder()
            .win_stride(4, 4)
            .upscale(1.5)
            .build()
            .unwrap(),
    ] {
        let det = Detector::new(Model::builtin("opencv-default").unwrap(), spec).unwrap();
        for b in [
            BBox::new(150.0, 60.0, 50.0, 130.0),
            BBox::new(-20.0, 100.0, 40.0, 100.0),
            BBox::new(300.0, 10.0, 90.0, 300.0),
            BBox::new(10.0, 10.0, 20.0, 40.0),
        ] {
            for lv in [1, 2] {
                let around = AroundSpec::new(0.3, lv).unwrap();
                let a = det.score_around_rgb(&img, &b, &around).unwrap();
                assert!(a.levels.len() <= lv);
                check_equal(&a, det.spec().win_stride(), |l| {
                    det.level_scores_rgb(&img, l).unwrap()
                });
                let a = det.score_around_gray(&g, &b, &around).unwrap();
                check_equal(&a, det.spec().win_stride(), |l| {
                    det.level_scores_gray(&g, l).unwrap()
                });
            }
        }
    }
}

#[test]
fn the_levels_bracket_the_box_scale_and_the_best_window_covers_the_box() {
    let img = texture_rgb(640, 480, 9);
    let det = Detector::new(
        Model::builtin("opencv-default").unwrap(),
        DetectorSpec::default(),
    )
    .unwrap();
    let levels = det.levels(640, 480);
    let pb = det.model().person_box();
    for h in [96.0, 150.0, 233.0, 300.0] {
        let b = BBox::new(300.0, 40.0, h * 0.4, h);
        let a = det
            .score_around_rgb(&img, &b, &AroundSpec::default())
            .unwrap();
        let f = h / pb.h;
        let ls: Vec<f64> = a.levels.iter().map(|l| levels[l.level].scale).collect();
        assert!(!ls.is_empty());
        assert!(
            ls.len() == 1 || (ls[0] <= f && f < ls[1]),
            "{h}: {ls:?} for {f}"
        );
        // The best window is one the box allows: its centre within the margin (plus a stride) of where the box
        // puts the window.
        let best = a.best.unwrap();
        let (ex, ey) = (b.x + b.w / 2.0, b.y - pb.y * f + 64.0 * f);
        let (cx, cy) = best.window.center();
        let s = best.scale;
        assert!(
            (cx - ex).abs() <= 0.25 * 64.0 * s + 8.0 * s + 1.0
                && (cy - ey).abs() <= 0.25 * 128.0 * s + 8.0 * s + 1.0,
            "{h}: {best:?} vs centre ({ex}, {ey})"
        );
        // Many fewer windows than the whole pyramid.
        let n: usize = a.levels.iter().map(|l| l.map.scores.len()).sum();
        assert!(n < 200, "{n}");
    }
}

#[test]
fn bad_boxes_and_specs_are_errors() {
    let img = texture_rgb(200, 200, 1);
    let det = Detector::new(
        Model::builtin("opencv-default").unwrap(),
        DetectorSpec::default(),
    )
    .unwrap();
    assert!(det
        .score_around_rgb(
            &img,
            &BBox::new(0.0, 0.0, 0.0, 10.0),
            &AroundSpec::default()
        )
        .is_err());
    assert!(det
        .score_around_rgb(
            &img,
            &BBox::new(f64::NAN, 0.0, 5.0, 10.0),
            &AroundSpec::default()
        )
        .is_err());
    assert!(AroundSpec::new(f64::NAN, 1).is_err() && AroundSpec::new(0.2, 3).is_err());
    // A box far outside the image: nothing to score, not an error.
    let a = det
        .score_around_rgb(
            &img,
            &BBox::new(5000.0, 5000.0, 50.0, 120.0),
            &AroundSpec::default(),
        )
        .unwrap();
    assert!(a.best.is_none());
    assert!(det
        .score_around_rgb(
            &Image::new(20, 20),
            &BBox::new(0.0, 0.0, 5.0, 10.0),
            &AroundSpec::default()
        )
        .is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn any_box_scores_as_the_whole_level(x in -60.0..400.0f64, y in -60.0..300.0f64, h in 30.0..400.0f64,
                                        aspect in 0.2..0.8f64, margin in 0.0..1.0f64, lv in 1usize..=2, seed in 0usize..50) {
        let img = texture_rgb(360, 300, seed);
        let det = Detector::new(Model::builtin("opencv-default").unwrap(), DetectorSpec::default()).unwrap();
        let a = det.score_around_rgb(&img, &BBox::new(x, y, h * aspect, h), &AroundSpec::new(margin, lv).unwrap()).unwrap();
        check_equal(&a, det.spec().win_stride(), |l| det.level_scores_rgb(&img, l).unwrap());
    }
}
