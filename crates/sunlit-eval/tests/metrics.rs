//! Every metric on small hand-computed cases, each number written out.

use sunlit_core::BBox;
use sunlit_eval::annotations::{parse_ground_truth, parse_predictions};
use sunlit_eval::curves::{fppi_references, Curves};
use sunlit_eval::evaluate::{evaluate, EvalSpec, PredictionSet};
use sunlit_eval::frames::Counts;
use sunlit_eval::matching::{match_boxes, MatchOn, MatchSpec, Outcome};
use sunlit_eval::mot::{evaluate_tracks, TrackBox};

fn spec() -> MatchSpec {
    MatchSpec::new(0.5, MatchOn::Box).unwrap()
}

const A: BBox = BBox::new(0.0, 0.0, 10.0, 20.0);
const B: BBox = BBox::new(100.0, 0.0, 10.0, 20.0);

#[test]
fn empty_frame_without_predictions_is_properly_labelled() {
    let m = match_boxes(&[], &[], &[], &[], &spec());
    assert_eq!((m.tp, m.fp, m.fn_, m.ignored, m.num_gt), (0, 0, 0, 0, 0));
    let mut c = Counts::default();
    c.add_frame(m.tp, m.fp, m.fn_);
    assert_eq!((c.frames, c.properly_labelled), (1, 1));
    assert_eq!(c.ratio(), Some(1.0));
    assert_eq!((c.precision(), c.recall(), c.f1()), (None, None, None));
}

#[test]
fn frame_with_people_and_no_predictions() {
    let m = match_boxes(&[A, B], &[], &[], &[], &spec());
    assert_eq!((m.tp, m.fp, m.fn_), (0, 0, 2));
    let mut c = Counts::default();
    c.add_frame(m.tp, m.fp, m.fn_);
    assert_eq!(c.ratio(), Some(0.0));
    assert_eq!(c.precision(), None);
    assert_eq!(c.recall(), Some(0.0));
    assert_eq!(c.f1(), Some(0.0));
}

#[test]
fn false_alarm_on_an_empty_frame() {
    let m = match_boxes(&[], &[], &[], &[(A, 0.3)], &spec());
    assert_eq!((m.tp, m.fp, m.fn_), (0, 1, 0));
}

#[test]
fn duplicates_give_one_match_and_false_positives() {
    // three detections on one person: the best-scored one matches, the others are false positives
    let preds = [
        (BBox::new(0.0, 1.0, 10.0, 20.0), 0.5),
        (A, 0.9),
        (BBox::new(1.0, 0.0, 10.0, 20.0), 0.7),
    ];
    let m = match_boxes(&[A], &[], &[], &preds, &spec());
    assert_eq!((m.tp, m.fp, m.fn_), (1, 2, 0));
    assert_eq!(
        m.outcomes.iter().map(|o| o.1).collect::<Vec<_>>(),
        [
            Outcome::FalsePositive,
            Outcome::TruePositive,
            Outcome::FalsePositive
        ]
    );
    assert_eq!(m.gt_of, [None, Some(0), None]);
}

#[test]
fn greedy_by_score_not_by_overlap() {
    // P1 (score 0.9) has IoU 0.6 with A (w 6 of 10 -> 120/200), P2 (0.5) IoU 1.0: P1 takes A, P2 is false.
    let p1 = BBox::new(0.0, 0.0, 6.0, 20.0);
    assert!((p1.iou(&A) - 0.6).abs() < 1e-12);
    let m = match_boxes(&[A], &[], &[], &[(A, 0.5), (p1, 0.9)], &spec());
    assert_eq!((m.tp, m.fp), (1, 1));
    assert_eq!(m.outcomes[1].1, Outcome::TruePositive);
    // and a prediction overlapping two people takes the one it overlaps most
    let g1 = BBox::new(0.0, 0.0, 10.0, 10.0);
    let g2 = BBox::new(4.0, 0.0, 10.0, 10.0);
    let p = BBox::new(3.0, 0.0, 10.0, 10.0); // IoU 70/130 = 0.538 with g1, 90/110 = 0.818 with g2
    let m = match_boxes(&[g1, g2], &[], &[], &[(p, 1.0)], &spec());
    assert_eq!(m.gt_of, [Some(1)]);
    assert_eq!((m.tp, m.fp, m.fn_), (1, 0, 1));
}

