//! Parity with OpenCV's findChessboardCorners + cornerSubPix, calibrateCamera and stereoCalibrate on the OpenCV samples.
mod common;

#[test]
fn corners_match_opencv_within_a_tenth_of_a_pixel() {
    let Some(r) = common::reference() else { return };
    let mono = &r.json["mono"];
    let mut worst = 0f64;
    let mut sum = 0f64;
    let mut n = 0usize;
    for name in mono["images"].as_array().unwrap() {
        let name = name.as_str().unwrap();
        let want = mono["corners_px"][name].as_array().unwrap();
        let got = common::detect(&r.dir, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(got.len(), want.len(), "{name}");
        let mut img_worst = 0f64;
        for (g, w) in got.iter().zip(want) {
            let d = (g[0] - w[0].as_f64().unwrap()).hypot(g[1] - w[1].as_f64().unwrap());
            img_worst = img_worst.max(d);
            sum += d;
            n += 1;
        }
        eprintln!("{name}: worst corner distance to OpenCV {img_worst:.4} px");
        worst = worst.max(img_worst);
    }
    eprintln!(
        "all: worst {worst:.4} px, mean {:.4} px over {n} corners",
        sum / n as f64
    );
    assert!(worst < 0.1, "worst corner {worst} px from OpenCV's");
}

#[test]
fn right_camera_boards_are_all_found() {
    let Some(r) = common::reference() else { return };
    for name in r.json["mono"]["images"].as_array().unwrap() {
        let name = name.as_str().unwrap().replace("left", "right");
        let got = common::detect(&r.dir, &name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(got.len(), 54, "{name}");
    }
}

#[test]
fn images_without_a_board_say_board_not_found() {
    let Some(r) = common::reference() else { return };
    for name in ["aloeL.jpg", "messi5.jpg"] {
        let e = common::detect(&r.dir, name).unwrap_err();
        assert!(
            matches!(e, sunlit_calib::CalibError::BoardNotFound { .. }),
            "{name}: {e}"
        );
    }
}

fn detect_all(r: &common::Reference, prefix: &str) -> Vec<Vec<[f64; 2]>> {
    r.json["mono"]["images"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| {
            let name = n.as_str().unwrap().replace("left", prefix);
            common::detect(&r.dir, &name).unwrap()
        })
        .collect()
}

#[test]
fn intrinsics_match_opencv_calibrate_camera() {
    let Some(r) = common::reference() else { return };
    let views = detect_all(&r, "left");
    let spec = sunlit_calib::IntrinsicsSpec::new(sunlit_calib::IntrinsicsOptions {
        fix_aspect_ratio: true,
        ..Default::default()
    })
    .unwrap();
    let c = sunlit_calib::calibrate_intrinsics(&common::board(), &views, 640, 480, &spec).unwrap();
    let k = common::mat3(&r.json["mono"]["K"]);
    let want_rms = r.json["mono"]["rms"].as_f64().unwrap();
    let i = c.camera.intrinsics;
    let dfx = (i.fx / k[0][0] - 1.0) * 100.0;
    let dfy = (i.fy / k[1][1] - 1.0) * 100.0;
    let dc = (i.cx - k[0][2]).hypot(i.cy - k[1][2]);
    eprintln!(
        "ours fx {:.3} fy {:.3} cx {:.3} cy {:.3} dist {:?} rms {:.6} ({} iterations); OpenCV fx {:.3} cx {:.3} cy {:.3} rms {want_rms:.6}",
        i.fx, i.fy, i.cx, i.cy, c.camera.distortion.coeffs(), c.rms_px, c.iterations, k[0][0], k[0][2], k[1][2]
    );
    eprintln!(
        "fx {dfx:+.4}%, fy {dfy:+.4}%, principal point {dc:.3} px; std dev {:?}",
        c.std_dev
    );
    assert!(dfx.abs() < 0.5 && dfy.abs() < 0.5, "fx {dfx}%, fy {dfy}%");
    assert!(dc < 2.0, "principal point {dc} px from OpenCV's");
    assert!(
        c.rms_px <= want_rms + 1e-4,
        "rms {} vs OpenCV {want_rms}",
        c.rms_px
    );
    assert_eq!(c.views.len(), 13);
    assert!(c.std_dev.fx > 0.0 && c.std_dev.fx < 5.0, "{:?}", c.std_dev);
}

fn stereo(r: &common::Reference, fix_intrinsics: bool) -> sunlit_calib::StereoCalibration {
    let left = detect_all(r, "left");
    let right = detect_all(r, "right");
    let intrinsics = sunlit_calib::IntrinsicsSpec::new(sunlit_calib::IntrinsicsOptions {
        fix_aspect_ratio: true,
        ..Default::default()
    })
    .unwrap();
    let spec = sunlit_calib::StereoSpec {
        intrinsics,
        fix_intrinsics,
    };
    sunlit_calib::calibrate_stereo(
        &common::board(),
        &left,
        &right,
        (640, 480),
        (640, 480),
        &spec,
    )
    .unwrap()
}

fn baseline(t: &[f64]) -> f64 {
    (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt()
}

/// The reference ran stereoCalibrate with the rational model (k4..k6) and SAME_FOCAL_LENGTH, which Sunlit's
/// 5-coefficient camera cannot express. The baseline agrees; the rotation about the x axis trades off against the
/// two principal points' cy and differs by ~0.9° — OpenCV itself lands 0.67-0.95° from it with 5 coefficients
/// (see `stereo_matches_opencv_with_the_same_model`).
#[test]
fn stereo_baseline_matches_opencv_reference() {
    let Some(r) = common::reference() else { return };
    let s = stereo(&r, false);
    let st = &r.json["stereo"];
    let want_r = common::mat3(&st["R"]);
    let t: Vec<f64> = st["T"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let want_baseline = baseline(&t);
    let angle = sunlit_calib::rotation_angle_deg(s.b_from_a.rotation(), &want_r);
    let db = (s.baseline_m() / want_baseline - 1.0) * 100.0;
    eprintln!(
        "joint: baseline {:.5} m vs OpenCV reference {want_baseline:.5} m ({db:+.3}%), rotation {angle:.3}° from \
         the rational-model reference, rms {:.4}, b_from_a std (rad, m) {:?}",
        s.baseline_m(),
        s.rms_px,
        s.b_from_a_std
    );
    assert!(db.abs() < 0.5, "baseline off by {db}%");
    assert!(angle < 1.5, "rotation off by {angle}°");
    assert!(s.b_from_a_std[0] > 0.0 && s.b_from_a_std[0] < 0.01);
}

#[test]
fn stereo_matches_opencv_with_the_same_model() {
    let Some(r) = common::reference() else { return };
    let Some(py) = sunlit_testdata::peer_python(&["cv2", "numpy"]) else {
        return;
    };
    let names: Vec<String> = r.json["mono"]["images"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    let script =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/stereo_same_model.py");
    let mut args: Vec<&dyn AsRef<std::ffi::OsStr>> = vec![&r.dir];
    args.extend(names.iter().map(|n| n as &dyn AsRef<std::ffi::OsStr>));
    let stdout = sunlit_testdata::run_peer(&py, &script, &args);
    let cv: serde_json::Value = serde_json::from_slice(&stdout).unwrap();
    let s = stereo(&r, true);
    let t: Vec<f64> = cv["T"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let angle = sunlit_calib::rotation_angle_deg(s.b_from_a.rotation(), &common::mat3(&cv["R"]));
    let db = (s.baseline_m() / baseline(&t) - 1.0) * 100.0;
    eprintln!(
        "fixed intrinsics: baseline {:.5} m vs OpenCV {:.5} m ({db:+.4}%), rotation {angle:.4}° apart",
        s.baseline_m(),
        baseline(&t)
    );
    assert!(db.abs() < 0.5, "baseline off by {db}%");
    assert!(angle < 0.1, "rotation off by {angle}°");
}
