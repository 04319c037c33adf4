//! Boards rendered through a known camera: detection accuracy, intrinsics recovery, depth offset, bad input.
use sunlit_calib::synth::{render_board, Gauss};
use sunlit_calib::{
    calibrate_intrinsics, calibrate_stereo, depth_offset, find_chessboard, BoardSpec, CalibError,
    ChessSpec, IntrinsicsOptions, IntrinsicsSpec, StereoOptions, StereoSpec,
};
use sunlit_camera::{CameraModel, Distortion, Intrinsics, RigidTransform};
use sunlit_core::{DepthMm, Image};

fn board() -> BoardSpec {
    BoardSpec::chessboard(9, 6, 0.04).unwrap()
}

fn camera(d: Distortion) -> CameraModel {
    CameraModel::new(
        Intrinsics::new(1280, 720, 1000.0, 1004.0, 641.3, 358.2).unwrap(),
        d,
    )
}

/// Varied tilts and distances, keeping every corner 40 px inside the image.
fn poses(cam: &CameraModel, n: usize) -> Vec<RigidTransform> {
    let b = board();
    let obj = b.object_points();
    let centre = [0.16, 0.1, 0.0];
    let mut out = Vec::new();
    let mut k = 0usize;
    while out.len() < n && k < 500 {
        let f = k as f64;
        k += 1;
        let r = [
            0.6 * (f * 1.3).sin(),
            0.6 * (f * 0.7).cos(),
            0.3 * (f * 2.1).sin(),
        ];
        let z = 0.55 + 0.35 * ((f * 0.37) % 1.0);
        let rot = RigidTransform::from_rodrigues(r, [0.0; 3]);
        let rc = rot.apply(centre);
        let target = [0.1 * (f * 1.7).sin() * z, 0.06 * (f * 1.1).cos() * z, z];
        let pose = RigidTransform::from_rodrigues(
            r,
            [target[0] - rc[0], target[1] - rc[1], target[2] - rc[2]],
        );
        let inside = obj.iter().all(|&p| {
            cam.project(pose.apply(p))
                .is_some_and(|uv| uv[0] > 40.0 && uv[1] > 40.0 && uv[0] < 1240.0 && uv[1] < 680.0)
        });
        if inside {
            out.push(pose);
        }
    }
    out
}

fn project_all(
    cam: &CameraModel,
    poses: &[RigidTransform],
    noise: f64,
    seed: u64,
) -> Vec<Vec<[f64; 2]>> {
    let mut g = Gauss::new(seed);
    let obj = board().object_points();
    poses
        .iter()
        .map(|p| {
            obj.iter()
                .map(|&x| {
                    let uv = cam.project(p.apply(x)).unwrap();
                    [uv[0] + noise * g.normal(), uv[1] + noise * g.normal()]
                })
                .collect()
        })
        .collect()
}

fn levels() -> [Distortion; 3] {
    [
        Distortion::default(),
        Distortion {
            k1: -0.12,
            k2: 0.05,
            p1: 0.0008,
            p2: -0.0005,
            k3: 0.0,
        },
        Distortion {
            k1: -0.3,
            k2: 0.12,
            p1: -0.001,
            p2: 0.0015,
            k3: -0.02,
        },
    ]
}

