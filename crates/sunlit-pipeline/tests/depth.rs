//! Depth detection in the pipeline: the follow target on the demo's close-following and dark segments, bad depth
//! warned while the image detectors carry on, and one person seen several ways counted once.

use sunlit_core::{DepthMm, Frame, Image};
use sunlit_hog::Model;
use sunlit_pipeline::demo::{self, DemoScorer, Segment, SegmentScore};
use sunlit_pipeline::{
    DepthMode, DepthStatus, DetectionModality, FrameWarning, HogSearch, ModalityChoice, Pipeline,
    RunOptions, Source, WarnOnce,
};
use sunlit_testdata::TempDir;

fn options(modality: ModalityChoice, depth_detect: DepthMode, hog_search: HogSearch) -> RunOptions {
    RunOptions {
        modality,
        depth_detect,
        hog_search,
        camera_height_m: demo::CAMERA_HEIGHT_M,
        ..RunOptions::default()
    }
}

fn segment(scores: &[(Segment, SegmentScore)], g: Segment) -> SegmentScore {
    scores
        .iter()
        .find(|(s, _)| *s == g)
        .map(|(_, s)| *s)
        .unwrap_or_else(|| panic!("no {} frames scored", g.as_str()))
}

#[test]
fn the_follow_target_stays_on_the_worker_close_up_and_in_the_dark() {
    let tmp = TempDir::new("pipeline-depth-demo");
    let rec = tmp.path().join("recording");
    demo::generate(&rec, 6.0, (480, 270), &mut |_, _| {}).unwrap();
    let follow = |o: RunOptions| {
        let spec = o.validate().unwrap();
        let mut scorer = DemoScorer::new(&rec, &spec).unwrap();
        let source = Source::recording(&rec, &Default::default(), None, &spec).unwrap();
        sunlit_pipeline::run(source, &spec, &mut [&mut scorer]).unwrap();
        scorer.segment_scores()
    };
    for m in [ModalityChoice::Both, ModalityChoice::Ir] {
        let s = follow(options(m, DepthMode::Auto, HogSearch::BeyondDepth));
        for g in [Segment::CloseFollow, Segment::Dark] {
            let k = segment(&s, g);
            assert!(k.frames >= 10, "{m} {}: {k:?}", g.as_str());
            assert!(k.on_worker_share >= 0.95, "{m} {}: {k:?}", g.as_str());
        }
    }
    // without depth detection no HOG window fits the worker 1.0-1.5 m ahead
    let s = follow(options(
        ModalityChoice::Both,
        DepthMode::Off,
        HogSearch::All,
    ));
    let k = segment(&s, Segment::CloseFollow);
    assert!(k.on_worker_share < 0.5, "{k:?}");
}

fn pipeline(o: RunOptions) -> Pipeline {
    let spec = o.validate().unwrap();
    Pipeline::new(
        demo::calibration(960, 540),
        Model::builtin(&spec.model).unwrap(),
        spec.pipeline,
    )
    .unwrap()
}

/// The demo at `t_s` (the aisle: people at 3-6 m), colour with it.
fn aisle_frame(i: usize, t_s: f64) -> Frame {
    let calib = demo::calibration(960, 540);
    let mut f = demo::render_frame(&calib, i, t_s, true).unwrap().frame;
    f.timestamp_ns = i as u64 * 66_666_667;
    f
}

