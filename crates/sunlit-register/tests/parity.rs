//! Parity with OpenCV's `cv2.rgbd.registerDepth` (a test-time peer) in OpenCV mode (no upsampling, per-pixel
//! z-buffer): on synthetic frames and on the real Azure Kinect frame. See PARITY.md.

mod common;

use std::path::Path;

use sunlit_camera::{Distortion, RgbdCalibration, RigidTransform};
use sunlit_core::{DepthMm, Image};
use sunlit_register::synth::{render_rig, Scene};
use sunlit_register::{RegisterSpec, Registration};

/// Runs the peer script; `None` when the peers are not installed (skip note printed by sunlit_testdata).
fn opencv_register(calib: &RgbdCalibration, depth: &Image<DepthMm>) -> Option<Image<DepthMm>> {
    let py = sunlit_testdata::peer_python(&["cv2", "numpy"])?;
    let dir = sunlit_testdata::TempDir::new("register-parity");
    let (k, c) = (&calib.depth.intrinsics, &calib.color.intrinsics);
    let r = calib.color_from_depth.rotation();
    let t = calib.color_from_depth.translation();
    let rt = [
        r[0][0], r[0][1], r[0][2], t[0], r[1][0], r[1][1], r[1][2], t[1], r[2][0], r[2][1],
        r[2][2], t[2], 0.0, 0.0, 0.0, 1.0,
    ];
    let params = serde_json::json!({
        "depth_w": k.width, "depth_h": k.height, "color_w": c.width, "color_h": c.height,
        "k_depth": [k.fx, k.fy, k.cx, k.cy], "k_color": [c.fx, c.fy, c.cx, c.cy],
        "dist_color": calib.color.distortion.coeffs(), "rt": rt,
    });
    let pj = dir.path().join("params.json");
    std::fs::write(&pj, params.to_string()).unwrap();
    let din = dir.path().join("depth.u16");
    let bytes: Vec<u8> = depth
        .as_slice()
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    std::fs::write(&din, bytes).unwrap();
    let dout = dir.path().join("out.u16");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/register_depth.py");
    sunlit_testdata::run_peer(&py, &script, &[&pj, &din, &dout]);
    let raw = std::fs::read(&dout).unwrap();
    let v: Vec<u16> = raw
        .chunks_exact(2)
        .map(|b| u16::from_le_bytes([b[0], b[1]]))
        .collect();
    Some(Image::from_vec(c.width, c.height, v).unwrap())
}

struct Parity {
    same_valid: f64,
    both: usize,
    max_diff: u16,
    over_1mm: usize,
    only_ours: usize,
    only_peer: usize,
}

fn compare(ours: &Image<DepthMm>, peer: &Image<DepthMm>, skip: Option<(usize, usize)>) -> Parity {
    let w = ours.width();
    let (mut same, mut n, mut both, mut max_diff, mut over, mut only_ours, mut only_peer) =
        (0, 0, 0, 0, 0, 0, 0);
    for (i, (&a, &b)) in ours.as_slice().iter().zip(peer.as_slice()).enumerate() {
        if skip == Some((i % w, i / w)) {
            continue;
        }
        n += 1;
        if (a != 0) == (b != 0) {
            same += 1;
        } else if a != 0 {
            only_ours += 1;
        } else {
            only_peer += 1;
        }
        if a != 0 && b != 0 {
            both += 1;
            let d = a.abs_diff(b);
            max_diff = max_diff.max(d);
            over += (d > 1) as usize;
        }
    }
    Parity {
        same_valid: same as f64 / n as f64,
        both,
        max_diff,
        over_1mm: over,
        only_ours,
        only_peer,
    }
}

fn assert_parity(name: &str, p: &Parity) {
    eprintln!(
        "{name}: same valid set {:.5} % (only ours {}, only OpenCV {}), both valid {}, max |diff| {} mm, > 1 mm: {}",
        p.same_valid * 100.0,
        p.only_ours,
        p.only_peer,
        p.both,
        p.max_diff,
        p.over_1mm
    );
    assert!(
        p.same_valid >= 0.999,
        "{name}: same valid set on only {:.5} %",
        p.same_valid * 100.0
    );
    assert_eq!(
        p.over_1mm, 0,
        "{name}: depth differs by more than 1 mm (max {})",
        p.max_diff
    );
    assert!(p.both > 1000, "{name}: too few pixels compared");
}

