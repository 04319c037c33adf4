//! Colour on the depth grid, IR on the colour grid and point clouds, against the synthetic ground truth.

mod common;

use sunlit_camera::RigidTransform;
use sunlit_register::synth::{render_rig, Scene};
use sunlit_register::{CloudFormat, RegisterSpec, Registration, Upsample};

#[test]
fn color_on_depth_matches_truth_and_hides_occluded_pixels() {
    let calib = common::with_color_size(&common::kinect2_like(), 960, 540);
    let frame = render_rig(
        &Scene::person_in_front_of_wall(1.5, 3.0),
        &calib,
        &RigidTransform::identity(),
    )
    .unwrap();
    let mut reg = Registration::new(&calib, RegisterSpec::default()).unwrap();
    let cod = reg.color_on_depth(&frame.depth, &frame.color).unwrap();
    // Truth: a depth pixel's point is hidden from the colour camera when the colour camera's own depth at its
    // projection is clearly nearer.
    let (dw, dh) = (512, 424);
    let depth_from_color = calib.color_from_depth;
    let (mut hidden, mut hidden_marked, mut visible, mut visible_marked, mut diffs) =
        (0, 0, 0, 0, Vec::new());
    for y in 0..dh {
        for x in 0..dw {
            let z = frame.depth_view.depth.get(x, y).unwrap() as f64;
            if z <= 0.0 {
                continue;
            }
            let p = calib.depth.unproject(x as f64, y as f64, z);
            let pc = depth_from_color.apply(p);
            let Some([u, v]) = calib.color.project(pc) else {
                continue;
            };
            let (iu, iv) = (u.round(), v.round());
            if iu < 1.0 || iv < 1.0 || iu >= 959.0 || iv >= 539.0 {
                continue;
            }
            let zc = frame
                .color_view
                .depth
                .get(iu as usize, iv as usize)
                .unwrap() as f64;
            let i = y * dw + x;
            let marked = cod.valid.as_slice()[i] != 0;
            if zc < pc[2] * 0.95 {
                hidden += 1;
                hidden_marked += marked as usize;
            } else if (zc - pc[2]).abs() < 0.01 * pc[2] {
                visible += 1;
                visible_marked += marked as usize;
                if marked {
                    let a = &cod.color.as_slice()[3 * i..3 * i + 3];
                    let b = &frame.depth_view.color.as_slice()[3 * i..3 * i + 3];
                    diffs.push(
                        a.iter()
                            .zip(b)
                            .map(|(&a, &b)| (a as f64 - b as f64).abs())
                            .sum::<f64>(),
                    );
                }
            }
        }
    }
    let median = common::quantile(&mut diffs, 0.5);
    eprintln!(
        "colour on depth: {hidden} hidden ({hidden_marked} wrongly coloured), {visible} visible ({:.4} coloured), colour |diff| median {median}",
        visible_marked as f64 / visible as f64
    );
    assert!(hidden > 1000, "the scene has occlusions");
    assert_eq!(hidden_marked, 0, "occluded depth pixels must get no colour");
    assert!(visible_marked as f64 >= 0.99 * visible as f64);
    assert!(
        median <= 3.0,
        "colour differs from truth: median L1 {median}"
    );
}

#[test]
fn ir_on_color_matches_truth() {
    let calib = common::with_color_size(&common::kinect2_like(), 960, 540);
    let frame = render_rig(
        &Scene::person_in_front_of_wall(1.5, 3.0),
        &calib,
        &RigidTransform::identity(),
    )
    .unwrap();
    let mut reg =
        Registration::new(&calib, RegisterSpec::with_upsample(Upsample::Bilinear)).unwrap();
    let on_color = reg.depth_to_color(&frame.depth, None).unwrap();
    let ir = reg.ir_on_color(&on_color, &frame.ir).unwrap();
    // Truth: the IR the depth camera measured at the surface point each colour pixel sees (exact depth), sampled
    // at the nearest depth pixel; compared relatively, away from IR edges.
    let depth_from_color = calib.color_from_depth.inverse();
    let mut rel = Vec::new();
    for v in 0..540 {
        for u in 0..960 {
            let z = frame.color_view.depth.get(u, v).unwrap() as f64;
            let got = ir.get(u, v).unwrap() as f64;
            if z <= 0.0 || got == 0.0 || on_color.get(u, v) == Some(0) {
                continue;
            }
            let pd = depth_from_color.apply(calib.color.unproject(u as f64, v as f64, z));
            let Some([x, y]) = calib.depth.project(pd) else {
                continue;
            };
            let (x, y) = (x.round() as usize, y.round() as usize);
            if x < 2 || y < 2 || x > 509 || y > 421 {
                continue;
            }
            let t = frame.ir.get(x, y).unwrap() as f64;
            let flat = (-1..=1).all(|d: isize| {
                let q = frame
                    .ir
                    .get((x as isize + d) as usize, (y as isize + d) as usize)
                    .unwrap() as f64;
                (q - t).abs() < 0.05 * t
            });
            if flat && t > 0.0 {
                rel.push((got - t).abs() / t);
            }
        }
    }
    let (n, med, p99) = (
        rel.len(),
        common::quantile(&mut rel, 0.5),
        common::quantile(&mut rel, 0.99),
    );
    eprintln!("IR on colour: {n} pixels, relative |diff| median {med:.4}, p99 {p99:.4}");
    assert!(n > 200_000);
    assert!(med < 0.01 && p99 < 0.05, "median {med}, p99 {p99}");
}

#[test]
fn point_cloud_is_the_true_surface_and_encodes() {
    let calib = common::kinect2_like();
    let frame = render_rig(
        &Scene::person_in_front_of_wall(2.0, 4.0),
        &calib,
        &RigidTransform::identity(),
    )
    .unwrap();
    let reg = Registration::new(&calib, RegisterSpec::default()).unwrap();
    let cloud = reg.point_cloud(&frame.depth, None).unwrap();
    let valid = frame.depth.as_slice().iter().filter(|&&d| d != 0).count();
    assert_eq!(cloud.len(), valid);
    // Depth-camera points are the rendered surface: the depth view's exact depth at the same pixel (to the 0.5 mm
    // quantisation of the raw frame plus the shift).
    let mut k = 0;
    let mut max_err: f64 = 0.0;
    for (i, &raw) in frame.depth.as_slice().iter().enumerate() {
        if raw == 0 {
            continue;
        }
        let zt = frame.depth_view.depth.as_slice()[i] as f64;
        max_err = max_err.max((cloud.points[k][2] as f64 - zt).abs());
        let truth = calib
            .depth
            .unproject((i % 512) as f64, (i / 512) as f64, zt);
        max_err = max_err.max((cloud.points[k][0] as f64 - truth[0]).abs());
        k += 1;
    }
    assert!(max_err < 0.0006, "max error {max_err} m");
    let ply = cloud.encode(CloudFormat::PlyBinary).unwrap();
    let header = format!("element vertex {valid}\n");
    assert!(ply.windows(header.len()).any(|w| w == header.as_bytes()));
    assert_eq!(
        ply.len() - (ply.windows(11).position(|w| w == b"end_header\n").unwrap() + 11),
        valid * 12
    );
    let pcd = String::from_utf8(cloud.encode(CloudFormat::PcdAscii).unwrap()).unwrap();
    assert_eq!(pcd.lines().count(), 11 + valid);
}
