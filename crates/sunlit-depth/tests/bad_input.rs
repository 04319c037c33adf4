//! Depth the detector cannot use: it says what it could not do (a status a pipeline can count and warn about
//! once), never panics, never errors on data; only a contract violation (wrong image size) is an error.

#[path = "common/eval.rs"]
mod eval;

use proptest::prelude::*;
use sunlit_camera::{CameraModel, Distortion, Intrinsics};
use sunlit_core::{DepthMm, Image};
use sunlit_depth::{DepthDetector, DepthDetectorSpec, DepthError, DepthStatus, GroundUse};
use sunlit_people::GroundPlane;
use sunlit_register::tof::body::{PersonSpec, WallSpec};
use sunlit_register::tof::{render_tof, TofEffects, TofMaterial, TofRig, TofScene};

fn detector() -> DepthDetector {
    DepthDetector::new(DepthDetectorSpec::default(), &eval::kinect2()).unwrap()
}

fn level_ground() -> GroundPlane {
    GroundPlane::from_height_tilt(1.0, 0.1).unwrap()
}

fn person_scene() -> TofScene {
    let mut s = TofScene::new();
    s.add_person(PersonSpec::walking([0.2, 3.0], 1.75, 0.4, 1.0));
    s
}

#[test]
fn all_zero_depth_is_no_depth() {
    let d = detector();
    for g in [None, Some(level_ground())] {
        let out = d.detect(&Image::new(512, 424), g.as_ref()).unwrap();
        assert_eq!(out.status, DepthStatus::NoDepth);
        assert!(!out.status.ran() && out.candidates.is_empty());
        assert_eq!(out.stats.valid_share, 0.0);
    }
}

#[test]
fn all_saturated_depth_is_saturated() {
    let out = detector()
        .detect(
            &Image::<DepthMm>::filled(512, 424, u16::MAX),
            Some(&level_ground()),
        )
        .unwrap();
    assert_eq!(out.status, DepthStatus::Saturated);
    assert!(out.candidates.is_empty() && out.stats.saturated_share == 1.0);
}

#[test]
fn a_wall_at_30_cm_filling_the_view_is_blocked() {
    let rig = TofRig::new(eval::kinect2(), 1.0, 0.0, 0.0).unwrap();
    let mut s = TofScene::new();
    s.add_wall(WallSpec {
        center: [0.0, 0.3],
        length_m: 6.0,
        height_m: 3.0,
        yaw: 0.0,
        material: TofMaterial::new(0.5, [200; 3]),
    });
    // The sensor's own limits off: it really measures 0.3 m everywhere.
    let fx = TofEffects {
        saturation_amplitude: f64::INFINITY,
        ..TofEffects::default()
    };
    let f = render_tof(&s, &rig, &fx, 1).unwrap();
    let out = detector().detect(&f.depth, Some(&level_ground())).unwrap();
    assert_eq!(out.status, DepthStatus::Blocked, "{:?}", out.stats);
    assert!(out.stats.near_share > 0.9);
    assert!(out.candidates.is_empty());
}

#[test]
fn no_ground_in_view() {
    // A level camera 1 m up facing a wall 2.5 m away; the floor and the wall's foot return nothing (dark asphalt).
    let k = Intrinsics::new(512, 424, 365.0, 365.0, 255.5, 211.5).unwrap();
    let cam = CameraModel::new(k, Distortion::default());
    let depth = Image::<DepthMm>::from_fn(512, 424, |_, y| {
        let height = 1.0 - (y as f64 - 211.5) / 365.0 * 2.5;
        if height > 0.4 {
            2500
        } else {
            0
        }
    });
    let d = DepthDetector::new(DepthDetectorSpec::default(), &cam).unwrap();
    let out = d.detect(&depth, None).unwrap();
    assert_eq!(out.status, DepthStatus::NoGround);
    assert!(out.candidates.is_empty());
    // Given the mounting, it runs on that plane unchecked and says so.
    let level = GroundPlane::from_height_tilt(1.0, 0.0).unwrap();
    let out = d.detect(&depth, Some(&level)).unwrap();
    assert_eq!(out.status, DepthStatus::GroundNotSeen);
    assert!(out.status.ran());
    assert_eq!(out.ground_use, Some(GroundUse::Given));
    // A plane cutting through the wall is not confirmed by it.
    let cut = GroundPlane::from_height_tilt(0.3, 0.0).unwrap();
    assert_eq!(
        d.detect(&depth, Some(&cut)).unwrap().status,
        DepthStatus::GroundNotSeen
    );
    // One the depth contradicts (a tenth of the wall lies well below it) with none to be found: no ground.
    let high = GroundPlane::from_height_tilt(0.1, 0.0).unwrap();
    assert_eq!(
        d.detect(&depth, Some(&high)).unwrap().status,
        DepthStatus::NoGround
    );
}

