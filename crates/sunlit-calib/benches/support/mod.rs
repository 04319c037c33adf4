//! The synthetic 1920x1080 views shared by the benchmark and `examples/write_synthetic.rs`.
use sunlit_calib::synth::render_board;
use sunlit_calib::BoardSpec;
use sunlit_camera::{CameraModel, Distortion, Intrinsics, RigidTransform};
use sunlit_core::{Gray8, Image};

pub fn board() -> BoardSpec {
    BoardSpec::chessboard(9, 6, 0.05).unwrap()
}

pub fn camera() -> CameraModel {
    CameraModel::new(
        Intrinsics::new(1920, 1080, 1400.0, 1402.0, 962.3, 538.9).unwrap(),
        Distortion {
            k1: -0.15,
            k2: 0.06,
            p1: 0.0005,
            p2: -0.0003,
            k3: 0.0,
        },
    )
}

/// `n` views with varied tilts, every corner 60 px inside the image.
pub fn views(n: usize) -> Vec<Image<Gray8>> {
    let (b, cam) = (board(), camera());
    let obj = b.object_points();
    let mut out = Vec::new();
    let mut k = 0usize;
    while out.len() < n && k < 1000 {
        let f = k as f64;
        k += 1;
        let r = [
            0.55 * (f * 1.3).sin(),
            0.55 * (f * 0.7).cos(),
            0.3 * (f * 2.1).sin(),
        ];
        let z = 0.9 + 0.6 * ((f * 0.37) % 1.0);
        let rot = RigidTransform::from_rodrigues(r, [0.0; 3]);
        let rc = rot.apply([0.2, 0.125, 0.0]);
        let target = [0.12 * (f * 1.7).sin() * z, 0.07 * (f * 1.1).cos() * z, z];
        let pose = RigidTransform::from_rodrigues(
            r,
            [target[0] - rc[0], target[1] - rc[1], target[2] - rc[2]],
        );
        let inside = obj.iter().all(|&p| {
            cam.project(pose.apply(p))
                .is_some_and(|uv| uv[0] > 60.0 && uv[1] > 60.0 && uv[0] < 1860.0 && uv[1] < 1020.0)
        });
        if inside {
            out.push(render_board(&b, &cam, &pose, 2, 0.8));
        }
    }
    out
}