#[test]
fn threshold_is_inclusive_and_configurable() {
    let half = BBox::new(0.0, 0.0, 5.0, 20.0); // IoU exactly 0.5
    assert_eq!(match_boxes(&[A], &[], &[], &[(half, 1.0)], &spec()).tp, 1);
    let strict = MatchSpec::new(0.6, MatchOn::Box).unwrap();
    assert_eq!(match_boxes(&[A], &[], &[], &[(half, 1.0)], &strict).fp, 1);
    assert!(MatchSpec::new(0.0, MatchOn::Box).is_err());
    assert!(MatchSpec::new(1.5, MatchOn::Window).is_err());
    assert!(MatchSpec::new(f64::NAN, MatchOn::Box).is_err());
}

#[test]
fn ignore_regions_and_ignore_boxes() {
    let region = BBox::new(200.0, 0.0, 100.0, 100.0);
    let inside = BBox::new(210.0, 10.0, 10.0, 20.0); // ioa 1.0
    let edge = BBox::new(296.0, 10.0, 10.0, 20.0); // ioa 4/10 = 0.4 < 0.5: a false positive
    let on_ignored = BBox::new(100.0, 1.0, 10.0, 20.0);
    let m = match_boxes(
        &[A, B],
        &[false, true],
        &[region],
        &[(inside, 0.9), (edge, 0.8), (on_ignored, 0.7), (A, 0.6)],
        &spec(),
    );
    assert_eq!((m.tp, m.fp, m.fn_, m.ignored, m.num_gt), (1, 1, 0, 2, 1));
    assert_eq!(
        m.outcomes.iter().map(|o| o.1).collect::<Vec<_>>(),
        [
            Outcome::Ignored,
            Outcome::FalsePositive,
            Outcome::Ignored,
            Outcome::TruePositive
        ]
    );
    // an ignored person nobody detects is no miss
    let m = match_boxes(&[A, B], &[false, true], &[], &[(A, 1.0)], &spec());
    assert_eq!((m.tp, m.fp, m.fn_), (1, 0, 0));
}

#[test]
fn counts_ratio_precision_recall_f1() {
    let mut c = Counts::default();
    c.add_frame(2, 0, 0); // properly labelled
    c.add_frame(1, 1, 0); // false alarm
    c.add_frame(0, 0, 1); // miss
    c.add_frame(0, 0, 0); // empty, quiet: properly labelled
    assert_eq!(
        (c.frames, c.properly_labelled, c.tp, c.fp, c.fn_),
        (4, 2, 3, 1, 1)
    );
    assert_eq!(c.ratio(), Some(0.5));
    assert_eq!(c.precision(), Some(0.75));
    assert_eq!(c.recall(), Some(0.75));
    assert_eq!(c.f1(), Some(0.75));
}

