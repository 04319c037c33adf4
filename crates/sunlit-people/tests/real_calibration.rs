//! Box mapping and fusion through the nine real Kinect v2 calibrations in shared/data/kinect2-calib (iai_kinect2
//! files, with their lens distortion): a person box moved IR → colour → IR comes back in place, and the same person
//! detected on both grids fuses into one.

use sunlit_camera::formats::iai::parse_kinect2;
use sunlit_camera::RgbdCalibration;
use sunlit_core::{BBox, Detection};
use sunlit_people::*;

fn sensors() -> Option<Vec<(String, RgbdCalibration)>> {
    let root = sunlit_testdata::shared("data/kinect2-calib")?;
    let mut out = Vec::new();
    let mut dirs: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    for d in dirs {
        let read = |f: &str| std::fs::read_to_string(d.join(f)).ok();
        let calib = parse_kinect2(
            &read("calib_color.yaml").unwrap(),
            &read("calib_ir.yaml").unwrap(),
            &read("calib_pose.yaml").unwrap(),
            read("calib_depth.yaml").as_deref(),
        )
        .unwrap();
        out.push((d.display().to_string(), calib));
    }
    Some(out)
}

fn located(person: Person3d) -> Located {
    let b = BBox::new(0.0, 0.0, 1.0, 1.0);
    Located {
        detection: Detection {
            window: b,
            person: b,
            score: 1.0,
        },
        person,
    }
}

#[test]
fn boxes_round_trip_and_both_modalities_fuse_into_one() {
    let Some(sensors) = sensors() else { return };
    assert_eq!(sensors.len(), 9);
    let noise = DepthNoise::default();
    for (name, c) in &sensors {
        let qhd = sunlit_camera::CameraModel::new(
            c.color.intrinsics.scaled_to(960, 540).unwrap(),
            c.color.distortion,
        );
        for (z, cx) in [(1.8, 256.0), (3.0, 120.0), (6.0, 400.0)] {
            let h = c.depth.intrinsics.fy * 1.7 / z;
            let b = BBox::from_center(cx, 212.0, 0.41 * h, h);
            let cb = color_box_from_depth(&b, z, c, &c.color).unwrap();
            let ratio = cb.h / b.h;
            let want = c.color.intrinsics.fy / c.depth.intrinsics.fy;
            assert!(
                (ratio / want - 1.0).abs() < 0.03,
                "{name}: scale {ratio} vs {want}"
            );
            // Back from the colour grid with the depth the colour camera sees.
            let zc = c.color_from_depth.apply(c.depth.unproject(cx, 212.0, z))[2];
            let back = depth_box_from_color(&cb, zc, c, &c.color).unwrap();
            assert!(
                back.iou(&b) > 0.97,
                "{name} at {z} m: {b:?} -> {cb:?} -> {back:?}"
            );
            let half = color_box_from_depth(&b, z, c, &qhd).unwrap();
            assert!((half.h * 2.0 / cb.h - 1.0).abs() < 0.01);

            // The same person seen by IR (depth frame) and by colour (colour frame, from its own torso pixel).
            let ir = locate(&outcome(&b, z), &c.depth, None, &noise).unwrap();
            let col = locate(&outcome(&cb, zc), &c.color, None, &noise).unwrap();
            let both = ModalityWeights {
                color: 1.0,
                ir: 1.0,
            };
            let fused = fuse(
                &[located(ir)],
                &[located(col)],
                &c.color_from_depth,
                both,
                &FusionSpec::default(),
            );
            assert_eq!(fused.len(), 1, "{name} at {z} m: {fused:?}");
            let d = (0..3)
                .map(|k| (fused[0].depth_frame_m[k] - ir.camera_m[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(
                d < 0.05,
                "{name} at {z} m: fused {:?} vs IR {:?}",
                fused[0].depth_frame_m,
                ir.camera_m
            );
        }
    }
}

/// A depth-filter outcome for box `b` at torso depth `z` (the filter's own torso pixel).
fn outcome(b: &BBox, z: f64) -> FilterOutcome {
    let (cx, cy) = b.center();
    FilterOutcome {
        kept: true,
        reason: None,
        torso_depth_m: Some(z),
        height_m: None,
        valid_share: 1.0,
        torso_patch: *b,
        torso_pixel: [cx - 0.5, cy - 0.3 * b.h - 0.5],
        person: *b,
    }
}