#[test]
fn focal_lengths_recovered_within_a_fifth_of_a_percent_at_several_distortion_levels() {
    let spec = IntrinsicsSpec::new(IntrinsicsOptions::default()).unwrap();
    for (level, d) in levels().into_iter().enumerate() {
        let cam = camera(d);
        let ps = poses(&cam, 20);
        assert_eq!(ps.len(), 20);
        let views = project_all(&cam, &ps, 0.2, 7 + level as u64);
        let c = calibrate_intrinsics(&board(), &views, 1280, 720, &spec).unwrap();
        let (got, want) = (c.camera.intrinsics, cam.intrinsics);
        let rel = [
            (got.fx / want.fx - 1.0).abs(),
            (got.fy / want.fy - 1.0).abs(),
            (got.cx / want.cx - 1.0).abs(),
            (got.cy / want.cy - 1.0).abs(),
        ];
        let dg = c.camera.distortion.coeffs();
        let dw = d.coeffs();
        let sd = c.std_dev;
        let sds = [sd.k1, sd.k2, sd.p1, sd.p2, sd.k3];
        let z: Vec<f64> = (0..5).map(|i| (dg[i] - dw[i]) / sds[i]).collect();
        eprintln!(
            "level {level}: rel. error fx {:.4}% fy {:.4}% cx {:.4}% cy {:.4}% (std cx {:.2} cy {:.2} px), distortion error / std {z:.2?}, rms {:.3}",
            rel[0] * 100.0,
            rel[1] * 100.0,
            rel[2] * 100.0,
            rel[3] * 100.0,
            sd.cx,
            sd.cy,
            c.rms_px
        );
        // Focal lengths to 0.2%; the principal point is less observable (σ ≈ 1 px here), so within 3σ.
        assert!(rel[0] < 0.002 && rel[1] < 0.002, "level {level}: {rel:?}");
        assert!(
            (got.cx - want.cx).abs() < 3.0 * sd.cx && (got.cy - want.cy).abs() < 3.0 * sd.cy,
            "level {level}"
        );
        // Within the estimated uncertainty (3 sigma, 5 coefficients x 3 levels).
        assert!(z.iter().all(|v| v.abs() < 3.0), "level {level}: {z:?}");
        assert!(
            (c.rms_px - 0.2 * 2f64.sqrt()).abs() < 0.05,
            "rms {}",
            c.rms_px
        );
        assert!(c.views.iter().all(|v| !v.outlier));
    }
}

#[test]
fn rendered_boards_are_detected_at_the_true_corners_and_calibrate() {
    let d = levels()[1];
    let cam = camera(d);
    let ps = poses(&cam, 8);
    let truth = project_all(&cam, &ps, 0.0, 0);
    let spec = ChessSpec::new(board(), 7).unwrap();
    let mut g = Gauss::new(3);
    let mut views = Vec::new();
    let mut worst = 0f64;
    for (pose, want) in ps.iter().zip(&truth) {
        let mut img = render_board(&board(), &cam, pose, 3, 0.7);
        for v in img.as_mut_slice() {
            *v = (*v as f64 + 2.0 * g.normal()).round().clamp(0.0, 255.0) as u8;
        }
        let got = find_chessboard(&img, &spec).unwrap();
        let mut vw = (0f64, 0usize);
        let mut mean = 0.0;
        for (j, (a, b)) in got.iter().zip(want).enumerate() {
            let e = (a[0] - b[0]).hypot(a[1] - b[1]);
            mean += e / 54.0;
            if e > vw.0 {
                vw = (e, j);
            }
            worst = worst.max(e);
        }
        eprintln!("view worst {:.3} at {} mean {mean:.3}", vw.0, vw.1);
        views.push(got);
    }
    eprintln!("rendered: worst corner error {worst:.4} px");
    assert!(worst < 0.1, "worst corner {worst} px from the truth");
    let c = calibrate_intrinsics(
        &board(),
        &views,
        1280,
        720,
        &IntrinsicsSpec::new(Default::default()).unwrap(),
    )
    .unwrap();
    let fx_err = (c.camera.intrinsics.fx / 1000.0 - 1.0).abs();
    eprintln!(
        "rendered: fx error {:.4}%, rms {:.4} px",
        fx_err * 100.0,
        c.rms_px
    );
    assert!(fx_err < 0.002, "fx {}", c.camera.intrinsics.fx);
}

#[test]
fn depth_shift_recovered_from_board_planes() {
    let ir = CameraModel::new(
        Intrinsics::new(512, 424, 365.0, 365.0, 256.5, 207.3).unwrap(),
        Distortion {
            k1: 0.09,
            k2: -0.27,
            p1: 0.0,
            p2: 0.0,
            k3: 0.09,
        },
    );
    let shift = 17.0;
    let mut g = Gauss::new(11);
    let b = board();
    let pose_list: Vec<RigidTransform> = (0..4)
        .map(|i| {
            let f = i as f64;
            let z = 0.8 + 0.6 * f;
            RigidTransform::from_rodrigues([0.3 * f.sin(), 0.4 * f.cos(), 0.0], [-0.16, -0.1, z])
        })
        .collect();
    let depths: Vec<Image<DepthMm>> = pose_list
        .iter()
        .map(|pose| {
            let inv = pose.inverse();
            let (r, o) = (inv.rotation(), *inv.translation());
            Image::from_fn(512, 424, |x, y| {
                let (rx, ry) = ir.ray(x as f64, y as f64);
                let dz = r[2][0] * rx + r[2][1] * ry + r[2][2];
                let z = -o[2] / dz;
                if z > 0.0 && z < 10.0 {
                    (z * 1000.0 - shift + 3.0 * g.normal()).round() as u16
                } else {
                    0
                }
            })
        })
        .collect();
    let views: Vec<(RigidTransform, &Image<DepthMm>)> =
        pose_list.iter().copied().zip(depths.iter()).collect();
    let rep = depth_offset(&ir, &b, &views, 0.5).unwrap();
    eprintln!(
        "depth shift {:.2} mm (true {shift}), {} samples, rms {:.2} -> {:.2} mm, bins {:?}",
        rep.depth_shift_mm, rep.samples, rep.rms_before_mm, rep.rms_after_mm, rep.bins
    );
    assert!(
        (rep.depth_shift_mm - shift).abs() < 0.6,
        "{}",
        rep.depth_shift_mm
    );
    assert!(rep.rms_after_mm < 3.5 && rep.rms_before_mm > 15.0);
    assert!(rep.bins.len() >= 3);
    assert!(rep.per_view.iter().all(|v| v.0 > 1000));
}