#[test]
fn ap_and_log_average_miss_rate_by_hand() {
    use Outcome::{FalsePositive as F, TruePositive as T};
    // 4 people in 8 images; detections by score T F T F F T.
    let scored = [(0.9, T), (0.8, F), (0.7, T), (0.6, F), (0.5, F), (0.4, T)];
    let c = Curves::from_scored(&scored, 4, 8);
    let fm: Vec<(f64, f64)> = c.mr_fppi.iter().map(|p| (p.fppi, p.miss_rate)).collect();
    assert_eq!(
        fm,
        [
            (0.0, 1.0),
            (0.0, 0.75),
            (0.125, 0.75),
            (0.125, 0.5),
            (0.25, 0.5),
            (0.375, 0.5),
            (0.375, 0.25)
        ]
    );
    // Envelope precision at recalls .25, .5, .75 is 1, 2/3, 1/2: AP = .25 + .25*2/3 + .25*.5 = 13/24.
    assert!((c.ap.unwrap() - 13.0 / 24.0).abs() < 1e-12);
    // References 0.01..0.1 (5) see MR .75, 0.178 and 0.316 see .5, 0.562 and 1 see .25.
    let expected = (5.0 * 0.75f64.ln() + 2.0 * 0.5f64.ln() + 2.0 * 0.25f64.ln()) / 9.0;
    assert!((c.lamr.unwrap() - expected.exp()).abs() < 1e-12);
    assert!((c.lamr.unwrap() - 0.536_911_773_055_366).abs() < 1e-12);
    // Ignored detections leave the curves alone; no ground truth: no AP.
    let with_ignored = Curves::from_scored(
        &[
            (0.95, Outcome::Ignored),
            (0.9, T),
            (0.8, F),
            (0.7, T),
            (0.6, F),
            (0.5, F),
            (0.4, T),
        ],
        4,
        8,
    );
    assert_eq!(with_ignored.lamr, c.lamr);
    assert_eq!(Curves::from_scored(&[(0.5, F)], 0, 3).ap, None);
}

#[test]
fn tied_scores_enter_together() {
    use Outcome::{FalsePositive as F, TruePositive as T};
    let c = Curves::from_scored(&[(0.5, F), (0.5, T)], 1, 1);
    assert_eq!(c.mr_fppi.len(), 2);
    assert_eq!(
        (c.mr_fppi[1].tp, c.mr_fppi[1].fp, c.mr_fppi[1].precision),
        (1, 1, 0.5)
    );
    assert_eq!(c.ap, Some(0.5));
}

/// An independent re-implementation: for each reference, try every score threshold and keep the lowest miss
/// rate among thresholds whose FPPI does not exceed the reference.
fn lamr_brute(scored: &[(f64, bool)], num_gt: usize, num_images: usize) -> f64 {
    let mut thresholds: Vec<f64> = scored.iter().map(|s| s.0).collect();
    thresholds.push(f64::INFINITY);
    let mut sum = 0.0;
    for k in 0..9 {
        let r = 10f64.powf(-2.0 + 0.25 * k as f64);
        let mut best = 1.0f64;
        for &t in &thresholds {
            let tp = scored.iter().filter(|s| s.0 >= t && s.1).count();
            let fp = scored.iter().filter(|s| s.0 >= t && !s.1).count();
            if fp as f64 / num_images as f64 <= r {
                best = best.min(1.0 - tp as f64 / num_gt as f64);
            }
        }
        sum += best.max(1e-10).ln();
    }
    (sum / 9.0).exp()
}

#[test]
fn log_average_miss_rate_equals_independent_reimplementation() {
    let mut s = 0x1234_5678_9abc_def1u64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        s
    };
    assert_eq!(fppi_references()[0], 0.01);
    for case in 0..40 {
        let n = 5 + (next() % 300) as usize;
        let num_images = 10 + (next() % 200) as usize;
        let scored: Vec<(f64, bool)> = (0..n)
            .map(|_| ((next() % 50) as f64 / 50.0, next() % 3 != 0))
            .collect();
        let tps = scored.iter().filter(|s| s.1).count();
        let num_gt = tps + (next() % 30) as usize + 1;
        let out: Vec<(f64, Outcome)> = scored
            .iter()
            .map(|&(sc, t)| {
                (
                    sc,
                    if t {
                        Outcome::TruePositive
                    } else {
                        Outcome::FalsePositive
                    },
                )
            })
            .collect();
        let ours = Curves::from_scored(&out, num_gt, num_images).lamr.unwrap();
        let theirs = lamr_brute(&scored, num_gt, num_images);
        assert!(
            (ours - theirs).abs() < 1e-3,
            "case {case}: {ours} vs {theirs}"
        );
    }
}

