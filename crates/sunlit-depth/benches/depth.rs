//! Per-frame cost of the depth people detector on Kinect v2 frames (512x424, stride 2): a generated scene per
//! situation (people near and far, a group, a wall, plant rows, a close worker), with the ground given (the
//! pipeline's case: the plane carried from frame to frame) and estimated (the first frame); and HOG confirmation
//! around one candidate in a 960x540 colour image.
//! Run: `cargo bench -p sunlit-depth --bench depth` (report the median and `uptime`'s load beside it).

#[path = "../tests/common/eval.rs"]
mod eval;

use divan::{black_box, Bencher};
use sunlit_core::{BBox, Image, Rgb8};
use sunlit_depth::{DepthDetector, DepthDetectorSpec};
use sunlit_hog::{AroundSpec, Detector, DetectorSpec, Model};

fn main() {
    divan::main();
}

/// Frames 0..7 of the development set: one of each situation.
const FRAMES: [usize; 7] = [0, 1, 2, 3, 4, 5, 6];

#[divan::bench(args = FRAMES, sample_count = 60)]
fn detect_ground_given(bencher: Bencher, frame: usize) {
    let cam = eval::kinect2();
    let r = eval::render(&cam, 1, frame);
    let det = DepthDetector::new(DepthDetectorSpec::default(), &cam).unwrap();
    bencher.bench_local(|| {
        black_box(
            det.detect(black_box(&r.frame.depth), Some(&r.plane))
                .unwrap(),
        )
    });
}

#[divan::bench(args = [0usize, 3], sample_count = 20)]
fn detect_ground_estimated(bencher: Bencher, frame: usize) {
    let cam = eval::kinect2();
    let r = eval::render(&cam, 1, frame);
    let det = DepthDetector::new(DepthDetectorSpec::default(), &cam).unwrap();
    bencher.bench_local(|| black_box(det.detect(black_box(&r.frame.depth), None).unwrap()));
}

/// HOG (OpenCV's default people model) around one 230 px tall person box in a 960x540 colour frame, against
/// the whole pyramid on the same frame.
#[divan::bench(sample_count = 30)]
fn hog_around_one_box(bencher: Bencher) {
    let img = Image::<Rgb8>::from_fn(960, 540, |x, y| {
        ((x * 7 + y * 13 + (x * y) % 31) % 251) as u8
    });
    let det = Detector::new(
        Model::builtin("opencv-default").unwrap(),
        DetectorSpec::default(),
    )
    .unwrap();
    let b = BBox::new(400.0, 120.0, 95.0, 230.0);
    bencher.bench_local(|| {
        black_box(
            det.score_around_rgb(black_box(&img), &b, &AroundSpec::default())
                .unwrap(),
        )
    });
}

#[divan::bench(sample_count = 5)]
fn hog_whole_pyramid(bencher: Bencher) {
    let img = Image::<Rgb8>::from_fn(960, 540, |x, y| {
        ((x * 7 + y * 13 + (x * y) % 31) % 251) as u8
    });
    let det = Detector::new(
        Model::builtin("opencv-default").unwrap(),
        DetectorSpec::default(),
    )
    .unwrap();
    bencher.bench_local(|| black_box(det.raw_hits_rgb(black_box(&img)).unwrap()));
}
