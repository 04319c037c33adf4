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
    let spec = sunlit_calib::StereoSpec::new(sunlit_calib::StereoOptions {
        fix_intrinsics,
        ..sunlit_calib::StereoOptions::new(intrinsics)
    })
    .unwrap();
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

/// Sunlit's default model (5 coefficients, fx = fy) against the reference, which ran stereoCalibrate with the
/// stereo_calib sample's flags (see `stereo_calib_sample_flags_vs_reference` for those). The baseline agrees; the
/// rotation about the x axis trades off against the two principal points' cy and differs by ~0.9°.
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

/// The flags of OpenCV's `samples/cpp/stereo_calib.cpp`, which made the reference: each camera starts from
/// initCameraMatrix2D, rational model with k3 = k4 = k5 = 0 (k1, k2, k6 free), no tangential terms, one shared
/// focal length pair with fx / fy fixed at the start's ratio.
fn stereo_calib_sample_spec(
    left: &[Vec<[f64; 2]>],
    right: &[Vec<[f64; 2]>],
) -> sunlit_calib::StereoSpec {
    use sunlit_calib::{CameraGuess, DistortionModel, IntrinsicsOptions, IntrinsicsSpec};
    let flags = IntrinsicsSpec::new(IntrinsicsOptions {
        model: DistortionModel::Rational,
        fix_aspect_ratio: true,
        zero_tangential: true,
        fix_k: [false, false, true, true, true, false],
        max_iterations: 1000,
        ..Default::default()
    })
    .unwrap();
    let guess = |views: &[Vec<[f64; 2]>]| {
        let k = sunlit_calib::initial_intrinsics(&common::board(), views, 640, 480, None).unwrap();
        flags
            .with_guess(CameraGuess {
                intrinsics: k,
                distortion: Default::default(),
            })
            .unwrap()
    };
    sunlit_calib::StereoSpec::new(sunlit_calib::StereoOptions {
        a: guess(left),
        b: guess(right),
        fix_intrinsics: false,
        same_focal_length: true,
    })
    .unwrap()
}

/// The reference is OpenCV 4.10's stereoCalibrate stopped by the sample's criteria (100 iterations, eps 1e-5):
/// OpenCV 4.10 itself, run on to convergence, lowers its RMS from 0.635 to 0.613 px and turns the rotation by
/// 1.15°, and 4.14 lands 0.39° from it (PARITY.md). The rotation is weakly determined under these flags, so
/// the checks are: the flags' constraints hold exactly, the baseline agrees within 1 %, Sunlit fits the data at
/// least as well as the reference, and the rotation stays within the spread OpenCV's own runs show.
#[test]
fn stereo_calib_sample_flags_vs_reference() {
    let Some(r) = common::reference() else { return };
    let left = detect_all(&r, "left");
    let right = detect_all(&r, "right");
    let spec = stereo_calib_sample_spec(&left, &right);
    let ga = spec.options().a.guess().unwrap().intrinsics;
    let gb = spec.options().b.guess().unwrap().intrinsics;
    let s = sunlit_calib::calibrate_stereo(
        &common::board(),
        &left,
        &right,
        (640, 480),
        (640, 480),
        &spec,
    )
    .unwrap();
    let st = &r.json["stereo"];
    let t = json_vec(&st["T"]);
    let angle = sunlit_calib::rotation_angle_deg(s.b_from_a.rotation(), &common::mat3(&st["R"]));
    let db = (s.baseline_m() / baseline(&t) - 1.0) * 100.0;
    let want_rms = st["rms"].as_f64().unwrap();
    for (c, kk, dd) in [(&s.a, "K1", "D1"), (&s.b, "K2", "D2")] {
        let k = common::mat3(&st[kk]);
        let d = json_vec(&st[dd]);
        let i = c.camera.intrinsics;
        eprintln!(
            "{kk}: ours fx {:.3} fy {:.3} cx {:.3} cy {:.3} k1 {:.4} k2 {:.4} k6 {:.4} | reference fx {:.3} fy {:.3} \
             cx {:.3} cy {:.3} k1 {:.4} k2 {:.4} k6 {:.4}",
            i.fx, i.fy, i.cx, i.cy, c.distortion.k[0], c.distortion.k[1], c.distortion.k[5],
            k[0][0], k[1][1], k[0][2], k[1][2], d[0], d[1], d[7]
        );
    }
    eprintln!(
        "rotation {angle:.4}° from the reference, baseline {:.5} m vs {:.5} m ({db:+.3}%), rms {:.4} vs {want_rms:.4} \
         px ({} iterations)",
        s.baseline_m(),
        baseline(&t),
        s.rms_px,
        s.a.iterations
    );
    let (a, b) = (s.a.camera.intrinsics, s.b.camera.intrinsics);
    let ratio0 = (ga.fx + gb.fx) / (ga.fy + gb.fy);
    assert_eq!((a.fx, a.fy), (b.fx, b.fy), "same focal length");
    assert!(
        (a.fx / a.fy - ratio0).abs() < 1e-12,
        "aspect ratio {} vs {ratio0}",
        a.fx / a.fy
    );
    for d in [&s.a.distortion, &s.b.distortion] {
        assert_eq!([d.p1, d.p2, d.k[2], d.k[3], d.k[4]], [0.0; 5], "{d:?}");
        assert!(d.k[5] != 0.0, "k6 is free: {d:?}");
    }
    assert!(db.abs() < 1.0, "baseline off by {db}%");
    assert!(
        s.rms_px <= want_rms,
        "rms {} vs the reference's {want_rms}",
        s.rms_px
    );
    assert!(angle < 2.5, "rotation {angle}° from the reference");
}

