//! Board detection and calibration speed: 20 synthetic 1920x1080 views (targets: < 100 ms per detection, < 5 s for
//! detection + calibration of all 20), and the 13 OpenCV samples (640x480) for the peer comparison in compare.sh.
use divan::Bencher;
use sunlit_calib::{calibrate_intrinsics, find_chessboard, BoardSpec, ChessSpec, IntrinsicsSpec};
use sunlit_core::{Gray8, Image};

#[path = "support/mod.rs"]
mod common;

fn main() {
    divan::main();
}

fn spec(board: BoardSpec) -> ChessSpec {
    ChessSpec::new(board, 11).unwrap()
}

#[divan::bench(sample_count = 20)]
fn detect_1920x1080(bencher: Bencher) {
    let views = common::views(4);
    let spec = spec(common::board());
    let mut i = 0;
    bencher.bench_local(|| {
        i = (i + 1) % views.len();
        find_chessboard(divan::black_box(&views[i]), &spec).unwrap()
    });
}

#[divan::bench(sample_count = 5)]
fn calibrate_20_views_from_corners_1920x1080(bencher: Bencher) {
    let spec = spec(common::board());
    let corners: Vec<Vec<[f64; 2]>> = common::views(20)
        .iter()
        .map(|v| find_chessboard(v, &spec).unwrap())
        .collect();
    let ispec = IntrinsicsSpec::new(Default::default()).unwrap();
    bencher.bench_local(|| {
        calibrate_intrinsics(
            &common::board(),
            divan::black_box(&corners),
            1920,
            1080,
            &ispec,
        )
        .unwrap()
    });
}

#[divan::bench(sample_count = 3)]
fn detect_and_calibrate_20_views_1920x1080(bencher: Bencher) {
    let views = common::views(20);
    let spec = spec(common::board());
    let ispec = IntrinsicsSpec::new(Default::default()).unwrap();
    bencher.bench_local(|| {
        let corners: Vec<Vec<[f64; 2]>> = views
            .iter()
            .map(|v| find_chessboard(v, &spec).unwrap())
            .collect();
        calibrate_intrinsics(&common::board(), &corners, 1920, 1080, &ispec).unwrap()
    });
}

fn samples() -> Option<Vec<Image<Gray8>>> {
    let dir = sunlit_testdata::shared("data/opencv-samples")?;
    Some(
        [1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14]
            .iter()
            .map(|i| {
                let g = image::open(dir.join(format!("left{i:02}.jpg")))
                    .unwrap()
                    .to_luma8();
                let (w, h) = g.dimensions();
                Image::from_vec(w as usize, h as usize, g.into_raw()).unwrap()
            })
            .collect(),
    )
}

/// All 13 OpenCV sample boards (findChessboardCorners + cornerSubPix 11x11 in the peer).
#[divan::bench(sample_count = 10)]
fn detect_13_opencv_samples(bencher: Bencher) {
    let Some(imgs) = samples() else { return };
    let spec = spec(BoardSpec::chessboard(9, 6, 0.025).unwrap());
    bencher.bench_local(|| {
        imgs.iter()
            .map(|i| find_chessboard(i, &spec).unwrap())
            .collect::<Vec<_>>()
    });
}

/// calibrateCamera(CALIB_FIX_ASPECT_RATIO) on the 13 samples' corners.
#[divan::bench(sample_count = 10)]
fn calibrate_13_opencv_samples(bencher: Bencher) {
    let Some(imgs) = samples() else { return };
    let board = BoardSpec::chessboard(9, 6, 0.025).unwrap();
    let spec = spec(board);
    let corners: Vec<Vec<[f64; 2]>> = imgs
        .iter()
        .map(|i| find_chessboard(i, &spec).unwrap())
        .collect();
    let ispec = IntrinsicsSpec::new(sunlit_calib::IntrinsicsOptions {
        fix_aspect_ratio: true,
        ..Default::default()
    })
    .unwrap();
    bencher.bench_local(|| {
        calibrate_intrinsics(&board, divan::black_box(&corners), 640, 480, &ispec).unwrap()
    });
}
