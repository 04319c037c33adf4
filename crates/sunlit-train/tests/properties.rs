//! Properties of the metrics and grouping, and robustness of the model parser against mutated files.

use proptest::prelude::*;
use sunlit_core::BBox;
use sunlit_train::hog::group_rectangles;
use sunlit_train::metrics::DetCurve;
use sunlit_train::model::SunlitModel;
use sunlit_train::rng::SplitMix64;

proptest! {
    #[test]
    fn det_curve_is_monotone(pos in prop::collection::vec(-3.0..3.0f64, 1..40), neg in prop::collection::vec(-3.0..3.0f64, 0..40), extra in 0usize..1000) {
        let det = DetCurve::from_scores(&pos, &neg, neg.len() + extra);
        for w in det.points.windows(2) {
            prop_assert!(w[1].fppw >= w[0].fppw);
            prop_assert!(w[1].miss_rate <= w[0].miss_rate);
        }
        let last = det.points.last().unwrap();
        prop_assert_eq!(last.miss_rate, 0.0);
        let a = det.miss_rate_at_fppw(0.01).unwrap();
        let b = det.miss_rate_at_fppw(0.1).unwrap();
        prop_assert!(b <= a);
    }

    #[test]
    fn grouping_keeps_boxes_inside_the_hull_of_the_raw_boxes(
        boxes in prop::collection::vec((0.0..300.0f64, 0.0..300.0f64, 0.5..2.0f64, -1.0..2.0f64), 0..30)
    ) {
        let raw: Vec<(BBox, f64)> = boxes.iter().map(|&(x, y, s, w)| (BBox::new(x.round(), y.round(), (64.0 * s).round(), (128.0 * s).round()), w)).collect();
        let g = group_rectangles(&raw, 2, 0.2);
        prop_assert!(g.len() <= raw.len() / 3);
        let max_w = raw.iter().map(|r| r.1).fold(f64::NEG_INFINITY, f64::max);
        for (b, w) in &g {
            prop_assert!(*w <= max_w);
            prop_assert!(b.x >= -0.5 && b.y >= -0.5 && b.right() <= 300.0 + 256.0 + 0.5 && b.bottom() <= 300.0 + 512.0 + 0.5);
        }
    }
}

#[test]
fn mutated_model_files_are_errors_not_panics() {
    let m = SunlitModel::new(
        "m",
        sunlit_hog::HogParams::default(),
        vec![0.25; 3780],
        -1.0,
        None,
    )
    .unwrap();
    let good = m.to_json().unwrap().into_bytes();
    let mut rng = SplitMix64::new(99);
    let mut accepted = 0;
    for _ in 0..3000 {
        let mut b = good.clone();
        for _ in 0..1 + rng.below(4) {
            let i = rng.below(b.len());
            match rng.below(3) {
                0 => b[i] = rng.below(256) as u8,
                1 => {
                    b.remove(i);
                }
                _ => b.truncate(i),
            }
        }
        if let Ok(text) = std::str::from_utf8(&b) {
            if let Ok(parsed) = SunlitModel::from_json(text) {
                // Whatever parses is a usable model.
                assert_eq!(parsed.weights.len(), 3780);
                parsed.to_hog_model().unwrap();
                accepted += 1;
            }
        }
    }
    // Most single-byte edits inside numbers still parse; most others fail: both paths were exercised.
    assert!(accepted > 0 && accepted < 3000, "{accepted}");
}
