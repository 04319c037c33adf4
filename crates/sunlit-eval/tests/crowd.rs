//! Crowd-sized frames: matching work grows with the overlaps, not with the square of the boxes. The tests bound
//! the work by the step limit (a quadratic or cubic regression fails them), never by a clock; the time is in
//! `benches/eval.rs` (`crowd_frame`).

use sunlit_core::{BBox, Limits};
use sunlit_eval::matching::{match_boxes, MatchOn, MatchSpec};
use sunlit_eval::mot::{evaluate_tracks_with, TrackBox};

struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `n` person-sized boxes at random in a 1920x1080 frame (about 40 deep: far denser than any real crowd), and
/// each one again, jittered by up to `jitter` pixels, as the hypothesis.
fn crowd(n: usize, jitter: f64, seed: u64) -> (Vec<TrackBox>, Vec<TrackBox>) {
    let mut r = Rng(seed | 1);
    let mut gt = Vec::with_capacity(n);
    let mut hyp = Vec::with_capacity(n);
    for k in 0..n {
        let b = BBox::new(r.unit() * 1880.0, r.unit() * 980.0, 40.0, 100.0);
        gt.push(TrackBox {
            frame: 1,
            id: k as u64,
            bbox: b,
        });
        let j = BBox::new(
            b.x + (r.unit() - 0.5) * jitter,
            b.y + (r.unit() - 0.5) * jitter,
            40.0,
            100.0,
        );
        hyp.push(TrackBox {
            frame: 1,
            id: 100_000 + k as u64,
            bbox: j,
        });
    }
    (gt, hyp)
}

#[test]
fn a_frame_of_20000_boxes_is_matched_within_a_linear_step_budget() {
    let (gt, hyp) = crowd(20_000, 2.0, 7);
    // 200 steps per box: a dense 20,000 x 20,000 assignment would need 4e8 cells, the cubic one 8e12 steps
    let limits = Limits {
        max_assignment_steps: 200 * 40_000,
        ..Limits::DEFAULT
    };
    let m = evaluate_tracks_with(&gt, &hyp, 0.5, &limits).unwrap();
    assert_eq!(m.num_objects, 20_000);
    assert_eq!(m.num_predictions, 20_000);
    // every jittered copy overlaps its original at IoU > 0.9, so a perfect assignment exists and is found
    assert_eq!(m.num_matches, 20_000);
    assert_eq!((m.num_misses, m.num_false_positives), (0, 0));
    assert!(m.motp < 0.1, "{}", m.motp);
    let boxes: Vec<BBox> = gt.iter().map(|b| b.bbox).collect();
    let preds: Vec<(BBox, f64)> = hyp.iter().map(|b| (b.bbox, 0.5)).collect();
    let f = match_boxes(
        &boxes,
        &[],
        &[],
        &preds,
        &MatchSpec::new(0.5, MatchOn::Box).unwrap(),
    );
    // greedy matching finds nearly all (a jittered copy may take a neighbour's original first)
    assert!(f.tp > 19_000 && f.tp + f.fn_ == 20_000, "{f:?}");
}

#[test]
fn unrelated_boxes_in_a_crowd_are_bounded_too() {
    // hypotheses placed independently of the objects: large clusters where many cannot pair
    let (gt, _) = crowd(20_000, 0.0, 11);
    let (_, hyp) = crowd(15_000, 0.0, 12);
    let limits = Limits {
        max_assignment_steps: 200 * 40_000,
        ..Limits::DEFAULT
    };
    let m = evaluate_tracks_with(&gt, &hyp, 0.5, &limits).unwrap();
    assert_eq!(m.num_matches + m.num_misses, 20_000);
    assert_eq!(m.num_matches + m.num_false_positives, 15_000);
}

#[test]
fn a_pile_of_identical_boxes_is_an_error_naming_the_frame_not_a_hang() {
    let b = BBox::new(10.0, 10.0, 40.0, 100.0);
    let gt: Vec<TrackBox> = (0..3000)
        .map(|k| TrackBox {
            frame: 4,
            id: k,
            bbox: b,
        })
        .collect();
    let e = evaluate_tracks_with(&gt, &gt, 0.5, &Limits::DEFAULT)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("frame 4") && e.contains("--max-assignment-steps"),
        "{e}"
    );
}