/// calibrateCamera with the rational model's k1, k2, k6 and both tangential terms free. With k1..k6 all free the
/// 13 views do not determine the model (numerator and denominator cancel: both libraries wander to k2 ≈ 147).
const MONO_FLAGS: &[&str] = &[
    "RATIONAL_MODEL",
    "FIX_ASPECT_RATIO",
    "FIX_K3",
    "FIX_K4",
    "FIX_K5",
];

const SAMPLE_STEREO_FLAGS: [&str; 8] = [
    "FIX_ASPECT_RATIO",
    "ZERO_TANGENT_DIST",
    "USE_INTRINSIC_GUESS",
    "SAME_FOCAL_LENGTH",
    "RATIONAL_MODEL",
    "FIX_K3",
    "FIX_K4",
    "FIX_K5",
];

/// Runs `tests/peers/opencv_flags.py` on Sunlit's corners (and, given, Sunlit's stereo result).
fn opencv_flags(
    py: &std::path::Path,
    left: &[Vec<[f64; 2]>],
    right: &[Vec<[f64; 2]>],
    mono_flags: &[&str],
    sunlit: Option<&sunlit_calib::StereoCalibration>,
) -> serde_json::Value {
    let k = |c: &sunlit_calib::IntrinsicsCalibration| {
        let i = c.camera.intrinsics;
        serde_json::json!([[i.fx, 0.0, i.cx], [0.0, i.fy, i.cy], [0.0, 0.0, 1.0]])
    };
    let mut input = serde_json::json!({
        "cols": 9, "rows": 6, "square": 0.025, "size": [640, 480], "left": left, "right": right,
        "mono_flags": mono_flags, "stereo_flags": SAMPLE_STEREO_FLAGS,
    });
    if let Some(s) = sunlit {
        input["sunlit"] = serde_json::json!({
            "K1": k(&s.a), "D1": s.a.distortion.opencv_coeffs(), "K2": k(&s.b), "D2": s.b.distortion.opencv_coeffs(),
        });
    }
    let dir = sunlit_testdata::TempDir::new("calib-flags");
    let path = dir.path().join("input.json");
    std::fs::write(&path, input.to_string()).unwrap();
    let script =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/opencv_flags.py");
    serde_json::from_slice(&sunlit_testdata::run_peer(py, &script, &[&path])).unwrap()
}