#[test]
fn bad_input_gives_clear_errors() {
    let cam = camera(Distortion::default());
    let spec = IntrinsicsSpec::new(IntrinsicsOptions::default()).unwrap();
    let ps = poses(&cam, 5);
    let views = project_all(&cam, &ps, 0.0, 0);

    let e = calibrate_intrinsics(&board(), &views[..2], 1280, 720, &spec).unwrap_err();
    assert_eq!(
        e,
        CalibError::TooFewViews {
            found: 2,
            needed: 3
        }
    );
    assert!(e.to_string().contains("capture more images"), "{e}");
    let e = calibrate_intrinsics(&board(), &[], 1280, 720, &spec).unwrap_err();
    assert!(matches!(e, CalibError::TooFewViews { found: 0, .. }));

    // All boards parallel to the image, only shifted: the focal length is not observable.
    let parallel: Vec<RigidTransform> = (0..6)
        .map(|i| {
            RigidTransform::from_translation([-0.2 + 0.02 * i as f64, -0.1, 0.6 + 0.05 * i as f64])
        })
        .collect();
    let e = calibrate_intrinsics(
        &board(),
        &project_all(&cam, &parallel, 0.1, 1),
        1280,
        720,
        &spec,
    )
    .unwrap_err();
    assert!(matches!(e, CalibError::Degenerate { .. }), "{e}");
    assert!(e.to_string().contains("tilted"), "{e}");
    // All tilted the same way: still parallel to each other.
    let tilted: Vec<RigidTransform> = (0..6)
        .map(|i| {
            RigidTransform::from_rodrigues(
                [0.4, 0.0, 0.0],
                [-0.2 + 0.02 * i as f64, -0.1, 0.6 + 0.05 * i as f64],
            )
        })
        .collect();
    let e = calibrate_intrinsics(
        &board(),
        &project_all(&cam, &tilted, 0.1, 1),
        1280,
        720,
        &spec,
    )
    .unwrap_err();
    assert!(matches!(e, CalibError::Degenerate { .. }), "{e}");

    let stereo = StereoSpec::new(StereoOptions::new(spec)).unwrap();
    let e = calibrate_stereo(
        &board(),
        &views,
        &views[..4],
        (1280, 720),
        (1280, 720),
        &stereo,
    )
    .unwrap_err();
    assert_eq!(
        e,
        CalibError::Mismatch {
            what: "view pairs",
            left: 5,
            right: 4
        }
    );

    let mut bad = views.clone();
    bad[1][3] = [f64::NAN, 1.0];
    assert!(matches!(
        calibrate_intrinsics(&board(), &bad, 1280, 720, &spec),
        Err(CalibError::Invalid { .. })
    ));
    bad[1].pop();
    assert!(matches!(
        calibrate_intrinsics(&board(), &bad, 1280, 720, &spec),
        Err(CalibError::Invalid { .. })
    ));

    let chess = ChessSpec::new(board(), 5).unwrap();
    for img in [
        Image::new(640, 480),
        Image::filled(640, 480, 255),
        Image::new(5, 5),
        Image::new(0, 0),
    ] {
        let e = find_chessboard(&img, &chess).unwrap_err();
        assert!(matches!(e, CalibError::BoardNotFound { .. }), "{e}");
    }
    // Half the board out of view is "not found", never a smaller grid.
    let mut img = render_board(&board(), &cam, &ps[0], 2, 0.7);
    let w = img.width();
    for (i, v) in img.as_mut_slice().iter_mut().enumerate() {
        if i % w > 640 {
            *v = 110;
        }
    }
    assert!(find_chessboard(&img, &chess).is_err());
}

