//! 10,000 frames × 20 people: frame metrics + curves + CLEAR-MOT / IDF1 (target: < 2 s), and the parts.

use sunlit_core::BBox;
use sunlit_eval::annotations::{parse_ground_truth, parse_predictions, GroundTruth, Predictions};
use sunlit_eval::evaluate::{evaluate, EvalSpec, PredictionSet};
use sunlit_eval::mot::{evaluate_tracks, TrackBox};

fn main() {
    divan::main();
}

const FRAMES: u64 = 10_000;
const PEOPLE: u64 = 20;

struct Data {
    gt_text: String,
    pred_text: String,
    gt: GroundTruth,
    pred: Predictions,
    gt_tracks: Vec<TrackBox>,
    hyp_tracks: Vec<TrackBox>,
}

fn data() -> &'static Data {
    static D: std::sync::OnceLock<Data> = std::sync::OnceLock::new();
    D.get_or_init(|| {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut gt_text = String::new();
        let mut pred_text = String::new();
        let (mut gt_tracks, mut hyp_tracks) = (Vec::new(), Vec::new());
        for f in 1..=FRAMES {
            for p in 0..PEOPLE {
                // people on a 5 x 4 grid, drifting
                let x = (p % 5) as f64 * 120.0 + (f % 50) as f64;
                let y = (p / 5) as f64 * 110.0;
                let b = BBox::new(x, y, 40.0, 100.0);
                gt_text.push_str(&format!("{f},{},{x},{y},40,100,1,1,1\n", p + 1));
                gt_tracks.push(TrackBox {
                    frame: f,
                    id: p + 1,
                    bbox: b,
                });
                if rnd() < 0.9 {
                    let h = BBox::new(x + rnd() * 8.0 - 4.0, y + rnd() * 8.0 - 4.0, 40.0, 100.0);
                    let id = if rnd() < 0.01 { 1000 + p } else { p + 1 };
                    pred_text.push_str(&format!(
                        "{f},{id},{},{},40,100,{},-1,-1,-1\n",
                        h.x,
                        h.y,
                        rnd()
                    ));
                    hyp_tracks.push(TrackBox {
                        frame: f,
                        id,
                        bbox: h,
                    });
                }
            }
            if rnd() < 0.5 {
                let (x, y) = (rnd() * 600.0, rnd() * 400.0);
                pred_text.push_str(&format!(
                    "{f},5000,{x},{y},40,100,{},-1,-1,-1\n",
                    rnd() * 0.5
                ));
                hyp_tracks.push(TrackBox {
                    frame: f,
                    id: 5000,
                    bbox: BBox::new(x, y, 40.0, 100.0),
                });
            }
        }
        let gt = parse_ground_truth(&gt_text).unwrap();
        let pred = parse_predictions(&pred_text).unwrap();
        Data {
            gt_text,
            pred_text,
            gt,
            pred,
            gt_tracks,
            hyp_tracks,
        }
    })
}

/// Everything `sunlit eval` computes (frame metrics, curves, tracking) on parsed files.
#[divan::bench(sample_count = 10)]
fn evaluate_10k_frames_20_people(b: divan::Bencher) {
    let d = data();
    let sets = [PredictionSet::new("tracker", d.pred.clone())];
    b.bench(|| evaluate(&d.gt, &sets, &EvalSpec::default()).unwrap());
}

/// Parsing both files (400k lines of text).
#[divan::bench(sample_count = 10)]
fn parse_10k_frames_20_people(b: divan::Bencher) {
    let d = data();
    b.bench(|| {
        (
            parse_ground_truth(&d.gt_text).unwrap(),
            parse_predictions(&d.pred_text).unwrap(),
        )
    });
}

/// CLEAR-MOT + IDF1 alone.
#[divan::bench(sample_count = 10)]
fn mot_10k_frames_20_people(b: divan::Bencher) {
    let d = data();
    b.bench(|| evaluate_tracks(&d.gt_tracks, &d.hyp_tracks, 0.5));
}

/// CLEAR-MOT + IDF1 when the tracker restarts every track every 10 frames (20,000 hypothesis ids).
#[divan::bench(sample_count = 10)]
fn mot_10k_frames_fragmented_ids(b: divan::Bencher) {
    let d = data();
    let hyp: Vec<TrackBox> = d
        .hyp_tracks
        .iter()
        .map(|t| TrackBox {
            id: t.id * 100_000 + t.frame / 10,
            ..*t
        })
        .collect();
    b.bench(|| evaluate_tracks(&d.gt_tracks, &hyp, 0.5));
}