#[test]
fn bad_depth_is_warned_once_and_the_image_detectors_carry_on() {
    let mut p = pipeline(options(
        ModalityChoice::Both,
        DepthMode::Auto,
        HogSearch::BeyondDepth,
    ));
    let good = aisle_frame(0, 3.0);
    let r = p.process(&good).unwrap();
    assert_eq!(r.depth_status, Some(DepthStatus::Ok));
    // depth ran: full-image IR HOG looks beyond its range, which no IR level sees
    assert!(!r
        .detections
        .iter()
        .any(|d| d.modality == DetectionModality::Ir));
    assert!(r
        .detections
        .iter()
        .any(|d| d.modality == DetectionModality::Depth));
    let (w, h) = (512, 424);
    let mut warned = WarnOnce::default();
    for (i, (fill, status)) in [
        (0u16, DepthStatus::NoDepth),
        (u16::MAX, DepthStatus::Saturated),
        (300, DepthStatus::Blocked),
        (300, DepthStatus::Blocked),
    ]
    .into_iter()
    .enumerate()
    {
        let mut f = aisle_frame(i + 1, 3.0);
        f.depth_mm = Some(Image::<DepthMm>::filled(w, h, fill));
        let r = p.process(&f).unwrap();
        assert_eq!(r.depth_status, Some(status));
        assert!(
            r.warnings.contains(&FrameWarning::Depth(status)),
            "{:?}",
            r.warnings
        );
        let told = warned.new_depth_warnings(&r);
        assert_eq!(told.len(), usize::from(i < 3), "{told:?}");
        // the depth detector could not run: the whole IR and colour pyramids do, as without it
        assert!(!r
            .detections
            .iter()
            .any(|d| d.modality == DetectionModality::Depth));
        for m in [DetectionModality::Ir, DetectionModality::Color] {
            assert!(r.detections.iter().any(|d| d.modality == m), "{m}");
        }
    }
    // and depth detection comes back with the depth
    let r = p.process(&aisle_frame(9, 3.0)).unwrap();
    assert_eq!(r.depth_status, Some(DepthStatus::Ok));
}

/// The depth detections of a frame: boxes and scores.
fn depth_boxes(r: &sunlit_pipeline::FrameResult) -> Vec<([f64; 4], f64)> {
    r.detections
        .iter()
        .filter(|d| d.modality == DetectionModality::Depth)
        .map(|d| (d.person, d.score))
        .collect()
}

#[test]
fn a_frame_s_depth_people_do_not_depend_on_the_frames_before_it() {
    let o = options(ModalityChoice::Ir, DepthMode::Auto, HogSearch::BeyondDepth);
    let frames: Vec<Frame> = (0..10)
        .map(|i| aisle_frame(i, 4.0 + 0.3 * i as f64))
        .collect();
    let mut whole = pipeline(o.clone());
    let all: Vec<_> = frames.iter().map(|f| whole.process(f).unwrap()).collect();
    // a pipeline started mid-stream (a restarted node) finds the same people, to the bit
    let mut late = pipeline(o.clone());
    for (k, f) in frames.iter().enumerate().skip(6) {
        let r = late.process(f).unwrap();
        assert!(!depth_boxes(&r).is_empty());
        assert_eq!(depth_boxes(&r), depth_boxes(&all[k]), "frame {k}");
    }
    // a wrong mounting (0.7 m instead of 1.0 m: the floor lies below it) is replaced once, then the estimated
    // plane is carried
    let mut wrong = pipeline(RunOptions {
        camera_height_m: 0.7,
        ..o
    });
    let statuses: Vec<_> = frames
        .iter()
        .map(|f| wrong.process(f).unwrap().depth_status)
        .collect();
    assert_eq!(statuses[0], Some(DepthStatus::GroundReplaced));
    assert!(
        statuses[1..].iter().all(|s| *s == Some(DepthStatus::Ok)),
        "{statuses:?}"
    );
}

#[test]
fn a_person_seen_by_ir_colour_and_depth_is_one_track() {
    let mut p = pipeline(options(
        ModalityChoice::Both,
        DepthMode::Auto,
        HogSearch::All,
    ));
    let mut last = None;
    for i in 0..8 {
        last = Some(p.process(&aisle_frame(i, 3.0 + i as f64 / 15.0)).unwrap());
    }
    let r = last.unwrap();
    // the worker, the colleague and the child are in view; the posters are not people
    assert!(
        !r.tracks.is_empty() && r.tracks.len() <= 3,
        "{:?}",
        r.tracks
    );
    let kept = |m: DetectionModality| {
        r.detections
            .iter()
            .filter(move |d| d.modality == m && d.kept)
    };
    let mut seen_by_all = 0;
    for t in &r.tracks {
        let by: Vec<DetectionModality> = r
            .detections
            .iter()
            .filter(|d| d.track_id == Some(t.id))
            .map(|d| d.modality)
            .collect();
        // at most one detection of each detector per track: each modality's view of a person is fused once
        for m in [
            DetectionModality::Ir,
            DetectionModality::Color,
            DetectionModality::Depth,
        ] {
            assert!(by.iter().filter(|&&b| b == m).count() <= 1, "{by:?}");
        }
        if by.len() == 3 {
            seen_by_all += 1;
        }
    }
    assert!(seen_by_all >= 1, "{:?}", r.detections);
    assert!(kept(DetectionModality::Depth).count() >= r.tracks.len());
}