#[test]
fn board_pose_recovers_the_rendering_pose() {
    let cam = camera(levels()[2]);
    for pose in poses(&cam, 4) {
        let pts = &project_all(&cam, &[pose], 0.0, 0)[0];
        let got = sunlit_calib::board_pose(&cam, &board(), pts).unwrap();
        let angle = sunlit_calib::rotation_angle_deg(got.rotation(), pose.rotation());
        let dt: f64 = (0..3)
            .map(|i| (got.translation()[i] - pose.translation()[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(angle < 1e-4 && dt < 1e-6, "angle {angle}, dt {dt}");
    }
}

#[test]
fn full_hd_boards_take_the_half_resolution_path_and_stay_exact() {
    let cam = CameraModel::new(
        Intrinsics::new(1920, 1080, 1400.0, 1402.0, 962.3, 538.9).unwrap(),
        Distortion {
            k1: -0.15,
            k2: 0.06,
            p1: 0.0005,
            p2: -0.0003,
            k3: 0.0,
        },
    );
    let pose = RigidTransform::from_rodrigues([0.4, -0.3, 0.1], [-0.16, -0.1, 0.8]);
    let img = render_board(&board(), &cam, &pose, 2, 0.8);
    let got = find_chessboard(&img, &ChessSpec::new(board(), 11).unwrap()).unwrap();
    let worst = got
        .iter()
        .zip(board().object_points())
        .map(|(a, x)| {
            let b = cam.project(pose.apply(x)).unwrap();
            (a[0] - b[0]).hypot(a[1] - b[1])
        })
        .fold(0.0, f64::max);
    assert!(worst < 0.1, "worst corner {worst} px");
}

#[test]
fn circle_grids_are_found_in_order_on_tilted_renders() {
    use sunlit_calib::{find_circle_grid, BoardKind, CircleSpec};
    let cam = camera(levels()[1]);
    for (kind, cols, rows) in [
        (BoardKind::SymmetricCircles, 7, 5),
        (BoardKind::AsymmetricCircles, 4, 11),
    ] {
        let b = BoardSpec::new(kind, cols, rows, 0.03).unwrap();
        let obj = b.object_points();
        let spec = CircleSpec::new(b).unwrap();
        let mut worst = 0f64;
        for (k, r) in [
            [0.0, 0.0, 0.0],
            [0.35, -0.3, 0.1],
            [-0.3, 0.4, -0.2],
            [0.2, 0.2, 1.4],
        ]
        .iter()
        .enumerate()
        {
            let rot = RigidTransform::from_rodrigues(*r, [0.0; 3]);
            let ext = obj
                .iter()
                .fold([0f64; 2], |m, p| [m[0].max(p[0]), m[1].max(p[1])]);
            let c = rot.apply([ext[0] / 2.0, ext[1] / 2.0, 0.0]);
            let pose = RigidTransform::from_rodrigues(*r, [-c[0], -c[1], 0.6 - c[2]]);
            let img = render_board(&b, &cam, &pose, 3, 0.7);
            let got =
                find_circle_grid(&img, &spec).unwrap_or_else(|e| panic!("{kind:?} view {k}: {e}"));
            let truth: Vec<[f64; 2]> = obj
                .iter()
                .map(|&x| cam.project(pose.apply(x)).unwrap())
                .collect();
            let err = |t: &[[f64; 2]]| {
                got.iter()
                    .zip(t)
                    .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
                    .fold(0.0, f64::max)
            };
            let mut rev = truth.clone();
            rev.reverse();
            // Symmetric layouts are ordered by "first point top-left", which may be the board's last point.
            let e = if kind == BoardKind::SymmetricCircles || (rows % 2 == 0) {
                err(&truth).min(err(&rev))
            } else {
                err(&truth)
            };
            worst = worst.max(e);
        }
        eprintln!("{kind:?}: worst centre error {worst:.3} px");
        assert!(worst < 0.3, "{kind:?}: {worst}");
    }
}

#[test]
fn circle_grids_match_opencv_find_circles_grid() {
    use sunlit_calib::{find_circle_grid, BoardKind, CircleSpec};
    let Some(py) = sunlit_testdata::peer_python(&["cv2"]) else {
        return;
    };
    let tmp = sunlit_testdata::TempDir::new("calib-circles");
    let cam = camera(Distortion::default());
    for (kind, cols, rows, flag) in [
        (BoardKind::SymmetricCircles, 7, 5, "sym"),
        (BoardKind::AsymmetricCircles, 4, 11, "asym"),
    ] {
        let b = BoardSpec::new(kind, cols, rows, 0.03).unwrap();
        let obj = b.object_points();
        let ext = obj
            .iter()
            .fold([0f64; 2], |m, p| [m[0].max(p[0]), m[1].max(p[1])]);
        let r = [0.35, -0.3, 0.1];
        let c =
            RigidTransform::from_rodrigues(r, [0.0; 3]).apply([ext[0] / 2.0, ext[1] / 2.0, 0.0]);
        let pose = RigidTransform::from_rodrigues(r, [-c[0], -c[1], 0.6 - c[2]]);
        let img = render_board(&b, &cam, &pose, 3, 0.7);
        let path = tmp.path().join(format!("{flag}.png"));
        image::GrayImage::from_raw(1280, 720, img.as_slice().to_vec())
            .unwrap()
            .save(&path)
            .unwrap();
        let script =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/circles.py");
        let (cols_s, rows_s, flag_s) = (cols.to_string(), rows.to_string(), flag.to_string());
        let stdout = sunlit_testdata::run_peer(&py, &script, &[&path, &cols_s, &rows_s, &flag_s]);
        let cv: Vec<[f64; 2]> = serde_json::from_slice(&stdout).unwrap();
        let got = find_circle_grid(&img, &CircleSpec::new(b).unwrap()).unwrap();
        let worst = got
            .iter()
            .zip(&cv)
            .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
            .fold(0.0, f64::max);
        eprintln!("{kind:?}: worst distance to OpenCV's centres {worst:.4} px (same order)");
        assert_eq!(got.len(), cv.len());
        assert!(worst < 0.05, "{kind:?}: {worst}");
    }
}

#[test]
fn chessboard_survives_blur_uneven_light_and_ir_contrast() {
    let cam = camera(levels()[1]);
    let ps = poses(&cam, 3);
    let truth = project_all(&cam, &ps, 0.0, 0);
    let spec = ChessSpec::new(board(), 7).unwrap();
    let mut g = Gauss::new(9);
    for (k, (pose, want)) in ps.iter().zip(&truth).enumerate() {
        // Defocus (PSF 2.5 px), a shadow darkening the left part to 20%, and noise.
        let img = render_board(&board(), &cam, pose, 2, 2.5);
        let w = img.width();
        let lit = Image::<sunlit_core::Gray8>::from_vec(
            w,
            img.height(),
            img.as_slice()
                .iter()
                .enumerate()
                .map(|(i, &v)| {
                    let light = (0.2 + 0.8 * (i % w) as f64 / w as f64).min(1.0);
                    (v as f64 * light + 1.5 * g.normal())
                        .round()
                        .clamp(0.0, 255.0) as u8
                })
                .collect(),
        )
        .unwrap();
        let got = find_chessboard(&lit, &spec).unwrap_or_else(|e| panic!("view {k}: {e}"));
        let worst = got
            .iter()
            .zip(want)
            .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
            .fold(0.0, f64::max);
        assert!(worst < 0.25, "view {k}: worst {worst} px");
        // The same view as 16-bit IR (dim, offset) through the contrast stretch.
        let ir = Image::<sunlit_core::Ir16>::from_vec(
            w,
            img.height(),
            img.as_slice().iter().map(|&v| 300 + v as u16 * 6).collect(),
        )
        .unwrap();
        // the contrast stretch boards use: 1st..99th percentile of the non-zero pixels, no gamma
        let stretch = sunlit_hog::IrMapping::new(
            sunlit_hog::IrRange::Percentile {
                low: 1.0,
                high: 99.0,
            },
            1.0,
            true,
        )
        .unwrap();
        let gray = sunlit_hog::ir_to_gray8(&ir, &stretch);
        assert_eq!(find_chessboard(&gray, &spec).unwrap().len(), 54);
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]
    /// Arbitrary pixels (and sizes) never panic the detectors: a board or a clear "not found".
    #[test]
    fn detectors_never_panic_on_random_images(w in 1usize..120, h in 1usize..120, seed in 0u64..1_000_000) {
        let mut g = Gauss::new(seed);
        let img = Image::<sunlit_core::Gray8>::from_fn(w, h, |_, _| (g.uniform() * 256.0) as u8);
        let chess = find_chessboard(&img, &ChessSpec::new(BoardSpec::chessboard(3, 2, 0.01).unwrap(), 3).unwrap());
        let circles = BoardSpec::new(sunlit_calib::BoardKind::SymmetricCircles, 3, 2, 0.01).unwrap();
        let grid = sunlit_calib::find_circle_grid(&img, &sunlit_calib::CircleSpec::new(circles).unwrap());
        for found in [chess, grid] {
            match found {
                // whatever is found is a whole 3x2 board inside the image
                Ok(corners) => {
                    proptest::prop_assert_eq!(corners.len(), 6);
                    for c in &corners {
                        proptest::prop_assert!(c[0] >= 0.0 && c[1] >= 0.0 && c[0] <= w as f64 && c[1] <= h as f64, "{:?}", c);
                    }
                }
                Err(e) => proptest::prop_assert!(matches!(e, sunlit_calib::CalibError::BoardNotFound { .. }), "{}", e),
            }
        }
    }
}

/// A strongly rational lens (an Azure Kinect depth-like radial profile over a narrower field): k1, k2 and k4
/// (denominator) free, k3 = k5 = k6 = 0.
fn rational_lens() -> sunlit_calib::LensDistortion {
    sunlit_calib::LensDistortion {
        k: [0.35, -0.02, 0.0, 0.62, 0.03, 0.0],
        p1: 4e-4,
        p2: -3e-4,
    }
}

fn project_lens(
    k: &Intrinsics,
    d: &sunlit_calib::LensDistortion,
    poses: &[RigidTransform],
    noise: f64,
    seed: u64,
) -> Vec<Vec<[f64; 2]>> {
    let mut g = Gauss::new(seed);
    let obj = board().object_points();
    poses
        .iter()
        .map(|p| {
            obj.iter()
                .map(|&x| {
                    let q = p.apply(x);
                    let (xd, yd) = d.distort(q[0] / q[2], q[1] / q[2]);
                    [
                        k.fx * xd + k.cx + noise * g.normal(),
                        k.fy * yd + k.cy + noise * g.normal(),
                    ]
                })
                .collect()
        })
        .collect()
}

fn rational_spec(fix_aspect_ratio: bool) -> IntrinsicsSpec {
    IntrinsicsSpec::new(IntrinsicsOptions {
        model: sunlit_calib::DistortionModel::Rational,
        fix_aspect_ratio,
        fix_k: [false, false, true, false, true, true],
        ..Default::default()
    })
    .unwrap()
}

/// Worst pixel distance between two lenses over the field the boards covered (every corner's ray).
fn lens_gap_px(
    k: &Intrinsics,
    a: &sunlit_calib::LensDistortion,
    b: &sunlit_calib::LensDistortion,
    poses: &[RigidTransform],
) -> f64 {
    let mut worst = 0f64;
    for p in poses {
        for x in board().object_points() {
            let q = p.apply(x);
            let (ax, ay) = a.distort(q[0] / q[2], q[1] / q[2]);
            let (bx, by) = b.distort(q[0] / q[2], q[1] / q[2]);
            worst = worst.max((k.fx * (ax - bx)).hypot(k.fy * (ay - by)));
        }
    }
    worst
}

/// RMS of the 2D error an unbiased fit leaves: √2 σ per point, less the fitted degrees of freedom.
fn expected_rms(noise: f64, residuals: usize, params: usize) -> f64 {
    noise * std::f64::consts::SQRT_2 * ((residuals - params) as f64 / residuals as f64).sqrt()
}

#[test]
fn rational_lens_recovered_within_noise() {
    let lens = rational_lens();
    let k = Intrinsics::new(1280, 720, 1000.0, 1004.0, 641.3, 358.2).unwrap();
    // Poses chosen with the polynomial part of the lens: close enough for the image bounds.
    let ps = poses(&camera(Distortion::default()), 20);
    let noise = 0.15;
    let views = project_lens(&k, &lens, &ps, noise, 11);
    let c = calibrate_intrinsics(&board(), &views, 1280, 720, &rational_spec(false)).unwrap();
    let got = c.camera.intrinsics;
    let sd = c.std_dev;
    let z = [
        (got.fx - k.fx) / sd.fx,
        (got.fy - k.fy) / sd.fy,
        (got.cx - k.cx) / sd.cx,
        (got.cy - k.cy) / sd.cy,
        (c.distortion.k[0] - lens.k[0]) / sd.k1,
        (c.distortion.k[1] - lens.k[1]) / sd.k2,
        (c.distortion.k[3] - lens.k[3]) / sd.k4,
        (c.distortion.p1 - lens.p1) / sd.p1,
        (c.distortion.p2 - lens.p2) / sd.p2,
    ];
    let gap = lens_gap_px(&k, &lens, &c.distortion, &ps);
    let want_rms = expected_rms(noise, 2 * 54 * 20, 9 + 6 * 20);
    eprintln!(
        "rational: rms {:.4} (expected {want_rms:.4}), error/σ {z:.2?}, lens gap {gap:.4} px over the boards, fixed \
         k3 k5 k6 {:?}; nearest polynomial {:.3} px",
        c.rms_px,
        [c.distortion.k[2], c.distortion.k[4], c.distortion.k[5]],
        c.polynomial_fit_px,
    );
    assert!((c.rms_px / want_rms - 1.0).abs() < 0.05, "rms {}", c.rms_px);
    assert!(z.iter().all(|v| v.abs() < 4.0), "error / σ {z:?}");
    // Less than one point's noise (√2 σ = 0.21 px) anywhere the boards were seen.
    assert!(gap < 0.2, "lens {gap} px from the truth");
    assert_eq!(
        [c.distortion.k[2], c.distortion.k[4], c.distortion.k[5]],
        [0.0; 3]
    );
    // Sunlit's own camera carries the nearest polynomial, which is not exact for this lens.
    assert!(c.polynomial_fit_px > 0.1, "{}", c.polynomial_fit_px);
}

#[test]
fn stereo_rational_pair_with_same_focal_length_recovers_the_rig() {
    let lens_a = rational_lens();
    let lens_b = sunlit_calib::LensDistortion {
        k: [0.2, 0.01, 0.0, 0.45, 0.0, 0.0],
        p1: -2e-4,
        p2: 1e-4,
    };
    let ka = Intrinsics::new(1280, 720, 1000.0, 1000.0 / 1.004, 641.3, 358.2).unwrap();
    let kb = Intrinsics::new(1280, 720, 1000.0, 1000.0 / 1.004, 628.0, 366.5).unwrap();
    let b_from_a = RigidTransform::from_rodrigues([0.01, -0.02, 0.005], [-0.052, 0.001, 0.002]);
    let ps = poses(&camera(Distortion::default()), 16);
    let pb: Vec<RigidTransform> = ps.iter().map(|p| b_from_a.then(p)).collect();
    let noise = 0.1;
    let va = project_lens(&ka, &lens_a, &ps, noise, 21);
    let vb = project_lens(&kb, &lens_b, &pb, noise, 22);
    // The aspect ratio is known (fixed at the guess's), the focal length shared and refined.
    let guess = |_: &Intrinsics| {
        let g = Intrinsics::new(1280, 720, 960.0, 960.0 / 1.004, 639.5, 359.5).unwrap();
        rational_spec(true)
            .with_guess(sunlit_calib::CameraGuess {
                intrinsics: g,
                distortion: Default::default(),
            })
            .unwrap()
    };
    let spec = StereoSpec::new(StereoOptions {
        a: guess(&ka),
        b: guess(&kb),
        fix_intrinsics: false,
        same_focal_length: true,
    })
    .unwrap();
    let s = calibrate_stereo(&board(), &va, &vb, (1280, 720), (1280, 720), &spec).unwrap();
    let angle = sunlit_calib::rotation_angle_deg(s.b_from_a.rotation(), b_from_a.rotation());
    let t = s.b_from_a.translation();
    let tw = b_from_a.translation();
    let dt = ((t[0] - tw[0]).powi(2) + (t[1] - tw[1]).powi(2) + (t[2] - tw[2]).powi(2)).sqrt();
    let (a, b) = (s.a.camera.intrinsics, s.b.camera.intrinsics);
    let gaps = [
        lens_gap_px(&ka, &lens_a, &s.a.distortion, &ps),
        lens_gap_px(&kb, &lens_b, &s.b.distortion, &pb),
    ];
    let sr = s.b_from_a_std;
    let sigma_rot = (sr[0] * sr[0] + sr[1] * sr[1] + sr[2] * sr[2])
        .sqrt()
        .to_degrees();
    let sigma_t = (sr[3] * sr[3] + sr[4] * sr[4] + sr[5] * sr[5]).sqrt();
    // a: fx, cx, cy, k1, k2, k4, p1, p2; b: the same less fx.
    let want_rms = expected_rms(noise, 4 * 54 * 16, 8 + 7 + 6 + 6 * 16);
    eprintln!(
        "stereo rational: rotation {angle:.4}°, translation {:.3} mm off, fx {:.3} (σ {:.3}), fy {:.3}, b cx {:.2} \
         cy {:.2}, lens gaps {gaps:.3?} px, rms {:.4} (expected {want_rms:.4}); σ rotation {sigma_rot:.4}°, \
         translation {:.3} mm",
        dt * 1000.0,
        a.fx,
        s.a.std_dev.fx,
        a.fy,
        b.cx,
        b.cy,
        s.rms_px,
        sigma_t * 1000.0
    );
    assert_eq!((a.fx, a.fy), (b.fx, b.fy));
    assert!((a.fx / a.fy - 1.004).abs() < 1e-12);
    assert!((a.fx - 1000.0).abs() < 4.0 * s.a.std_dev.fx, "fx {}", a.fx);
    assert!(
        angle < 4.0 * sigma_rot && dt < 4.0 * sigma_t,
        "{angle}°, {dt} m"
    );
    assert!(gaps.iter().all(|&g| g < 0.2), "{gaps:?}");
    assert!((s.rms_px / want_rms - 1.0).abs() < 0.05, "rms {}", s.rms_px);
}

#[test]
fn bad_model_options_are_rejected() {
    let e = IntrinsicsSpec::new(IntrinsicsOptions {
        fix_k: [false, false, false, true, false, false],
        ..Default::default()
    })
    .unwrap_err();
    assert!(e.to_string().contains("rational"), "{e}");
    let g = sunlit_calib::CameraGuess {
        intrinsics: Intrinsics::new(1280, 720, 1000.0, 1000.0, 640.0, 360.0).unwrap(),
        distortion: rational_lens(),
    };
    let poly = IntrinsicsSpec::new(IntrinsicsOptions::default()).unwrap();
    assert!(poly.with_guess(g).is_err());
    // A guess for another image size.
    let spec = rational_spec(false).with_guess(g).unwrap();
    let views = project_all(
        &camera(Distortion::default()),
        &poses(&camera(Distortion::default()), 5),
        0.0,
        1,
    );
    let e = calibrate_intrinsics(&board(), &views, 640, 480, &spec).unwrap_err();
    assert!(e.to_string().contains("1280x720"), "{e}");
    let one = IntrinsicsSpec::new(IntrinsicsOptions {
        fix_aspect_ratio: true,
        ..Default::default()
    })
    .unwrap();
    let e = StereoSpec::new(StereoOptions {
        b: one,
        same_focal_length: true,
        ..StereoOptions::new(poly)
    })
    .unwrap_err();
    assert!(e.to_string().contains("aspect"), "{e}");
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(8))]
    /// Noise-free corners through any moderate rational lens: the calibration reproduces every corner.
    #[test]
    fn rational_lenses_fit_noise_free_corners_exactly(k1 in -0.3..0.4f64, k2 in -0.05..0.05f64, k4 in 0.0..0.6f64,
                                                      fy in 990.0..1010.0f64) {
        let lens = sunlit_calib::LensDistortion { k: [k1, k2, 0.0, k4, 0.0, 0.0], p1: 0.0, p2: 0.0 };
        let k = Intrinsics::new(1280, 720, 1000.0, fy, 641.3, 358.2).unwrap();
        let ps = poses(&camera(Distortion::default()), 12);
        let views = project_lens(&k, &lens, &ps, 0.0, 0);
        let c = calibrate_intrinsics(&board(), &views, 1280, 720, &rational_spec(false)).unwrap();
        proptest::prop_assert!(c.rms_px < 1e-4, "rms {}", c.rms_px);
        proptest::prop_assert!(lens_gap_px(&k, &lens, &c.distortion, &ps) < 0.01);
        proptest::prop_assert!((c.camera.intrinsics.fy - fy).abs() < 0.01);
    }
}
