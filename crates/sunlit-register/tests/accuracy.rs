//! Registration against ground truth rendered into the colour camera, on the nine real Kinect v2 calibrations
//! (../shared) and on a Kinect-v2-like calibration built in code.

mod common;

use sunlit_camera::{RgbdCalibration, RigidTransform};
use sunlit_core::{DepthMm, Image};
use sunlit_register::synth::{render_rig, RigFrame, Scene, Shape};
use sunlit_register::{Occlusion, RegisterOptions, RegisterSpec, Registration, Upsample};

#[derive(Debug, Clone, Copy)]
struct Metrics {
    /// Pixels valid in both, |error| median and 99th percentile (mm).
    both: usize,
    mean_mm: f64,
    median_mm: f64,
    p99_mm: f64,
    /// Pixels showing a surface more than 5 % behind the ground truth (background through foreground).
    behind: usize,
    /// Fraction of colour pixels seen by the depth camera that got depth.
    coverage: f64,
    /// Pixels on the wrong surface (|error| > 5 %) farther than 2 px from a true depth edge.
    wrong_off_edge: usize,
    /// Pixels on the wrong surface (all).
    wrong: usize,
}

fn metrics(frame: &RigFrame, reg: &Image<DepthMm>) -> Metrics {
    let gt = &frame.color_view.depth;
    let (w, h) = gt.size();
    let g = gt.as_slice();
    // True depth edges: a 4-neighbour more than 5 % away (or one side empty), dilated by 2 px.
    let mut edge = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let z = g[y * w + x];
            let jump = |q: f32| (q - z).abs() > 0.05 * z.min(q) || (q == 0.0) != (z == 0.0);
            if (x + 1 < w && jump(g[y * w + x + 1])) || (y + 1 < h && jump(g[(y + 1) * w + x])) {
                for yy in y.saturating_sub(2)..(y + 4).min(h) {
                    for xx in x.saturating_sub(2)..(x + 4).min(w) {
                        edge[yy * w + xx] = true;
                    }
                }
            }
        }
    }
    let mut errs = Vec::new();
    let (mut behind, mut wrong, mut wrong_off_edge, mut seen, mut covered) = (0, 0, 0, 0, 0);
    for (i, (&r, &zg)) in reg.as_slice().iter().zip(g).enumerate() {
        if frame.seen_by_depth.as_slice()[i] != 0 {
            seen += 1;
            covered += (r != 0) as usize;
        }
        if r == 0 || zg <= 0.0 {
            continue;
        }
        let gmm = zg as f64 * 1000.0;
        let e = r as f64 - gmm;
        errs.push(e.abs());
        if e > 0.05 * gmm {
            behind += 1;
            if std::env::var("SUNLIT_DEBUG").is_ok_and(|v| v == "1") && behind < 10 {
                eprintln!("behind at ({}, {}): ours {r} mm, truth {gmm:.1} mm, object {}, seen by depth {}", i % w, i / w, frame.color_view.object[i], frame.seen_by_depth.as_slice()[i]);
                let (x0, y0) = (i % w, i / w);
                for yy in y0 - 4..=y0 + 4 {
                    let line: Vec<String> = (x0 - 6..=x0 + 6)
                        .map(|xx| {
                            format!(
                                "{:>5}/{:>5}{}",
                                reg.as_slice()[yy * w + xx],
                                (g[yy * w + xx] * 1000.0) as u32,
                                frame.color_view.object[yy * w + xx]
                            )
                        })
                        .collect();
                    eprintln!("{}", line.join(" "));
                }
            }
        }
        if e.abs() > 0.05 * gmm {
            wrong += 1;
            if !edge[i] {
                wrong_off_edge += 1;
                if std::env::var("SUNLIT_DEBUG").is_ok_and(|v| v == "1") && wrong_off_edge < 30 {
                    eprintln!(
                        "off-edge at ({}, {}): ours {r} mm, truth {gmm:.1} mm, object {}",
                        i % w,
                        i / w,
                        frame.color_view.object[i]
                    );
                }
            }
        }
    }
    let both = errs.len();
    let mean_mm = errs.iter().sum::<f64>() / both.max(1) as f64;
    Metrics {
        both,
        mean_mm,
        median_mm: common::quantile(&mut errs, 0.5),
        p99_mm: common::quantile(&mut errs, 0.99),
        behind,
        coverage: covered as f64 / seen.max(1) as f64,
        wrong_off_edge,
        wrong,
    }
}