/// registerDepth does not undistort depth and has no depth shift: compare on such a rig.
fn opencv_rig(color_distortion: bool, t: [f64; 3]) -> RgbdCalibration {
    let mut c = common::kinect2_like();
    c.depth.distortion = Distortion::default();
    c.depth_shift_mm = 0.0;
    if !color_distortion {
        c.color.distortion = Distortion::default();
    }
    c.color_from_depth = RigidTransform::from_rodrigues([0.002, -0.003, 0.001], t);
    c
}

fn synthetic_case(name: &str, calib: &RgbdCalibration) -> Option<(Image<DepthMm>, Image<DepthMm>)> {
    let scene = Scene::person_in_front_of_wall(2.0, 4.0);
    let frame = render_rig(&scene, calib, &RigidTransform::identity()).unwrap();
    let peer = opencv_register(calib, &frame.depth)?;
    let ours = Registration::new(calib, RegisterSpec::opencv())
        .unwrap()
        .depth_to_color(&frame.depth, None)
        .unwrap();
    eprintln!("{name}");
    Some((ours, peer))
}

#[test]
fn synthetic_frames_match_register_depth() {
    for (name, dist) in [
        ("synthetic, no colour distortion", false),
        ("synthetic, colour distortion", true),
    ] {
        let calib = opencv_rig(dist, [-0.052, 0.0005, 0.0]);
        let Some((ours, peer)) = synthetic_case(name, &calib) else {
            return;
        };
        assert_parity(name, &compare(&ours, &peer, None));
    }
}

/// With t_z != 0 OpenCV writes a spurious depth t_z at the projection of the camera centre (its zero-filled
/// temporary cloud); we do not. The pixel is found, checked to be exactly that, and excluded from the comparison.
#[test]
fn register_depth_quirk_with_tz_is_documented_not_copied() {
    let calib = opencv_rig(false, [0.01, 0.0, 0.05]);
    let Some((ours, peer)) = synthetic_case("synthetic, t = (0.01, 0, 0.05)", &calib) else {
        return;
    };
    let c = &calib.color.intrinsics;
    // Where a zero point lands: K · t / t_z.
    let t = calib.color_from_depth.translation();
    let (u, v) = (
        (c.fx * t[0] / t[2] + c.cx).round() as usize,
        (c.fy * t[1] / t[2] + c.cy).round() as usize,
    );
    let spurious = peer.get(u, v).unwrap();
    eprintln!(
        "OpenCV quirk: pixel ({u}, {v}) = {spurious} mm (ours {})",
        ours.get(u, v).unwrap()
    );
    assert_eq!(spurious, 50, "OpenCV writes t_z = 50 mm there");
    assert_ne!(ours.get(u, v), Some(50));
    assert_parity("synthetic with t_z", &compare(&ours, &peer, Some((u, v))));
}

/// The real Azure Kinect frame (NFOV unbinned 640x576 → colour 1280x720), calibration through the project's
/// parser (colour lens: its 5-coefficient fit of the rational model), depth distortion off on both sides
/// (registerDepth does not undistort depth).
#[test]
fn azure_kinect_frame_matches_register_depth() {
    let Some(dir) = sunlit_testdata::shared("data/azure-kinect") else {
        return;
    };
    let depth = image::open(dir.join("depth_0.png")).unwrap().into_luma16();
    let (w, h) = depth.dimensions();
    let depth = Image::<DepthMm>::from_vec(w as usize, h as usize, depth.into_raw()).unwrap();
    let json = std::fs::read_to_string(dir.join("calibration.json")).unwrap();
    let mut calib = sunlit_camera::formats::azure::parse_azure_kinect(
        &json,
        (1280, 720),
        (w as usize, h as usize),
    )
    .unwrap();
    assert!(!calib.color.distortion.is_zero());
    calib.depth.distortion = Distortion::default();
    let Some(peer) = opencv_register(&calib, &depth) else {
        return;
    };
    let ours = Registration::new(&calib, RegisterSpec::opencv())
        .unwrap()
        .depth_to_color(&depth, None)
        .unwrap();
    assert_parity("Azure Kinect real frame", &compare(&ours, &peer, None));
}

