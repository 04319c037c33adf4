//! Real Kinect frames without people: the depth detector must find no one (issue bar: ≤ 0.05 false people per
//! frame), with the ground estimated from the depth (none is given with these frames).

#[path = "common/real.rs"]
mod real;

use sunlit_depth::{DepthDetector, DepthDetectorSpec, DepthStatus};

#[test]
fn no_false_people_on_real_person_free_frames() {
    let Some(frames) = real::frames() else { return };
    assert_eq!(frames.len(), 3);
    let mut false_people = 0;
    for f in &frames {
        let det = DepthDetector::new(DepthDetectorSpec::default(), &f.camera).unwrap();
        let out = det.detect(&f.depth, None).unwrap();
        assert_eq!(out.status, DepthStatus::Ok, "{}: {:?}", f.name, out.stats);
        let g = out.ground.unwrap();
        // A Kinect on a tripod: the floor about a metre below, seen at a small tilt.
        assert!(
            g.camera_height_m() > 0.3 && g.camera_height_m() < 2.0,
            "{}: {g:?}",
            f.name
        );
        for c in &out.candidates {
            eprintln!(
                "{}: false person at {:?} confidence {:.2}",
                f.name, c.ground_m, c.confidence
            );
        }
        false_people += out.candidates.len();
        // The same frame with the plane it found given back: same answer.
        let again = det.detect(&f.depth, out.ground.as_ref()).unwrap();
        assert_eq!(again.candidates.len(), out.candidates.len(), "{}", f.name);
    }
    assert_eq!(
        false_people,
        0,
        "false people on {} real person-free frames",
        frames.len()
    );
}