fn run(calib: &RgbdCalibration, frame: &RigFrame, spec: RegisterSpec) -> Metrics {
    let mut reg = Registration::new(calib, spec).unwrap();
    let out = reg
        .depth_to_color(&frame.depth, Some(&frame.color))
        .unwrap();
    let m = metrics(frame, &out);
    std::env::set_var("SUNLIT_DEBUG", "0");
    m
}

fn modes() -> Vec<(&'static str, RegisterSpec)> {
    vec![
        ("opencv (none, pixel z-buffer)", RegisterSpec::opencv()),
        (
            "none + footprint occlusion",
            RegisterSpec::new(RegisterOptions {
                upsample: Upsample::None,
                occlusion: Occlusion::Footprint,
                ..Default::default()
            })
            .unwrap(),
        ),
        ("nearest", RegisterSpec::with_upsample(Upsample::Nearest)),
        ("bilinear", RegisterSpec::with_upsample(Upsample::Bilinear)),
        (
            "joint-bilateral",
            RegisterSpec::with_upsample(Upsample::JointBilateral),
        ),
    ]
}

/// The Done-means thresholds. `None`/OpenCV modes are sparse, so coverage applies to upsampling modes only;
/// background-through-foreground must be zero for every mode but OpenCV's pixel z-buffer.
fn check(name: &str, mode: &str, m: &Metrics) {
    eprintln!(
        "{name:>14} {mode:<30} both {:>8} mean {:.3} median {:.3} mm p99 {:.3} mm behind {:>5} coverage {:.4} wrong {:>5} off-edge {:>3}",
        m.both, m.mean_mm, m.median_mm, m.p99_mm, m.behind, m.coverage, m.wrong, m.wrong_off_edge
    );
    assert!(
        m.median_mm <= 1.0,
        "{name} {mode}: median {} mm",
        m.median_mm
    );
    // Nearest copies one depth pixel's value over its ~3x3 colour pixels: on the steep floor that is up to half a
    // depth row of slope (~18 mm at 4 m), so only its median is held to the bar.
    // OpenCV's pixel z-buffer lets background through the gaps between foreground splats (the `behind` count):
    // its p99 is reported, not held to the bar; it exists for parity.
    let p99_bar = match mode {
        "nearest" => 25.0,
        m if m.starts_with("opencv") => f64::INFINITY,
        _ => 5.0,
    };
    assert!(m.p99_mm <= p99_bar, "{name} {mode}: p99 {} mm", m.p99_mm);
    if !mode.starts_with("opencv") {
        assert_eq!(
            m.behind, 0,
            "{name} {mode}: background shows through foreground"
        );
    }
    if matches!(mode, "nearest" | "bilinear" | "joint-bilateral") {
        assert!(m.coverage >= 0.98, "{name} {mode}: coverage {}", m.coverage);
    }
    if mode == "joint-bilateral" {
        assert_eq!(
            m.wrong_off_edge, 0,
            "{name} {mode}: depth edges more than 2 px from the true edge"
        );
    }
}

#[test]
fn kinect2_like_calibration_all_modes() {
    let calib = common::kinect2_like();
    let scene = Scene::person_in_front_of_wall(2.0, 4.0);
    let frame = render_rig(&scene, &calib, &RigidTransform::identity()).unwrap();
    for (mode, spec) in modes() {
        if std::env::var("SUNLIT_DEBUG_MODE").is_ok_and(|m| mode.starts_with(&m)) {
            std::env::set_var("SUNLIT_DEBUG", "1");
        }
        let m = run(&calib, &frame, spec);
        check("kinect2-like", mode, &m);
    }
}

#[test]
fn nine_real_kinect2_calibrations() {
    let Some(calibs) = common::kinect2_calibrations() else {
        return;
    };
    // A wall turned away from the image plane, so the truth is not a whole number of millimetres anywhere.
    let mut scene = Scene::person_in_front_of_wall(1.8, 3.5);
    scene.objects[0].0 = Shape::Plane {
        point: [0.0, 0.0, 3.5],
        normal: [0.35, 0.1, -1.0],
    };
    for (name, calib) in &calibs {
        let frame = render_rig(&scene, calib, &RigidTransform::identity()).unwrap();
        for (mode, spec) in modes() {
            if std::env::var("SUNLIT_DEBUG_MODE").is_ok_and(|m| mode.starts_with(&m)) {
                std::env::set_var("SUNLIT_DEBUG", "1");
            }
            let m = run(calib, &frame, spec);
            check(name, mode, &m);
        }
    }
}
