//! `sunlit calibrate intrinsics|stereo|depth` end to end: on the OpenCV samples (skipped without ../shared), on
//! generated IR + depth images (self-contained), and their bad-input errors.

use std::path::{Path, PathBuf};
use std::process::Command;

use sunlit_calib::synth::{render_board, Gauss};
use sunlit_calib::BoardSpec;
use sunlit_camera::formats::iai;
use sunlit_camera::{CameraModel, Distortion, Intrinsics, RigidTransform};
use sunlit_core::{DepthMm, Image, Ir16};
use sunlit_testdata::TempDir;

fn sunlit(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sunlit"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn samples(prefix: &str) -> Option<Vec<String>> {
    let dir = sunlit_testdata::shared("data/opencv-samples")?;
    Some(
        [1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14]
            .iter()
            .map(|i| {
                dir.join(format!("{prefix}{i:02}.jpg"))
                    .display()
                    .to_string()
            })
            .collect(),
    )
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn intrinsics_on_opencv_samples_writes_files_report_and_pictures() {
    let Some(images) = samples("left") else {
        return;
    };
    let tmp = TempDir::new("cli-calib-intr");
    let out = tmp.path().join("out");
    let out_s = out.display().to_string();
    let mut args = vec![
        "calibrate",
        "intrinsics",
        "--board",
        "9x6",
        "--square",
        "0.025",
        "--fix-aspect-ratio",
        "-o",
        &out_s,
    ];
    args.extend(images.iter().map(String::as_str));
    let (ok, stdout, stderr) = sunlit(&args);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("13 of 13 boards found"), "{stdout}");
    let rep = json(&out.join("report.json"));
    let rms = rep["rms_px"].as_f64().unwrap();
    assert!(rms < 0.409, "rms {rms}");
    assert_eq!(rep["per_image"].as_array().unwrap().len(), 13);
    assert!(rep["std_dev"]["fx"].as_f64().unwrap() > 0.0);
    let cam = iai::parse_calib_camera(
        &std::fs::read_to_string(out.join("calib_color.yaml")).unwrap(),
        "calib_color.yaml",
        (640, 480),
    )
    .unwrap();
    assert!(
        (cam.intrinsics.fx / 536.1087 - 1.0).abs() < 0.005,
        "{cam:?}"
    );
    assert!(std::fs::read_to_string(out.join("report.md"))
        .unwrap()
        .contains("| left01.jpg | found |"));
    assert!(out.join("views/left01.png").exists() && out.join("camera.toml").exists());
}

#[test]
fn stereo_on_opencv_pairs_writes_iai_pose() {
    let (Some(left), Some(right)) = (samples("left"), samples("right")) else {
        return;
    };
    let tmp = TempDir::new("cli-calib-stereo");
    let out = tmp.path().join("out");
    let out_s = out.display().to_string();
    let mut args = vec![
        "calibrate",
        "stereo",
        "--ir-is-8bit",
        "--fix-aspect-ratio",
        "-o",
        &out_s,
        "--ir",
    ];
    args.extend(left.iter().map(String::as_str));
    args.push("--color");
    args.extend(right.iter().map(String::as_str));
    let (ok, _, stderr) = sunlit(&args);
    assert!(ok, "{stderr}");
    let pose =
        iai::parse_calib_pose(&std::fs::read_to_string(out.join("calib_pose.yaml")).unwrap())
            .unwrap();
    let t = pose.translation();
    let baseline = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
    assert!(
        (baseline / 0.083_568_6 - 1.0).abs() < 0.005,
        "baseline {baseline}"
    );
    assert!(json(&out.join("report.json"))["used_pairs"].as_u64() == Some(13));
    assert!(
        out.join("views/ir_left01.png").exists() && out.join("views/color_right01.png").exists()
    );
}

