//! Per-frame cost of the people stage with ~10 people: depth filter + 3D location + tracker + follow target
//! (IR-sized depth), the lighting measure on a 1920x1080 colour frame, and torso histograms on 960x540.
//! Run: `cargo bench -p sunlit-people --bench people`.

use divan::{black_box, Bencher};
use sunlit_camera::{CameraModel, Distortion, Intrinsics};
use sunlit_core::{BBox, DepthMm, Detection, Image, Rgb8};
use sunlit_people::*;

fn main() {
    divan::main();
}

fn camera() -> CameraModel {
    CameraModel::new(
        Intrinsics::new(512, 424, 365.0, 365.0, 255.5, 211.5).unwrap(),
        Distortion::default(),
    )
}

/// Ten 1.7 m people at 2.5..7 m across the view, on a depth image with them at their depths.
fn scene() -> (Image<DepthMm>, Vec<Detection>) {
    let mut depth = Image::<DepthMm>::filled(512, 424, 9000);
    let mut dets = Vec::new();
    for i in 0..10 {
        let z = 2.5 + 0.45 * i as f64;
        let h = 365.0 * 1.7 / z;
        let b = BBox::new(20.0 + 45.0 * i as f64, 211.5 - 0.7 * 365.0 / z, 0.41 * h, h);
        for y in b.y.max(0.0) as usize..(b.bottom() as usize).min(424) {
            for x in b.x as usize..(b.right() as usize).min(512) {
                depth.set(x, y, (z * 1000.0) as u16);
            }
        }
        dets.push(Detection {
            window: b,
            person: b,
            score: 1.0,
        });
    }
    (depth, dets)
}

#[divan::bench]
fn frame_filter_track_follow_10_people(bencher: Bencher) {
    let (depth, dets) = scene();
    let cam = camera();
    let ground = GroundPlane::from_height_tilt(0.7, 0.0).unwrap();
    let filter = DepthFilter::new(DepthFilterSpec::default());
    let noise = DepthNoise::default();
    let mut tracker = Tracker::new(TrackerSpec::default());
    let mut follow = FollowTarget::new(FollowSpec::default());
    let mut ns = 0u64;
    bencher.bench_local(move || {
        ns += 50_000_000;
        let mut obs = Vec::with_capacity(dets.len());
        for d in &dets {
            let out = filter.apply(d, &depth, &cam.intrinsics).unwrap();
            if let Some(p) = locate(&out, &cam, Some(&ground), &noise) {
                if let Some(g) = p.ground_m {
                    obs.push(Observation {
                        ground_cov: p.ground_cov,
                        camera_m: Some(p.camera_m),
                        ..Observation::at(g, d.person)
                    });
                }
            }
        }
        let tracks = tracker.update(ns, &obs).unwrap();
        black_box(follow.update(ns, tracks));
    });
}

#[divan::bench]
fn lighting_measure_1920x1080(bencher: Bencher) {
    let img = Image::<Rgb8>::from_vec(
        1920,
        1080,
        (0..1920 * 1080 * 3).map(|i| (i * 7 % 251) as u8).collect(),
    )
    .unwrap();
    bencher.bench(|| LightingStats::measure(black_box(&img)).unwrap());
}

#[divan::bench]
fn torso_histograms_10_people_960x540(bencher: Bencher) {
    let img = Image::<Rgb8>::from_vec(
        960,
        540,
        (0..960 * 540 * 3).map(|i| (i * 13 % 253) as u8).collect(),
    )
    .unwrap();
    let boxes: Vec<BBox> = (0..10)
        .map(|i| BBox::new(10.0 + 90.0 * i as f64, 100.0, 80.0, 200.0))
        .collect();
    bencher.bench(|| {
        boxes
            .iter()
            .map(|b| ColorHistogram::from_torso(&img, b))
            .collect::<Vec<_>>()
    });
}