/// The depth-undistortion path, which registerDepth cannot check (it ignores the depth lens): against an
/// independent reference built from OpenCV's `undistortPointsIter` (every depth pixel's ray) and `projectPoints`
/// (`tests/peers/register_undistorted.py`), on a Kinect v2-like rig with its strong IR lens, a depth shift and
/// colour distortion. The rays must agree to 1e-9 and the registered depth like registerDepth parity.
#[test]
fn depth_undistortion_matches_opencv_undistort_points() {
    let Some(py) = sunlit_testdata::peer_python(&["cv2", "numpy"]) else {
        return;
    };
    let calib = common::kinect2_like();
    assert!(!calib.depth.distortion.is_zero() && calib.depth_shift_mm != 0.0);
    let scene = Scene::person_in_front_of_wall(2.0, 4.0);
    let frame = render_rig(&scene, &calib, &RigidTransform::identity()).unwrap();
    let dir = sunlit_testdata::TempDir::new("register-undistorted");
    let (k, c) = (&calib.depth.intrinsics, &calib.color.intrinsics);
    let r = calib.color_from_depth.rotation();
    let t = calib.color_from_depth.translation();
    let rt = [
        r[0][0], r[0][1], r[0][2], t[0], r[1][0], r[1][1], r[1][2], t[1], r[2][0], r[2][1],
        r[2][2], t[2], 0.0, 0.0, 0.0, 1.0,
    ];
    let params = serde_json::json!({
        "depth_w": k.width, "depth_h": k.height, "color_w": c.width, "color_h": c.height,
        "k_depth": [k.fx, k.fy, k.cx, k.cy], "k_color": [c.fx, c.fy, c.cx, c.cy],
        "dist_depth": calib.depth.distortion.coeffs(), "dist_color": calib.color.distortion.coeffs(),
        "rt": rt, "shift_mm": calib.depth_shift_mm,
    });
    let pj = dir.path().join("params.json");
    std::fs::write(&pj, params.to_string()).unwrap();
    let din = dir.path().join("depth.u16");
    let bytes: Vec<u8> = frame
        .depth
        .as_slice()
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    std::fs::write(&din, bytes).unwrap();
    let (dout, rays) = (dir.path().join("out.u16"), dir.path().join("rays.f64"));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/register_undistorted.py");
    sunlit_testdata::run_peer(&py, &script, &[&pj, &din, &dout, &rays]);
    // 1. every depth pixel's ray
    let theirs: Vec<f64> = std::fs::read(&rays)
        .unwrap()
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    assert_eq!(theirs.len(), 2 * k.width * k.height);
    let mut worst = 0f64;
    for v in 0..k.height {
        for u in 0..k.width {
            let (x, y) = calib.depth.ray(u as f64, v as f64);
            let i = 2 * (v * k.width + u);
            worst = worst
                .max((x - theirs[i]).abs())
                .max((y - theirs[i + 1]).abs());
        }
    }
    eprintln!("depth rays: max |ours − undistortPointsIter| {worst:.2e} (normalised)");
    assert!(worst < 1e-9, "rays differ by {worst}");
    // 2. the registered depth
    let raw = std::fs::read(&dout).unwrap();
    let peer = Image::<DepthMm>::from_vec(
        c.width,
        c.height,
        raw.chunks_exact(2)
            .map(|b| u16::from_le_bytes([b[0], b[1]]))
            .collect(),
    )
    .unwrap();
    let ours = Registration::new(&calib, RegisterSpec::opencv())
        .unwrap()
        .depth_to_color(&frame.depth, None)
        .unwrap();
    assert_parity(
        "Kinect v2-like rig, depth lens and shift on",
        &compare(&ours, &peer, None),
    );
}
