//! Test support: the nine real Kinect v2 calibrations, a Kinect-v2-like calibration built in code, and metrics.
#![allow(dead_code)]

use std::path::Path;

use sunlit_camera::{CameraModel, Distortion, Intrinsics, RgbdCalibration, RigidTransform};

/// A Kinect-v2-like rig built in code (no files needed).
pub fn kinect2_like() -> RgbdCalibration {
    RgbdCalibration {
        color: CameraModel::new(
            Intrinsics::new(1920, 1080, 1060.0, 1059.0, 955.0, 538.0).unwrap(),
            Distortion {
                k1: 0.04,
                k2: -0.06,
                p1: 0.001,
                p2: -0.0005,
                k3: 0.02,
            },
        ),
        depth: CameraModel::new(
            Intrinsics::new(512, 424, 365.0, 365.5, 256.5, 208.0).unwrap(),
            Distortion {
                k1: 0.09,
                k2: -0.27,
                p1: 0.0,
                p2: 0.0,
                k3: 0.09,
            },
        ),
        color_from_depth: RigidTransform::from_rodrigues(
            [0.002, -0.003, 0.001],
            [-0.052, 0.0005, 0.002],
        ),
        depth_shift_mm: -15.0,
    }
}

/// One iai_kinect2 calibration folder, through the project's parser.
pub fn load_kinect2(dir: &Path) -> RgbdCalibration {
    let read = |f: &str| {
        std::fs::read_to_string(dir.join(f))
            .unwrap_or_else(|e| panic!("{}: {e}", dir.join(f).display()))
    };
    let depth = std::fs::read_to_string(dir.join("calib_depth.yaml")).ok();
    sunlit_camera::formats::iai::parse_kinect2(
        &read("calib_color.yaml"),
        &read("calib_ir.yaml"),
        &read("calib_pose.yaml"),
        depth.as_deref(),
    )
    .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
}

/// All nine sensors (name, calibration), or `None` without ../shared.
pub fn kinect2_calibrations() -> Option<Vec<(String, RgbdCalibration)>> {
    let root = sunlit_testdata::shared("data/kinect2-calib")?;
    let mut dirs: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join("calib_color.yaml").exists())
        .map(|e| e.path())
        .collect();
    dirs.sort();
    assert_eq!(
        dirs.len(),
        9,
        "nine Kinect v2 sensors in {}",
        root.display()
    );
    Some(
        dirs.iter()
            .map(|d| {
                (
                    d.file_name().unwrap().to_string_lossy().into_owned(),
                    load_kinect2(d),
                )
            })
            .collect(),
    )
}

/// A calibration at another colour resolution (same lens, scaled intrinsics).
pub fn with_color_size(c: &RgbdCalibration, w: usize, h: usize) -> RgbdCalibration {
    let mut c = *c;
    c.color.intrinsics = c.color.intrinsics.scaled_to(w, h).unwrap();
    c
}

/// `q`-quantile of a list (sorted in place).
pub fn quantile(v: &mut [f64], q: f64) -> f64 {
    assert!(!v.is_empty());
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[((v.len() - 1) as f64 * q).round() as usize]
}