/// OpenCV's stereo_calib sample flags: the exact rational model goes to opencv_calibration.yml.
#[test]
fn stereo_with_the_stereo_calib_sample_flags_writes_the_rational_model() {
    let (Some(left), Some(right)) = (samples("left"), samples("right")) else {
        return;
    };
    let tmp = TempDir::new("cli-calib-stereo-rational");
    let out = tmp.path().join("out");
    let out_s = out.display().to_string();
    let mut args = vec![
        "calibrate",
        "stereo",
        "--ir-is-8bit",
        "--rational",
        "--fix-aspect-ratio",
        "--zero-tangential",
        "--fix-k",
        "3,4,5",
        "--same-focal-length",
        "--opencv-init",
        "-o",
        &out_s,
        "--ir",
    ];
    args.extend(left.iter().map(String::as_str));
    args.push("--color");
    args.extend(right.iter().map(String::as_str));
    let (ok, _, stderr) = sunlit(&args);
    assert!(ok, "{stderr}");
    let fs = sunlit_camera::formats::opencv::parse_yaml(
        &std::fs::read_to_string(out.join("opencv_calibration.yml")).unwrap(),
    )
    .unwrap();
    let m1 = fs.mat("M1").unwrap().mat3("M1").unwrap();
    let m2 = fs.mat("M2").unwrap().mat3("M2").unwrap();
    assert_eq!(
        (m1[0][0], m1[1][1]),
        (m2[0][0], m2[1][1]),
        "same focal length"
    );
    let d1 = fs.mat("D1").unwrap().vector(8, "D1").unwrap().to_vec();
    assert_eq!([d1[2], d1[3], d1[4], d1[5], d1[6]], [0.0; 5], "{d1:?}");
    assert!(d1[7] != 0.0, "k6 is free: {d1:?}");
    let t = fs.mat("T").unwrap().vector(3, "T").unwrap().to_vec();
    let baseline = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
    assert!(
        (baseline / 0.083_568_6 - 1.0).abs() < 0.01,
        "baseline {baseline}"
    );
    // Sunlit's own files hold the nearest polynomial and stay readable.
    let pose =
        iai::parse_calib_pose(&std::fs::read_to_string(out.join("calib_pose.yaml")).unwrap())
            .unwrap();
    assert!((pose.translation()[0] - t[0]).abs() < 1e-9);
    let report = json(&out.join("report.json"));
    assert!(
        report["ir"]["camera"]["polynomial_fit_max_px"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("| k6 |") && md.contains("Rational model"),
        "{md}"
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    let tmp = TempDir::new("cli-calib-bad");
    let blank = tmp.path().join("blank.png");
    sunlit_io::image_io::write_png(&blank, &Image::<sunlit_core::Gray8>::filled(320, 240, 128))
        .unwrap();
    let b = blank.display().to_string();
    let out = tmp.path().join("out").display().to_string();
    let (ok, _, stderr) = sunlit(&["calibrate", "intrinsics", "-o", &out, &b, &b, &b]);
    assert!(!ok);
    assert!(
        stderr.contains("no 9x6 board found in any of the 3 images"),
        "{stderr}"
    );
    let (ok, _, stderr) = sunlit(&[
        "calibrate",
        "stereo",
        "-o",
        &out,
        "--ir",
        &b,
        &b,
        "--color",
        &b,
    ]);
    assert!(!ok);
    assert!(
        stderr.contains("2 IR images but 1 colour images"),
        "{stderr}"
    );
    let (ok, _, stderr) = sunlit(&["calibrate", "intrinsics", "--board", "9by6", "-o", &out, &b]);
    assert!(!ok && stderr.contains("--board"), "{stderr}");
    let (ok, _, stderr) = sunlit(&["calibrate", "intrinsics", "--fix-k", "7", "-o", &out, &b]);
    assert!(!ok && stderr.contains("--fix-k 7"), "{stderr}");
    let (ok, _, stderr) = sunlit(&["calibrate", "intrinsics", "--fix-k", "4", "-o", &out, &b]);
    assert!(!ok && stderr.contains("rational"), "{stderr}");
    // Too few views: two good boards.
    let Some(images) = samples("left") else {
        return;
    };
    let (ok, _, stderr) = sunlit(&[
        "calibrate",
        "intrinsics",
        "-o",
        &out,
        &images[0],
        &images[1],
    ]);
    assert!(
        !ok && stderr.contains("too few views: 2 usable, at least 3 needed"),
        "{stderr}"
    );
}

#[test]
fn depth_shift_from_generated_ir_and_depth() {
    let tmp = TempDir::new("cli-calib-depth");
    let dir = tmp.path();
    let board = BoardSpec::chessboard(7, 5, 0.06).unwrap();
    let ir = CameraModel::new(
        Intrinsics::new(512, 424, 365.0, 365.0, 256.5, 207.3).unwrap(),
        Distortion {
            k1: 0.09,
            k2: -0.2,
            p1: 0.0,
            p2: 0.0,
            k3: 0.05,
        },
    );
    std::fs::write(dir.join("calib_ir.yaml"), iai::write_calib_camera(&ir)).unwrap();
    let shift = -9.0;
    let mut g = Gauss::new(5);
    let mut args: Vec<String> = vec![
        "calibrate".into(),
        "depth".into(),
        "--board".into(),
        "7x5".into(),
    ];
    args.extend([
        "--square".into(),
        "0.06".into(),
        "--ir-calib".into(),
        dir.join("calib_ir.yaml").display().to_string(),
    ]);
    args.extend(["-o".into(), dir.join("out").display().to_string()]);
    let (mut irs, mut depths) = (Vec::<PathBuf>::new(), Vec::<PathBuf>::new());
    for i in 0..3 {
        let f = i as f64;
        let pose = RigidTransform::from_rodrigues(
            [0.25 * (f - 1.0), 0.3 * f.cos(), 0.05],
            [-0.18, -0.12, 0.9 + 0.4 * f],
        );
        let gray = render_board(&board, &ir, &pose, 2, 0.7);
        let ir16 = Image::<Ir16>::from_vec(
            512,
            424,
            gray.as_slice()
                .iter()
                .map(|&v| v as u16 * 40 + 100)
                .collect(),
        )
        .unwrap();
        let inv = pose.inverse();
        let (r, o) = (*inv.rotation(), *inv.translation());
        let depth = Image::<DepthMm>::from_fn(512, 424, |x, y| {
            let (rx, ry) = ir.ray(x as f64, y as f64);
            let z = -o[2] / (r[2][0] * rx + r[2][1] * ry + r[2][2]);
            if z > 0.0 && z < 8.0 {
                (z * 1000.0 - shift + 2.0 * g.normal()).round() as u16
            } else {
                0
            }
        });
        let (pi, pd) = (
            dir.join(format!("ir{i}.png")),
            dir.join(format!("depth{i}.png")),
        );
        sunlit_io::image_io::write_png(&pi, &ir16).unwrap();
        sunlit_io::image_io::write_png(&pd, &depth).unwrap();
        irs.push(pi);
        depths.push(pd);
    }
    args.push("--ir".into());
    args.extend(irs.iter().map(|p| p.display().to_string()));
    args.push("--depth".into());
    args.extend(depths.iter().map(|p| p.display().to_string()));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let (ok, _, stderr) = sunlit(&refs);
    assert!(ok, "{stderr}");
    let got =
        iai::parse_calib_depth(&std::fs::read_to_string(dir.join("out/calib_depth.yaml")).unwrap())
            .unwrap();
    assert!((got - shift).abs() < 1.0, "depthShift {got} vs {shift}");
    let rep = json(&dir.join("out/report.json"));
    assert!(!rep["result"]["bins"].as_array().unwrap().is_empty());
}

#[test]
fn intrinsics_from_generated_asymmetric_circle_grids() {
    let tmp = TempDir::new("cli-calib-circles");
    let board = BoardSpec::new(sunlit_calib::BoardKind::AsymmetricCircles, 4, 11, 0.02).unwrap();
    let cam = CameraModel::new(
        Intrinsics::new(640, 480, 600.0, 600.0, 321.0, 238.0).unwrap(),
        Distortion {
            k1: -0.1,
            ..Default::default()
        },
    );
    let mut args: Vec<String> = [
        "calibrate",
        "intrinsics",
        "--pattern",
        "acircles",
        "--board",
        "4x11",
        "--square",
        "0.02",
    ]
    .map(String::from)
    .to_vec();
    args.extend([
        "-o".to_string(),
        tmp.path().join("out").display().to_string(),
    ]);
    for (i, r) in [
        [0.0, 0.0, 0.0],
        [0.4, -0.2, 0.1],
        [-0.3, 0.35, -0.1],
        [0.2, 0.4, 0.3],
        [-0.35, -0.3, 0.0],
    ]
    .iter()
    .enumerate()
    {
        let rot = RigidTransform::from_rodrigues(*r, [0.0; 3]);
        let c = rot.apply([0.07, 0.1, 0.0]);
        let pose = RigidTransform::from_rodrigues(*r, [-c[0], -c[1], 0.5 - c[2]]);
        let img = render_board(&board, &cam, &pose, 2, 0.7);
        let p = tmp.path().join(format!("c{i}.png"));
        sunlit_io::image_io::write_png(&p, &img).unwrap();
        args.push(p.display().to_string());
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let (ok, stdout, stderr) = sunlit(&refs);
    assert!(ok, "{stderr}");
    assert!(stdout.contains("5 of 5 boards found"), "{stdout}");
    let rep = json(&tmp.path().join("out/report.json"));
    let fx = rep["camera"]["fx"].as_f64().unwrap();
    assert!((fx / 600.0 - 1.0).abs() < 0.01, "fx {fx}");
}