#[test]
fn tracking_by_hand() {
    // Object 1 at A, object 2 at B, frames 1..5. Hypothesis 10 follows 1, is lost in frame 3, and 1 comes back
    // as hypothesis 11 (a switch and a fragmentation); 20 follows 2 throughout; 99 is a false alarm in frame 5.
    let t = |frame, id, bbox| TrackBox { frame, id, bbox };
    let far = BBox::new(300.0, 300.0, 10.0, 20.0);
    let gt: Vec<_> = (1..=5).flat_map(|f| [t(f, 1, A), t(f, 2, B)]).collect();
    let mut hyp = vec![
        t(1, 10, A),
        t(1, 20, B),
        t(2, 10, A),
        t(2, 20, B),
        t(3, 20, B),
        t(4, 11, A),
        t(4, 20, B),
    ];
    hyp.extend([t(5, 11, A), t(5, 20, B), t(5, 99, far)]);
    let m = evaluate_tracks(&gt, &hyp, 0.5);
    assert_eq!(
        (
            m.num_objects,
            m.num_predictions,
            m.num_frames,
            m.num_unique_objects
        ),
        (10, 10, 5, 2)
    );
    assert_eq!(
        (
            m.num_matches,
            m.id_switches,
            m.num_misses,
            m.num_false_positives
        ),
        (8, 1, 1, 1)
    );
    assert_eq!(m.fragmentations, 1);
    // object 1 tracked 4 of 5 frames = 0.8 → mostly tracked; object 2 5 of 5
    assert_eq!(
        (m.mostly_tracked, m.partially_tracked, m.mostly_lost),
        (2, 0, 0)
    );
    assert!((m.mota - 0.7).abs() < 1e-12); // 1 - (1 + 1 + 1) / 10
    assert_eq!(m.motp, 0.0); // exact boxes
    assert!((m.precision - 0.9).abs() < 1e-12 && (m.recall - 0.9).abs() < 1e-12);
    // identities: 1↔10 (2 frames) or 1↔11 (2), 2↔20 (5): IDTP 7, IDF1 = 14 / 20
    assert_eq!((m.idtp, m.idfp, m.idfn), (7, 3, 3));
    assert!(
        (m.idf1 - 0.7).abs() < 1e-12 && (m.idp - 0.7).abs() < 1e-12 && (m.idr - 0.7).abs() < 1e-12
    );
    // MOTP with offsets: hypothesis shifted by 2 px on a 10 px wide box: IoU 160/240, distance 1/3
    let m = evaluate_tracks(
        &[t(1, 1, A)],
        &[t(1, 5, BBox::new(2.0, 0.0, 10.0, 20.0))],
        0.5,
    );
    assert!((m.motp - 1.0 / 3.0).abs() < 1e-12);
    // nothing at all
    let m = evaluate_tracks(&[], &[], 0.5);
    assert!(m.mota.is_nan() && m.num_objects == 0);
}

