//! The whole people stage per frame ([`People::process`]) on rendered two-camera frames: two people walking at
//! 3 m and 5 m seen by IR and colour (registered depth on a 960x540 grid), a poster seen by colour only, a person
//! seen only by colour, and a dark colour frame.

mod common;

use common::ir_camera;
use sunlit_camera::{CameraModel, Distortion, Intrinsics, RgbdCalibration, RigidTransform, Vec3};
use sunlit_core::{BBox, DepthMm, Detection, Image, Rgb8};
use sunlit_people::*;

const CAM_H: f64 = 1.0;

fn calib() -> RgbdCalibration {
    let color = CameraModel::new(
        Intrinsics::new(960, 540, 540.0, 540.0, 479.5, 269.5).unwrap(),
        Distortion::default(),
    );
    RgbdCalibration {
        color,
        depth: ir_camera(),
        color_from_depth: RigidTransform::from_translation([-0.052, 0.0, 0.0]),
        depth_shift_mm: 0.0,
    }
}

/// A person standing at depth-frame ground position (x, z), `height` tall, 0.5 m wide, as a flat board.
#[derive(Clone, Copy)]
struct Figure {
    x: f64,
    z: f64,
    height: f64,
    shirt: [u8; 3],
}

fn corners(f: &Figure) -> (Vec3, Vec3) {
    // Level camera CAM_H above the ground: y points down, the head is at y = CAM_H − height.
    (
        [f.x - 0.25, CAM_H - f.height, f.z],
        [f.x + 0.25, CAM_H, f.z],
    )
}

fn box_on(cam: &CameraModel, to_cam: &RigidTransform, f: &Figure) -> BBox {
    let (a, b) = corners(f);
    let p = cam.project(to_cam.apply(a)).unwrap();
    let q = cam.project(to_cam.apply(b)).unwrap();
    BBox::new(p[0], p[1], q[0] - p[0], q[1] - p[1])
}

fn render_depth(cam: &CameraModel, to_cam: &RigidTransform, figs: &[Figure]) -> Image<DepthMm> {
    let mut img = Image::<DepthMm>::filled(cam.width(), cam.height(), 8000);
    for f in figs {
        let b = box_on(cam, to_cam, f);
        let z = to_cam.apply([f.x, 0.0, f.z])[2];
        for y in b.y.max(0.0) as usize..(b.bottom() as usize).min(cam.height()) {
            for x in b.x.max(0.0) as usize..(b.right() as usize).min(cam.width()) {
                img.set(x, y, (z * 1000.0) as u16);
            }
        }
    }
    img
}

fn render_color(
    cam: &CameraModel,
    to_cam: &RigidTransform,
    figs: &[Figure],
    level: u8,
) -> Image<Rgb8> {
    let mut data = vec![level; cam.width() * cam.height() * 3];
    for f in figs {
        let b = box_on(cam, to_cam, f);
        for y in b.y.max(0.0) as usize..(b.bottom() as usize).min(cam.height()) {
            for x in b.x.max(0.0) as usize..(b.right() as usize).min(cam.width()) {
                let i = (y * cam.width() + x) * 3;
                data[i..i + 3].copy_from_slice(&f.shirt);
            }
        }
    }
    Image::from_vec(cam.width(), cam.height(), data).unwrap()
}

fn det(b: BBox) -> Detection {
    Detection {
        window: b,
        person: b,
        score: 1.0,
    }
}

#[test]
fn two_modalities_fuse_track_and_follow() {
    let c = calib();
    let spec = PeopleSpec::with_ground(GroundSource::Fixed(
        GroundPlane::from_height_tilt(CAM_H, 0.0).unwrap(),
    ));
    let mut people = People::new(spec, c).unwrap();
    let id = RigidTransform::identity();
    let mut last = None;
    for k in 0..10u64 {
        let t = k as f64 * 0.1;
        let a = Figure {
            x: -0.8 + 0.5 * t,
            z: 3.0,
            height: 1.75,
            shirt: [200, 30, 30],
        };
        let b = Figure {
            x: 1.0 - 0.5 * t,
            z: 5.0,
            height: 1.6,
            shirt: [30, 30, 200],
        };
        // A poster: a 0.6 m figure printed on the wall at 8 m, seen by the colour detector only.
        let poster = Figure {
            x: 2.5,
            z: 8.0,
            height: 0.6,
            shirt: [30, 200, 30],
        };
        let depth = render_depth(&c.depth, &id, &[a, b]);
        let reg = render_depth(&c.color, &c.color_from_depth, &[a, b]);
        let image = render_color(&c.color, &c.color_from_depth, &[a, b, poster], 120);
        let ir = [
            det(box_on(&c.depth, &id, &a)),
            det(box_on(&c.depth, &id, &b)),
        ];
        let col = [
            det(box_on(&c.color, &c.color_from_depth, &a)),
            det(box_on(&c.color, &c.color_from_depth, &b)),
            det(box_on(&c.color, &c.color_from_depth, &poster)),
        ];
        let frame = PeopleFrame {
            timestamp_ns: k * 100_000_000,
            depth: &depth,
            ir_detections: &ir,
            depth_people: &[],
            color: Some(ColorInput {
                lighting: None,
                image: &image,
                detections: &col,
                registered_depth: Some(&reg),
                camera: &c.color,
            }),
        };
        let r = people.process(&frame).unwrap();
        assert_eq!(r.condition, Some(LightingCondition::Normal));
        assert!(r.ir_outcomes.iter().all(|o| o.kept), "{:?}", r.ir_outcomes);
        assert_eq!(
            r.color_outcomes.iter().map(|o| o.kept).collect::<Vec<_>>(),
            vec![true, true, false]
        );
        assert_eq!(r.color_outcomes[2].reason, Some(RejectReason::TooSmall));
        // Seen by both, counted once each.
        assert_eq!(r.people.len(), 2);
        assert!(r
            .people
            .iter()
            .all(|p| p.fused.ir.is_some() && p.fused.color.is_some()));
        let g = r.people[0].ground_m.unwrap();
        assert!(
            (g[0] - a.x).abs() < 0.05 && (g[1] - 3.0).abs() < 0.05,
            "{g:?}"
        );
        last = Some(r);
    }
    let r = last.unwrap();
    assert_eq!(r.tracks.len(), 2);
    assert_eq!(r.follow.status, FollowStatus::Following);
    let p = r.follow.position_m.unwrap();
    assert!(
        (p[1] - 3.0).abs() < 0.05 && r.follow.velocity_mps.unwrap()[0] > 0.3,
        "{:?}",
        r.follow
    );
    assert!(r.follow.appearance_distance.unwrap() < 0.1);
}