#[test]
fn a_wrong_plane_is_replaced_by_one_from_the_depth() {
    let rig = TofRig::new(eval::kinect2(), 1.2, 8f64.to_radians(), 0.0).unwrap();
    let f = render_tof(&person_scene(), &rig, &TofEffects::default(), 2).unwrap();
    // Told the camera is 0.5 m up: the real floor lies 0.7 m "below the ground".
    let wrong = GroundPlane::from_height_tilt(0.5, 8f64.to_radians()).unwrap();
    let out = detector().detect(&f.depth, Some(&wrong)).unwrap();
    assert_eq!(out.status, DepthStatus::GroundReplaced);
    let g = out.ground.unwrap();
    assert!((g.camera_height_m() - 1.2).abs() < 0.05, "{g:?}");
    assert_eq!(out.candidates.len(), 1, "{:?}", out.candidates);
}

#[test]
fn a_steeply_tilted_and_rolled_camera_still_finds_the_person() {
    for (tilt, roll) in [(35f64, 0f64), (10.0, 25.0), (-8.0, -20.0)] {
        let rig = TofRig::new(eval::kinect2(), 1.1, tilt.to_radians(), roll.to_radians()).unwrap();
        let mut s = TofScene::new();
        s.add_person(PersonSpec::walking([0.0, 2.2], 1.75, 0.3, 0.5));
        let f = render_tof(&s, &rig, &TofEffects::default(), 3).unwrap();
        let out = detector().detect(&f.depth, None).unwrap();
        assert_eq!(out.status, DepthStatus::Ok, "tilt {tilt} roll {roll}");
        let g = out.ground.unwrap();
        assert!(
            (g.camera_height_m() - 1.1).abs() < 0.05,
            "tilt {tilt} roll {roll}: {g:?}"
        );
        assert_eq!(
            out.candidates.len(),
            1,
            "tilt {tilt} roll {roll}: {:?}",
            out.candidates
        );
        let truth = GroundPlane::from_normal_height(rig.ground_normal_camera(), 1.1).unwrap();
        let p = truth.to_ground(out.candidates[0].camera_m);
        let t = truth.to_ground(f.people[0].torso_camera_m);
        assert!(
            (p[0] - t[0]).hypot(p[1] - t[1]) < 0.3,
            "tilt {tilt} roll {roll}: {p:?} vs {t:?}"
        );
    }
}

#[test]
fn an_upside_down_camera_is_told_apart_and_runs_when_given_its_plane() {
    let rig = TofRig::new(
        eval::kinect2(),
        1.0,
        5f64.to_radians(),
        std::f64::consts::PI,
    )
    .unwrap();
    let f = render_tof(&person_scene(), &rig, &TofEffects::default(), 4).unwrap();
    let d = detector();
    let out = d.detect(&f.depth, None).unwrap();
    assert_eq!(out.status, DepthStatus::UpsideDown);
    assert!(out.candidates.is_empty());
    // With the mounting known, heights and widths are in ground coordinates: the person is found.
    let plane = GroundPlane::from_normal_height(rig.ground_normal_camera(), 1.0).unwrap();
    let out = d.detect(&f.depth, Some(&plane)).unwrap();
    assert_eq!(out.status, DepthStatus::Ok);
    assert_eq!(out.candidates.len(), 1, "{:?}", out.candidates);
}

#[test]
fn a_wrong_image_size_is_an_error() {
    let e = detector().detect(&Image::new(640, 480), None).unwrap_err();
    assert!(
        matches!(
            e,
            DepthError::ImageSize {
                actual_width: 640,
                ..
            }
        ),
        "{e}"
    );
    let tiny = CameraModel::new(
        Intrinsics::new(20, 20, 20.0, 20.0, 9.5, 9.5).unwrap(),
        Distortion::default(),
    );
    assert!(matches!(
        DepthDetector::new(DepthDetectorSpec::default(), &tiny),
        Err(DepthError::Camera { .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]
    /// Blocks of arbitrary depth (zeros, saturation, near, far, noise) with any plane or none: never a panic,
    /// always a status, candidates only when it ran, confidences in 0..=1.
    #[test]
    fn arbitrary_depth_never_panics(blocks in prop::collection::vec(0u16..=u16::MAX, 64), noise in 0u16..2000,
                                    h in 0.05..3.0f64, tilt in -1.4..1.4f64, give in any::<bool>()) {
        let cam = CameraModel::new(Intrinsics::new(128, 96, 90.0, 90.0, 63.5, 47.5).unwrap(), Distortion::default());
        let d = DepthDetector::new(DepthDetectorSpec::default(), &cam).unwrap();
        let depth = Image::<DepthMm>::from_fn(128, 96, |x, y| {
            let b = blocks[(y / 12) * 8 + x / 16];
            b.wrapping_add(((x * 31 + y * 17) as u16 % (noise + 1)) / 2)
        });
        let g = GroundPlane::from_height_tilt(h, tilt).ok();
        let out = d.detect(&depth, if give { g.as_ref() } else { None }).unwrap();
        prop_assert!(out.status.ran() || out.candidates.is_empty());
        for c in &out.candidates {
            prop_assert!((0.0..=1.0).contains(&c.confidence) && c.camera_m.iter().all(|v| v.is_finite()));
        }
    }
}