fn json_vec(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn stereo_matches_opencv_with_the_stereo_calib_flags() {
    use sunlit_calib::{CameraGuess, LensDistortion};
    let Some(r) = common::reference() else { return };
    let Some(py) = sunlit_testdata::peer_python(&["cv2", "numpy"]) else {
        return;
    };
    let left = detect_all(&r, "left");
    let right = detect_all(&r, "right");
    let cv = opencv_flags(&py, &left, &right, MONO_FLAGS, None);
    let ours = stereo_calib_sample_spec(&left, &right);
    for (side, g) in [("K1", &ours.options().a), ("K2", &ours.options().b)] {
        let k = common::mat3(&cv["init"][side]);
        let i = g.guess().unwrap().intrinsics;
        eprintln!(
            "initCameraMatrix2D {side}: ours fx {:.3} fy {:.3}, OpenCV fx {:.3} fy {:.3}",
            i.fx, i.fy, k[0][0], k[1][1]
        );
    }
    // Start from OpenCV's initial cameras so both fix the same aspect ratio.
    let with = |spec: &sunlit_calib::IntrinsicsSpec, side: &str| {
        let k = common::mat3(&cv["init"][side]);
        let i =
            sunlit_camera::Intrinsics::new(640, 480, k[0][0], k[1][1], k[0][2], k[1][2]).unwrap();
        spec.with_guess(CameraGuess {
            intrinsics: i,
            distortion: LensDistortion::default(),
        })
        .unwrap()
    };
    let o = ours.options();
    let spec = sunlit_calib::StereoSpec::new(sunlit_calib::StereoOptions {
        a: with(&o.a, "K1"),
        b: with(&o.b, "K2"),
        ..*o
    })
    .unwrap();
    let s = sunlit_calib::calibrate_stereo(
        &common::board(),
        &left,
        &right,
        (640, 480),
        (640, 480),
        &spec,
    )
    .unwrap();
    let cv2 = opencv_flags(&py, &left, &right, MONO_FLAGS, Some(&s));
    let report = |name: &str, c: &serde_json::Value| {
        let angle = sunlit_calib::rotation_angle_deg(s.b_from_a.rotation(), &common::mat3(&c["R"]));
        let db = (s.baseline_m() / baseline(&json_vec(&c["T"])) - 1.0) * 100.0;
        let k = common::mat3(&c["K1"]);
        let d = json_vec(&c["D1"]);
        eprintln!(
            "vs OpenCV {name}: rotation {angle:.4}°, baseline {db:+.4}%, rms ours {:.5} OpenCV {:.5}; fx ours {:.3} \
             OpenCV {:.3}; k1 k2 k6 ours {:.4} {:.4} {:.4} OpenCV {:.4} {:.4} {:.4}",
            s.rms_px,
            c["rms"].as_f64().unwrap(),
            s.a.camera.intrinsics.fx,
            k[0][0],
            s.a.distortion.k[0],
            s.a.distortion.k[1],
            s.a.distortion.k[5],
            d[0],
            d[1],
            d[7]
        );
        (angle, db, c["rms"].as_f64().unwrap())
    };
    report("sample criteria (100, 1e-5)", &cv["stereo_sample_criteria"]);
    let (_, _, rms_cv) = report("converged", &cv["stereo"]);
    let (_, _, rms_from) = report("started at Sunlit's result", &cv2["from_sunlit"]);
    let (angle_fixed, db_fixed, rms_fixed) = report(
        "with the intrinsics fixed at Sunlit's",
        &cv2["fixed_sunlit"],
    );
    // Same cost: at Sunlit's intrinsics OpenCV's extrinsics and RMS are Sunlit's.
    assert!(
        angle_fixed < 0.005 && db_fixed.abs() < 0.01,
        "{angle_fixed}°, {db_fixed}%"
    );
    assert!(
        (rms_fixed - s.rms_px).abs() < 1e-4,
        "{rms_fixed} vs {}",
        s.rms_px
    );
    // Sunlit reaches at least OpenCV's minimum, and OpenCV restarted there finds nothing lower.
    assert!(
        s.rms_px <= rms_cv + 1e-4,
        "rms {} vs OpenCV {rms_cv}",
        s.rms_px
    );
    assert!(
        rms_from >= s.rms_px - 1e-3,
        "OpenCV improved Sunlit's result: {rms_from} < {}",
        s.rms_px
    );
    // Sunlit's result is a fixed point of its own optimiser (OpenCV's moves when restarted: PARITY.md).
    let again = |c: &sunlit_calib::IntrinsicsCalibration, spec: &sunlit_calib::IntrinsicsSpec| {
        spec.with_guess(CameraGuess {
            intrinsics: c.camera.intrinsics,
            distortion: c.distortion,
        })
        .unwrap()
    };
    let o = spec.options();
    let spec2 = sunlit_calib::StereoSpec::new(sunlit_calib::StereoOptions {
        a: again(&s.a, &o.a),
        b: again(&s.b, &o.b),
        ..*o
    })
    .unwrap();
    let s2 = sunlit_calib::calibrate_stereo(
        &common::board(),
        &left,
        &right,
        (640, 480),
        (640, 480),
        &spec2,
    )
    .unwrap();
    let moved = sunlit_calib::rotation_angle_deg(s.b_from_a.rotation(), s2.b_from_a.rotation());
    eprintln!(
        "restarted at its own result Sunlit moves {moved:.5}°, rms {:.6} -> {:.6}",
        s.rms_px, s2.rms_px
    );
    assert!(
        moved < 0.01 && (s2.rms_px - s.rms_px).abs() < 1e-5,
        "{moved}°, {} vs {}",
        s2.rms_px,
        s.rms_px
    );

    // One camera, rational model (k1, k2, k6) with fx = fy: OpenCV's calibrateCamera minimum.
    let mono = sunlit_calib::calibrate_intrinsics(
        &common::board(),
        &left,
        640,
        480,
        &sunlit_calib::IntrinsicsSpec::new(sunlit_calib::IntrinsicsOptions {
            model: sunlit_calib::DistortionModel::Rational,
            fix_aspect_ratio: true,
            fix_k: [false, false, true, true, true, false],
            ..Default::default()
        })
        .unwrap(),
    )
    .unwrap();
    let k = common::mat3(&cv["mono"]["K"]);
    let d = json_vec(&cv["mono"]["D"]);
    let rms_mono = cv["mono"]["rms"].as_f64().unwrap();
    let i = mono.camera.intrinsics;
    eprintln!(
        "mono rational: ours fx {:.3} cx {:.3} cy {:.3} d {:?} rms {:.5}; OpenCV fx {:.3} cx {:.3} cy {:.3} d {:?} \
         rms {rms_mono:.5}; nearest polynomial {:.3} px",
        i.fx, i.cx, i.cy, mono.distortion.opencv_coeffs(), mono.rms_px, k[0][0], k[0][2], k[1][2], &d[..8],
        mono.polynomial_fit_px
    );
    assert!(
        mono.rms_px <= rms_mono + 1e-4,
        "rms {} vs OpenCV {rms_mono}",
        mono.rms_px
    );
    let dfx = (i.fx / k[0][0] - 1.0) * 100.0;
    let dc = (i.cx - k[0][2]).hypot(i.cy - k[1][2]);
    let dk = [(0, 0), (1, 1), (5, 7)].map(|(o, c)| (mono.distortion.k[o] - d[c]).abs());
    assert!(
        dfx.abs() < 0.01 && dc < 0.05,
        "fx {dfx}%, principal point {dc} px"
    );
    assert!(
        dk.iter().all(|&e| e < 1e-3),
        "k1, k2, k6 differences {dk:?}"
    );
}