#[divan::bench]
fn ground_ransac_512x424(bencher: Bencher) {
    let cam = camera();
    let g = GroundPlane::from_height_tilt(1.2, 0.2).unwrap();
    let depth = Image::<DepthMm>::from_fn(512, 424, |x, y| {
        let (rx, ry) = cam.ray(x as f64, y as f64);
        let n = g.normal();
        let along = n[0] * rx + n[1] * ry + n[2];
        let t = if along < -1e-9 {
            (-1.2 / along).min(6.0)
        } else {
            6.0
        };
        (t * 1000.0) as u16
    });
    bencher.bench(|| {
        estimate_ground(
            black_box(&depth),
            &cam,
            &DepthNoise::default(),
            &GroundFitSpec::default(),
        )
        .unwrap()
    });
}

/// Ten people on both grids for [`People::process`]: IR boxes on the depth grid, colour boxes on 960x540 with
/// registered depth, a 1920x1080 colour frame.
struct TwoGrid {
    calib: sunlit_camera::RgbdCalibration,
    depth: Image<DepthMm>,
    ir: Vec<Detection>,
    reg: Image<DepthMm>,
    col: Vec<Detection>,
    image: Image<Rgb8>,
}

fn two_grid_scene() -> TwoGrid {
    use sunlit_camera::{RgbdCalibration, RigidTransform};
    let color = CameraModel::new(
        Intrinsics::new(960, 540, 540.0, 540.0, 479.5, 269.5).unwrap(),
        Distortion::default(),
    );
    let calib = RgbdCalibration {
        color,
        depth: camera(),
        color_from_depth: RigidTransform::from_translation([-0.052, 0.0, 0.0]),
        depth_shift_mm: 0.0,
    };
    let (depth, ir) = scene();
    let mut reg = Image::<DepthMm>::filled(960, 540, 9000);
    let mut col = Vec::new();
    for d in &ir {
        let z = depth
            .get(d.person.center().0 as usize, d.person.center().1 as usize)
            .unwrap_or(3000) as f64
            / 1000.0;
        let b = color_box_from_depth(&d.person, z, &calib, &calib.color).unwrap();
        for y in b.y.max(0.0) as usize..(b.bottom() as usize).min(540) {
            for x in b.x.max(0.0) as usize..(b.right() as usize).min(960) {
                reg.set(x, y, (z * 1000.0) as u16);
            }
        }
        col.push(Detection {
            window: b,
            person: b,
            score: 1.0,
        });
    }
    let image = Image::<Rgb8>::from_vec(
        1920,
        1080,
        (0..1920 * 1080 * 3).map(|i| (i * 7 % 251) as u8).collect(),
    )
    .unwrap();
    TwoGrid {
        calib,
        depth,
        ir,
        reg,
        col,
        image,
    }
}

#[divan::bench]
fn people_process_ir_only_10_people(bencher: Bencher) {
    let TwoGrid {
        calib, depth, ir, ..
    } = two_grid_scene();
    let spec = PeopleSpec::with_ground(GroundSource::Fixed(
        GroundPlane::from_height_tilt(0.7, 0.0).unwrap(),
    ));
    let mut people = People::new(spec, calib).unwrap();
    let mut ns = 0u64;
    bencher.bench_local(move || {
        ns += 50_000_000;
        black_box(
            people
                .process(&PeopleFrame {
                    timestamp_ns: ns,
                    depth: &depth,
                    ir_detections: &ir,
                    depth_people: &[],
                    color: None,
                })
                .unwrap(),
        );
    });
}

#[divan::bench]
fn people_process_both_10_people(bencher: Bencher) {
    let TwoGrid {
        calib,
        depth,
        ir,
        reg,
        col,
        image,
    } = two_grid_scene();
    let spec = PeopleSpec::with_ground(GroundSource::Fixed(
        GroundPlane::from_height_tilt(0.7, 0.0).unwrap(),
    ));
    let mut people = People::new(spec, calib).unwrap();
    let mut ns = 0u64;
    bencher.bench_local(move || {
        ns += 50_000_000;
        let color = ColorInput {
            lighting: None,
            image: &image,
            detections: &col,
            registered_depth: Some(&reg),
            camera: &calib.color,
        };
        black_box(
            people
                .process(&PeopleFrame {
                    timestamp_ns: ns,
                    depth: &depth,
                    ir_detections: &ir,
                    depth_people: &[],
                    color: Some(color),
                })
                .unwrap(),
        );
    });
}