#[test]
fn evaluate_groups_by_condition_and_modality() {
    // Two conditions; colour finds the person only in daylight, IR in both; frame 4 is empty.
    let gt = parse_ground_truth(concat!(
        r#"{"frame":1,"condition":"dark","illuminance_lux":2,"boxes":[{"box":[0,0,10,20],"id":1}]}"#,
        "\n",
        r#"{"frame":2,"condition":"dark","illuminance_lux":4,"boxes":[{"box":[0,0,10,20],"id":1}]}"#,
        "\n",
        r#"{"frame":3,"condition":"direct","illuminance_lux":80000,"boxes":[{"box":[0,0,10,20],"id":1},{"box":[100,0,10,20],"visible":false}]}"#,
        "\n",
        r#"{"frame":4,"condition":"direct","illuminance_lux":80000}"#,
        "\n"
    ))
    .unwrap();
    let det = |f: u64, m: &str, boxes: &[[f64; 4]]| {
        let d: Vec<String> = boxes
            .iter()
            .map(|b| format!(r#"{{"window":{b:?},"box":{b:?},"score":1.0,"kept":true}}"#))
            .collect();
        format!(
            r#"{{"frame":{f},"timestamp_ns":{f},"modality":"{m}","detections":[{}]}}"#,
            d.join(",")
        )
    };
    let color = [
        det(1, "color", &[]),
        det(2, "color", &[[50.0, 50.0, 10.0, 20.0]]),
        det(3, "color", &[[0.0, 0.0, 10.0, 20.0]]),
        det(4, "color", &[]),
    ]
    .join("\n");
    let ir = [
        det(1, "ir", &[[0.0, 0.0, 10.0, 20.0]]),
        det(2, "ir", &[[0.0, 0.0, 10.0, 20.0]]),
        det(3, "ir", &[[0.0, 0.0, 10.0, 20.0], [100.0, 0.0, 10.0, 20.0]]),
        det(4, "ir", &[[5.0, 5.0, 10.0, 20.0]]),
    ]
    .join("\n");
    let sets = [
        PredictionSet::new("color", parse_predictions(&color).unwrap()),
        PredictionSet::new("ir", parse_predictions(&ir).unwrap()),
    ];
    let r = evaluate(&gt, &sets, &EvalSpec::default()).unwrap();
    assert_eq!(
        r.conditions
            .iter()
            .map(|c| c.condition.as_str())
            .collect::<Vec<_>>(),
        ["dark", "direct"]
    );
    assert_eq!(r.conditions[0].illuminance_lux, Some(3.0));
    let dark = &r.conditions[0].counts;
    // colour in the dark: frame 1 miss, frame 2 miss + false alarm → ratio 0, F1 0
    assert_eq!(
        (
            dark[0].tp,
            dark[0].fp,
            dark[0].fn_,
            dark[0].properly_labelled
        ),
        (0, 1, 2, 0)
    );
    assert_eq!((dark[0].ratio(), dark[0].f1()), (Some(0.0), Some(0.0)));
    // IR in the dark: both found → ratio 1, F1 1
    assert_eq!((dark[1].ratio(), dark[1].f1()), (Some(1.0), Some(1.0)));
    let direct = &r.conditions[1].counts;
    // colour in sun: frame 3 found, frame 4 empty → ratio 1
    assert_eq!(
        (direct[0].tp, direct[0].fp, direct[0].fn_, direct[0].ratio()),
        (1, 0, 0, Some(1.0))
    );
    // IR in sun: frame 3 found (the box on the invisible person is ignored), frame 4 false alarm → ratio 0.5,
    // F1 = 2/(2+1) = 2/3
    assert_eq!(
        (direct[1].tp, direct[1].fp, direct[1].fn_, direct[1].ratio()),
        (1, 1, 0, Some(0.5))
    );
    assert!((direct[1].f1().unwrap() - 2.0 / 3.0).abs() < 1e-12);
    assert_eq!(r.sets[1].frames[2].ignored, 1);
    let table = sunlit_eval::report::table(&r);
    assert!(table.contains("ratio color / ir"), "{table}");
    assert!(
        table.lines().nth(1).unwrap().contains("0.000 / 1.000"),
        "{table}"
    );
}

#[test]
fn unknown_frames_are_errors_with_the_prediction_line() {
    let gt = parse_ground_truth("1,1,0,0,10,20,1,1,1\n2,1,0,0,10,20,1,1,1\n").unwrap();
    let pred = parse_predictions("1,5,0,0,10,20,1,-1,-1,-1\n7,5,0,0,10,20,1,-1,-1,-1\n").unwrap();
    let e = evaluate(&gt, &[PredictionSet::new("t", pred)], &EvalSpec::default()).unwrap_err();
    assert_eq!(e.line(), Some(2));
    assert!(e.to_string().contains("frame 7"), "{e}");
    // images matched by file stem
    let gt =
        parse_ground_truth(r#"{"image":"seq/img_001.png","boxes":[{"box":[0,0,10,20]}]}"#).unwrap();
    let ok = parse_predictions(r#"{"image":"/data/img_001.jpg","width":64,"height":64,"detections":[{"window":[0,0,10,20],"box":[0,0,10,20],"score":2.0}]}"#).unwrap();
    let r = evaluate(&gt, &[PredictionSet::new("c", ok)], &EvalSpec::default()).unwrap();
    assert_eq!(r.sets[0].overall.tp, 1);
    let bad = parse_predictions(
        "\n{\"image\":\"img_002.png\",\"width\":64,\"height\":64,\"detections\":[]}",
    )
    .unwrap();
    assert_eq!(
        evaluate(&gt, &[PredictionSet::new("c", bad)], &EvalSpec::default())
            .unwrap_err()
            .line(),
        Some(2)
    );
}

#[test]
fn min_score_thresholds_frame_metrics_but_not_curves() {
    let gt = parse_ground_truth("1,1,0,0,10,20\n2,1,0,0,10,20\n").unwrap();
    // frame 1: hit at 0.9; frame 2: hit at 0.2 and a false alarm at 0.6
    let pred =
        parse_predictions("1,1,0,0,10,20,0.9\n2,1,0,0,10,20,0.2\n2,2,50,0,10,20,0.6\n").unwrap();
    let sets = [PredictionSet::new("t", pred)];
    let all = evaluate(&gt, &sets, &EvalSpec::default()).unwrap();
    assert_eq!(
        (
            all.sets[0].overall.tp,
            all.sets[0].overall.fp,
            all.sets[0].overall.fn_
        ),
        (2, 1, 0)
    );
    let spec = EvalSpec::new(MatchSpec::default(), Some(0.5)).unwrap();
    let cut = evaluate(&gt, &sets, &spec).unwrap();
    // at ≥ 0.5 frame 2 keeps only the false alarm: TP 1, FP 1, FN 1; ratio 1/2
    let c = cut.sets[0].overall;
    assert_eq!((c.tp, c.fp, c.fn_, c.ratio()), (1, 1, 1, Some(0.5)));
    // curves still see all three: AP = 0.5 * 1 + 0.5 * 2/3
    assert_eq!(cut.sets[0].curves, all.sets[0].curves);
    assert!((cut.sets[0].curves.ap.unwrap() - (0.5 + 0.5 * 2.0 / 3.0)).abs() < 1e-12);
    assert!(EvalSpec::new(MatchSpec::default(), Some(f64::NAN)).is_err());
}

#[test]
fn tracking_from_files_drops_ignored() {
    // MOT gt with a distractor (class 8) and a results file with a track on it: the track is not a false positive.
    let gt =
        parse_ground_truth("1,1,0,0,10,20,1,1,1\n1,2,100,0,10,20,1,8,1\n2,1,0,0,10,20,1,1,1\n")
            .unwrap();
    let pred = parse_predictions(
        "1,5,0,0,10,20,1,-1,-1,-1\n1,6,100,0,10,20,1,-1,-1,-1\n2,5,0,0,10,20,1,-1,-1,-1\n",
    )
    .unwrap();
    let r = evaluate(&gt, &[PredictionSet::new("t", pred)], &EvalSpec::default()).unwrap();
    let m = r.sets[0].tracking.as_ref().unwrap();
    assert_eq!(
        (
            m.num_objects,
            m.num_matches,
            m.num_false_positives,
            m.num_misses
        ),
        (2, 2, 0, 0)
    );
    assert_eq!(m.mota, 1.0);
}

mod props {
    use super::*;
    use proptest::prelude::*;

    fn boxes() -> impl Strategy<Value = Vec<(f64, f64, f64, f64, f64)>> {
        proptest::collection::vec(
            (
                0.0..200.0f64,
                0.0..100.0f64,
                5.0..60.0f64,
                5.0..120.0f64,
                0.0..1.0f64,
            ),
            0..12,
        )
    }

    proptest! {
        #[test]
        fn matching_accounts_for_every_box(gt in boxes(), pr in boxes(), ign in proptest::collection::vec(any::<bool>(), 12)) {
            let g: Vec<BBox> = gt.iter().map(|b| BBox::new(b.0, b.1, b.2, b.3)).collect();
            let p: Vec<(BBox, f64)> = pr.iter().map(|b| (BBox::new(b.0, b.1, b.2, b.3), b.4)).collect();
            let m = match_boxes(&g, &ign[..g.len()], &[], &p, &spec());
            prop_assert_eq!(m.tp + m.fp + m.ignored, p.len());
            prop_assert_eq!(m.tp + m.fn_, m.num_gt);
            // each object matched at most once, only non-ignored ones, at IoU >= 0.5
            let mut used: Vec<usize> = m.gt_of.iter().flatten().copied().collect();
            used.sort_unstable();
            let n = used.len();
            used.dedup();
            prop_assert_eq!(used.len(), n);
            for (k, g_idx) in m.gt_of.iter().enumerate() {
                if let Some(gi) = g_idx {
                    prop_assert!(!ign[*gi]);
                    prop_assert!(p[k].0.iou(&g[*gi]) >= 0.5);
                }
            }
        }

        #[test]
        fn perfect_tracker_scores_perfectly(gt in boxes(), frames in 1u64..6) {
            let t: Vec<TrackBox> = (1..=frames)
                .flat_map(|f| gt.iter().enumerate().map(move |(k, b)| TrackBox { frame: f, id: k as u64, bbox: BBox::new(b.0, b.1, b.2, b.3) }))
                .collect();
            let m = evaluate_tracks(&t, &t, 0.5);
            if !t.is_empty() {
                prop_assert_eq!(m.mota, 1.0);
                prop_assert_eq!(m.idf1, 1.0);
                prop_assert_eq!(m.id_switches, 0);
                prop_assert!(m.motp.abs() < 1e-12);
                prop_assert_eq!(m.mostly_tracked, gt.len());
            }
        }
    }
}

#[test]
fn detect_output_against_frame_numbered_ground_truth_pairs_by_the_number_in_the_image_name() {
    // MOT ground truth counts frames from 1; a detect run over img1/000001.jpg … names images
    let gt = parse_ground_truth("1,1,0,0,10,20,1,1,1\n2,1,50,0,10,20,1,1,1\n").unwrap();
    let line = |img: &str, x: f64| {
        format!(
            r#"{{"image":"{img}","width":64,"height":64,"detections":[{{"window":[{x},0,10,20],"box":[{x},0,10,20],"score":1.0}}]}}"#
        )
    };
    let mot_named = parse_predictions(&format!(
        "{}\n{}\n",
        line("img1/000001.jpg", 0.0),
        line("img1/000002.jpg", 50.0)
    ))
    .unwrap();
    let set = PredictionSet::new("detect", mot_named);
    let r = evaluate(&gt, std::slice::from_ref(&set), &EvalSpec::default()).unwrap();
    let c = r.sets[0].overall;
    assert_eq!((c.tp, c.fp, c.fn_), (2, 0, 0));

    // a sequence counted from 0 needs an offset of 1; without it frame 0 is not in the ground truth, and the
    // error says which number the name gave
    let from_zero = parse_predictions(&format!(
        "{}\n{}\n",
        line("frame_0000.png", 0.0),
        line("frame_0001.png", 50.0)
    ))
    .unwrap();
    let set = PredictionSet::new("detect", from_zero);
    let e = evaluate(&gt, std::slice::from_ref(&set), &EvalSpec::default()).unwrap_err();
    assert!(
        e.to_string().contains("frame_0000.png") && e.to_string().contains("frame 0"),
        "{e}"
    );
    let spec = EvalSpec::default().with_frame_offset(1);
    let r = evaluate(&gt, &[set], &spec).unwrap();
    let c = r.sets[0].overall;
    assert_eq!((c.tp, c.fp, c.fn_), (2, 0, 0));
    assert_eq!(
        sunlit_eval::evaluate::trailing_frame_number("a/b/frame_0042.png"),
        Some(42)
    );
    assert_eq!(
        sunlit_eval::evaluate::trailing_frame_number("left.png"),
        None
    );
}
