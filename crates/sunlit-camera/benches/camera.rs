//! Undistortion maps, remapping and calibration parsing. `benches/compare.sh` runs OpenCV's equivalents beside it.

use divan::Bencher;
use sunlit_camera::formats::iai;
use sunlit_camera::{CameraModel, Distortion, Intrinsics, UndistortMap};
use sunlit_core::{DepthMm, Image, Rgb8};

fn main() {
    divan::main();
}

/// A Kinect v2 IR lens (iai_kinect2 sensor 001530565347) at `size`.
fn lens(size: (usize, usize)) -> CameraModel {
    let k = Intrinsics::new(512, 424, 364.967317, 365.517374, 257.188112, 210.766338).unwrap();
    let k = k.scaled_to(size.0, size.1).unwrap();
    CameraModel::new(
        k,
        Distortion {
            k1: 0.131306,
            k2: -0.565426,
            p1: -8.05206e-4,
            p2: 8.97959e-4,
            k3: 0.745149,
        },
    )
}

const SIZES: [(usize, usize); 2] = [(512, 424), (1920, 1080)];

#[divan::bench(args = SIZES)]
fn undistort_map_new(bencher: Bencher, size: (usize, usize)) {
    let cam = lens(size);
    bencher.bench(|| UndistortMap::new(divan::black_box(&cam), &cam.intrinsics));
}

#[divan::bench]
fn remap_depth_nearest_512x424(bencher: Bencher) {
    let cam = lens((512, 424));
    let map = UndistortMap::new(&cam, &cam.intrinsics);
    let depth = Image::<DepthMm>::from_fn(512, 424, |x, y| (500 + x * 7 + y * 3) as u16);
    bencher.bench(|| map.remap_depth(divan::black_box(&depth)).unwrap());
}

#[divan::bench]
fn remap_rgb_bilinear_1920x1080(bencher: Bencher) {
    let cam = lens((1920, 1080));
    let map = UndistortMap::new(&cam, &cam.intrinsics);
    let rgb = Image::<Rgb8>::from_vec(
        1920,
        1080,
        (0..1920 * 1080 * 3).map(|i| (i * 7 % 251) as u8).collect(),
    )
    .unwrap();
    bencher.bench(|| map.remap_rgb(divan::black_box(&rgb)).unwrap());
}

#[divan::bench]
fn parse_kinect2_four_files(bencher: Bencher) {
    let cal = sunlit_camera::RgbdCalibration {
        color: lens((1920, 1080)),
        depth: lens((512, 424)),
        color_from_depth: sunlit_camera::RigidTransform::from_rodrigues(
            [0.0004, 0.0031, 0.0071],
            [-0.0503, 0.0007, -0.0074],
        ),
        depth_shift_mm: -23.75,
    };
    let files = (
        iai::write_calib_camera(&cal.color),
        iai::write_calib_camera(&cal.depth),
        iai::write_calib_pose_full(&cal),
        iai::write_calib_depth(cal.depth_shift_mm),
    );
    bencher.bench(|| iai::parse_kinect2(&files.0, &files.1, &files.2, Some(&files.3)).unwrap());
}
