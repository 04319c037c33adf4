#![no_main]
//! Ground truth and predictions from one input (split at the first NUL byte), through the limited parsers and, when
//! both parse, the whole evaluation (matching, curves, CLEAR-MOT / IDF1): never a panic, never unbounded work.
use libfuzzer_sys::fuzz_target;
use sunlit_core::Limits;
use sunlit_eval::annotations::{parse_ground_truth_with, parse_predictions_with};
use sunlit_eval::evaluate::{evaluate, EvalSpec, PredictionSet};

fuzz_target!(|data: &[u8]| {
    let Ok(s) = std::str::from_utf8(data) else { return };
    let (g, p) = s.split_once('\0').unwrap_or((s, s));
    let limits = Limits {
        max_boxes_per_frame: 2000,
        max_assignment_steps: 2_000_000,
        ..Limits::DEFAULT
    };
    let (Ok(gt), Ok(pred)) = (parse_ground_truth_with(g, &limits), parse_predictions_with(p, &limits)) else {
        return;
    };
    let spec = EvalSpec::default().with_limits(limits);
    if let Ok(r) = evaluate(&gt, &[PredictionSet::new("fuzz", pred)], &spec) {
        assert_eq!(r.sets.len(), 1);
    }
});