#[test]
fn dark_colour_is_ignored_and_colour_only_people_get_ir_boxes() {
    let c = calib();
    let mut spec = PeopleSpec::with_ground(GroundSource::Fixed(
        GroundPlane::from_height_tilt(CAM_H, 0.0).unwrap(),
    ));
    // The default weights trust colour in every condition (the adaptive detector works there); a rig whose
    // colour camera is useless at night sets the dark weight to 0.
    spec.lighting = LightingSpec::new(LightingOptions {
        color_weight_dark: 0.0,
        ..LightingOptions::default()
    })
    .unwrap();
    let mut people = People::new(spec, c).unwrap();
    let id = RigidTransform::identity();
    let a = Figure {
        x: 0.0,
        z: 4.0,
        height: 1.7,
        shirt: [20, 20, 20],
    };
    let depth = render_depth(&c.depth, &id, &[a]);
    let reg = render_depth(&c.color, &c.color_from_depth, &[a]);
    let col = [det(box_on(&c.color, &c.color_from_depth, &a))];
    // Daylight, no IR detection: the colour detection alone makes the person, with a box mapped onto the IR grid.
    let day = render_color(&c.color, &c.color_from_depth, &[a], 120);
    let frame = PeopleFrame {
        timestamp_ns: 0,
        depth: &depth,
        ir_detections: &[],
        depth_people: &[],
        color: Some(ColorInput {
            lighting: None,
            image: &day,
            detections: &col,
            registered_depth: Some(&reg),
            camera: &c.color,
        }),
    };
    let r = people.process(&frame).unwrap();
    assert_eq!(r.people.len(), 1);
    let ir_box = r.people[0].ir_box.unwrap();
    assert!(ir_box.iou(&box_on(&c.depth, &id, &a)) > 0.95, "{ir_box:?}");
    // Night: the same colour detection does not count.
    let night = Image::<Rgb8>::filled(960, 540, 2);
    let frame = PeopleFrame {
        timestamp_ns: 100_000_000,
        color: Some(ColorInput {
            lighting: None,
            image: &night,
            ..frame.color.unwrap()
        }),
        ..frame
    };
    let r = people.process(&frame).unwrap();
    assert_eq!(
        (r.condition, r.weights.color, r.people.len()),
        (Some(LightingCondition::Dark), 0.0, 0)
    );
    // Wrong-size depth and going back in time are errors.
    let small = Image::<DepthMm>::new(10, 10);
    assert!(people
        .process(&PeopleFrame {
            depth: &small,
            ..frame
        })
        .is_err());
    assert!(people
        .process(&PeopleFrame {
            timestamp_ns: 0,
            ..frame
        })
        .is_err());
}

#[test]
fn ground_estimated_from_depth() {
    let c = calib();
    let gs = GroundSource::Estimate {
        spec: GroundFitSpec::default(),
        every_frames: 30,
    };
    let mut people = People::new(PeopleSpec::with_ground(gs), c).unwrap();
    // Floor 1 m below a level camera, and one person at 3 m.
    let k = c.depth.intrinsics;
    let a = Figure {
        x: 0.0,
        z: 3.0,
        height: 1.7,
        shirt: [0; 3],
    };
    let b = box_on(&c.depth, &RigidTransform::identity(), &a);
    let depth = Image::<DepthMm>::from_fn(512, 424, |x, y| {
        let dv = y as f64 - k.cy;
        let floor = if dv > 0.5 { CAM_H * k.fy / dv } else { 8.0 };
        let inside = (x as f64) >= b.x
            && (x as f64) < b.right()
            && (y as f64) >= b.y
            && (y as f64) < b.bottom();
        let z = if inside {
            3.0f64.min(floor)
        } else {
            floor.min(8.0)
        };
        (z * 1000.0) as u16
    });
    let r = people
        .process(&PeopleFrame {
            timestamp_ns: 0,
            depth: &depth,
            ir_detections: &[det(b)],
            depth_people: &[],
            color: None,
        })
        .unwrap();
    let g = r.ground.unwrap();
    assert!(
        (g.camera_height_m() - 1.0).abs() < 0.02 && g.tilt_rad().abs() < 0.01,
        "{g:?}"
    );
    let gm = r.people[0].ground_m.unwrap();
    assert!(gm[0].abs() < 0.05 && (gm[1] - 3.0).abs() < 0.05, "{gm:?}");
    assert!(People::new(
        PeopleSpec::with_ground(GroundSource::Estimate {
            spec: GroundFitSpec::default(),
            every_frames: 0
        }),
        c
    )
    .is_err());
}
