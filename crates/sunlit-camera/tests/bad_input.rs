//! Bad calibration input gives a structured error naming the file role and the field — one case per kind of
//! damage (fx = 0, non-finite values, non-orthonormal R, wrong matrix sizes, missing keys, garbage, truncation)
//! for every format. Self-contained: the inputs are writer output and an embedded Azure Kinect file.

use sunlit_camera::formats::{azure, iai, ros, sunlit};
use sunlit_camera::{
    CameraError, CameraModel, Distortion, Intrinsics, RgbdCalibration, RigidTransform,
};

fn rig() -> RgbdCalibration {
    let cam = |w, h, f: f64| {
        CameraModel::new(
            Intrinsics::new(
                w,
                h,
                f,
                f + 0.5,
                w as f64 / 2.0 - 0.25,
                h as f64 / 2.0 + 0.75,
            )
            .unwrap(),
            Distortion {
                k1: 0.125,
                k2: -0.5,
                p1: 0.001,
                p2: -0.002,
                k3: 0.75,
            },
        )
    };
    RgbdCalibration {
        color: cam(1920, 1080, 1066.0),
        depth: cam(512, 424, 365.0),
        color_from_depth: RigidTransform::new(
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            [-0.052, 0.0, 0.0],
            "R",
        )
        .unwrap(),
        depth_shift_mm: -23.75,
    }
}

/// The field of an InvalidParameter / MissingField error, or the format of a Parse error.
fn located(e: &CameraError) -> String {
    match e {
        CameraError::InvalidParameter { field, .. } | CameraError::MissingField { field } => {
            field.clone()
        }
        CameraError::Parse { format, .. } => format.to_string(),
        CameraError::ImageSize { what, .. } => what.clone(),
    }
}

fn expect_err<T: std::fmt::Debug>(
    case: &str,
    r: Result<T, CameraError>,
    want: &str,
) -> CameraError {
    let e = r.expect_err(case);
    assert!(
        located(&e).starts_with(want),
        "{case}: error located at `{}`, expected `{want}`: {e}",
        located(&e)
    );
    e
}

#[test]
fn iai_kinect2_camera_files() {
    let r = rig();
    let ir = iai::write_calib_camera(&r.depth);
    let parse = |t: &str| iai::parse_calib_camera(t, "calib_ir.yaml", iai::KINECT2_IR_SIZE);
    assert_eq!(parse(&ir).unwrap(), r.depth);
    let fx = "data: [ 365.0, 0.0, 255.75,";
    assert!(ir.contains(fx), "{ir}");
    expect_err(
        "fx = 0",
        parse(&ir.replacen(fx, "data: [ 0.0, 0.0, 255.75,", 1)),
        "calib_ir.yaml: cameraMatrix (fx)",
    );
    expect_err(
        "fx < 0",
        parse(&ir.replacen(fx, "data: [ -365.0, 0.0, 255.75,", 1)),
        "calib_ir.yaml: cameraMatrix (fx)",
    );
    expect_err(
        "fx NaN",
        parse(&ir.replacen(fx, "data: [ .Nan, 0.0, 255.75,", 1)),
        "calib_ir.yaml: cameraMatrix",
    );
    expect_err(
        "skew",
        parse(&ir.replacen(fx, "data: [ 365.0, 0.5, 255.75,", 1)),
        "calib_ir.yaml: cameraMatrix",
    );
    let e = expect_err(
        "k1 inf",
        parse(&ir.replacen("0.125", ".Inf", 1)),
        "calib_ir.yaml: distortionCoefficients",
    );
    assert!(matches!(e, CameraError::InvalidParameter { .. }));
    // 3x3 declared, 8 values given: a parse error at the matrix, naming it.
    let e = expect_err(
        "short matrix",
        parse(&ir.replacen(fx, "data: [ 365.0, 0.0, 255.75,", 1).replacen(
            "255.75, 0.0,",
            "255.75,",
            1,
        )),
        "calib_ir.yaml",
    );
    assert!(e.to_string().contains("cameraMatrix"), "{e}");
    // A 2x2 camera matrix (consistent declaration): invalid size.
    let two = "%YAML:1.0\ncameraMatrix: !!opencv-matrix\n   rows: 2\n   cols: 2\n   dt: d\n   data: [ 1., 0., 0., 1. ]\ndistortionCoefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0., 0., 0., 0., 0. ]\n";
    let e = expect_err("2x2 K", parse(two), "calib_ir.yaml: cameraMatrix");
    assert!(e.to_string().contains("expected a 3x3 matrix"), "{e}");
    let e = expect_err(
        "missing key",
        parse(&ir.replacen("distortionCoefficients", "distortion", 1)),
        "calib_ir.yaml: distortionCoefficients",
    );
    assert!(matches!(e, CameraError::MissingField { .. }));
    expect_err(
        "garbage",
        parse("\u{0}\u{1}binary ] garbage {"),
        "calib_ir.yaml",
    );
    expect_err("empty", parse(""), "calib_ir.yaml: cameraMatrix");
    // Cut inside what the parser needs (a file cut after its last needed key is still a valid file).
    for cut in [
        20,
        ir.find("365.5").unwrap() + 2,
        ir.find("-0.002").unwrap(),
        ir.find("0.75 ]").unwrap() + 4,
    ] {
        expect_err(
            &format!("truncated at {cut}"),
            parse(&ir[..cut]),
            "calib_ir.yaml",
        );
    }
    let e = expect_err(
        "zero image size",
        iai::parse_calib_camera(&ir, "calib_ir.yaml", (0, 424)),
        "calib_ir.yaml: cameraMatrix",
    );
    assert!(e.to_string().contains("no pixels"), "{e}");
}

#[test]
fn iai_kinect2_pose_and_depth_files() {
    let r = rig();
    let pose = iai::write_calib_pose(&r.color_from_depth);
    assert_eq!(iai::parse_calib_pose(&pose).unwrap(), r.color_from_depth);
    let row0 = "data: [ 1.0, 0.0, 0.0, 0.0,";
    assert!(pose.contains(row0), "{pose}");
    let e = expect_err(
        "non-orthonormal R",
        iai::parse_calib_pose(&pose.replacen(row0, "data: [ 1.0, 0.2, 0.0, 0.0,", 1)),
        "calib_pose.yaml: rotation",
    );
    assert!(e.to_string().contains("orthonormal"), "{e}");
    let e = expect_err(
        "mirror R",
        iai::parse_calib_pose(&pose.replacen(row0, "data: [ -1.0, 0.0, 0.0, 0.0,", 1)),
        "calib_pose.yaml: rotation",
    );
    assert!(e.to_string().contains("determinant"), "{e}");
    expect_err(
        "R NaN",
        iai::parse_calib_pose(&pose.replacen(row0, "data: [ .Nan, 0.0, 0.0, 0.0,", 1)),
        "calib_pose.yaml: rotation",
    );
    expect_err(
        "T inf",
        iai::parse_calib_pose(&pose.replacen("-0.052", "-.Inf", 1)),
        "calib_pose.yaml: translation",
    );
    let t2 = pose.replacen(
        "rows: 3\n   cols: 1\n   dt: d\n   data: [ -0.052, 0.0, 0.0 ]",
        "rows: 2\n   cols: 1\n   dt: d\n   data: [ -0.052, 0.0 ]",
        1,
    );
    assert_ne!(t2, pose);
    expect_err(
        "2-vector T",
        iai::parse_calib_pose(&t2),
        "calib_pose.yaml: translation",
    );
    expect_err(
        "missing T",
        iai::parse_calib_pose(&pose.replacen("translation:", "translatio:", 1)),
        "calib_pose.yaml: translation",
    );
    expect_err(
        "truncated pose",
        iai::parse_calib_pose(&pose[..pose.len() / 4]),
        "calib_pose.yaml",
    );
    expect_err(
        "garbage pose",
        iai::parse_calib_pose("rotation: [ [ ["),
        "calib_pose.yaml",
    );
    expect_err(
        "missing shift",
        iai::parse_calib_depth("%YAML:1.0\n---\n"),
        "calib_depth.yaml: depthShift",
    );
    expect_err(
        "NaN shift",
        iai::parse_calib_depth("%YAML:1.0\ndepthShift: .Nan\n"),
        "calib_depth.yaml: depthShift",
    );
    expect_err(
        "text shift",
        iai::parse_calib_depth("%YAML:1.0\ndepthShift: minus twenty\n"),
        "calib_depth.yaml: depthShift",
    );
    // The rig parser reports the first bad file by role.
    let (c, i) = (
        iai::write_calib_camera(&r.color),
        iai::write_calib_camera(&r.depth),
    );
    expect_err(
        "rig: bad pose",
        iai::parse_kinect2(&c, &i, "nonsense: [", None),
        "calib_pose.yaml",
    );
    expect_err(
        "rig: bad ir",
        iai::parse_kinect2(&c, &c[..40], &pose, None),
        "calib_ir.yaml",
    );
    expect_err(
        "rig: bad depth",
        iai::parse_kinect2(&c, &i, &pose, Some("depthShift: .Inf")),
        "calib_depth.yaml: depthShift",
    );
}

#[test]
fn ros_camera_info() {
    let cam = rig().color;
    let text = ros::write_camera_info(&cam, "rgb");
    assert_eq!(ros::parse_camera_info(&text).unwrap(), cam);
    let fx = "data: [1066.0, 0.0, 959.75,";
    assert!(text.contains(fx), "{text}");
    expect_err(
        "fx = 0",
        ros::parse_camera_info(&text.replacen(fx, "data: [0.0, 0.0, 959.75,", 1)),
        "CameraInfo: camera_matrix (fx)",
    );
    expect_err(
        "fx NaN",
        ros::parse_camera_info(&text.replacen(fx, "data: [.Nan, 0.0, 959.75,", 1)),
        "CameraInfo: camera_matrix",
    );
    expect_err(
        "wrong K size",
        ros::parse_camera_info(&text.replacen("  rows: 3\n  cols: 3", "  rows: 3\n  cols: 2", 1)),
        "CameraInfo: camera_matrix",
    );
    expect_err(
        "missing height",
        ros::parse_camera_info(&text.replacen("image_height", "height", 1)),
        "CameraInfo: image_height",
    );
    expect_err(
        "model",
        ros::parse_camera_info(&text.replacen("plumb_bob", "fisheye", 1)),
        "CameraInfo: distortion_model",
    );
    expect_err("garbage", ros::parse_camera_info("}}}{{{"), "CameraInfo");
    expect_err(
        "truncated",
        ros::parse_camera_info(&text[..text.len() / 3]),
        "CameraInfo",
    );
}

#[test]
fn sunlit_toml() {
    let r = rig();
    let text = sunlit::write_rgbd_toml(&r);
    assert_eq!(sunlit::parse_rgbd_toml(&text).unwrap(), r);
    expect_err(
        "fx = 0",
        sunlit::parse_rgbd_toml(&text.replacen("fx = 365.0", "fx = 0.0", 1)),
        "depth.fx",
    );
    expect_err(
        "cx inf",
        sunlit::parse_rgbd_toml(&text.replacen("cx = 255.75", "cx = inf", 1)),
        "depth.cx",
    );
    expect_err(
        "k1 nan",
        sunlit::parse_rgbd_toml(&text.replacen("k1 = 0.125", "k1 = nan", 1)),
        "color.distortion.k1",
    );
    expect_err(
        "non-orthonormal",
        sunlit::parse_rgbd_toml(&text.replacen("rotation = [[1.0", "rotation = [[1.1", 1)),
        "color_from_depth.rotation",
    );
    expect_err(
        "2x3 R",
        sunlit::parse_rgbd_toml(&text.replacen(", [0.0, 0.0, 1.0]]", "]", 1)),
        "color_from_depth.rotation",
    );
    expect_err(
        "missing depth",
        sunlit::parse_rgbd_toml(&text.replacen("[depth]", "[deep]", 1)),
        "deep",
    );
    expect_err(
        "missing width",
        sunlit::parse_rgbd_toml(&text.replacen("width = 512\n", "", 1)),
        "depth.width",
    );
    expect_err(
        "garbage",
        sunlit::parse_rgbd_toml("[[[ not toml"),
        "Sunlit TOML",
    );
    expect_err(
        "truncated",
        sunlit::parse_rgbd_toml(&text[..text.len() - 30]),
        "Sunlit TOML",
    );
    expect_err("wrong kind", sunlit::parse_camera_toml(&text), "format");
}

const AZURE: &str = r#"{"CalibrationInformation": {"Cameras": [
 {"Intrinsics": {"ModelParameterCount": 14, "ModelParameters": [0.513, 0.517, 0.4928, 0.4929, 0.548, -0.021, -0.0027, 0.890, 0.0861, -0.0139, 0, 0, -7.2e-5, 2.1e-5],
   "ModelType": "CALIBRATION_LensDistortionModelBrownConrady"}, "Location": "CALIBRATION_CameraLocationD0", "Purpose": "CALIBRATION_CameraPurposeDepth",
  "MetricRadius": 1.74, "Rt": {"Rotation": [1, 0, 0, 0, 1, 0, 0, 0, 1], "Translation": [0, 0, 0]}, "SensorHeight": 1024, "SensorWidth": 1024},
 {"Intrinsics": {"ModelParameterCount": 14, "ModelParameters": [0.4998, 0.5066, 0.4780, 0.6374, 0.33, -2.49, 1.45, 0.209, -2.30, 1.375, 0, 0, -1.3e-4, -1.6e-4],
   "ModelType": "CALIBRATION_LensDistortionModelBrownConrady"}, "Location": "CALIBRATION_CameraLocationPV0", "Purpose": "CALIBRATION_CameraPurposePhotoVideo",
  "MetricRadius": 0, "Rt": {"Rotation": [1, 0, 0, 0, 0.99628, 0.08616, 0, -0.08616, 0.99628], "Translation": [-0.0321, -0.0022, 0.0039]}, "SensorHeight": 3072, "SensorWidth": 4096}
]}}"#;

#[test]
fn azure_kinect_json() {
    let p = |t: &str| azure::parse_azure_kinect(t, (1280, 720), (640, 576));
    let rig = p(AZURE).unwrap();
    assert!((rig.color_from_depth.translation()[0] + 0.0321).abs() < 1e-12);
    let cam0 = "CalibrationInformation.Cameras[0]";
    expect_err(
        "fx = 0",
        p(&AZURE.replacen("0.4928, 0.4929", "0, 0.4929", 1)),
        &format!("calibration.json: {cam0}.Intrinsics.ModelParameters (fx)"),
    );
    expect_err(
        "too few params",
        p(&AZURE.replacen(", -7.2e-5, 2.1e-5]", "]", 1)),
        &format!("calibration.json: {cam0}.Intrinsics.ModelParameters"),
    );
    expect_err(
        "string param",
        p(&AZURE.replacen("0.548,", "\"x\",", 1)),
        &format!("calibration.json: {cam0}.Intrinsics.ModelParameters[4]"),
    );
    expect_err(
        "non-orthonormal",
        p(&AZURE.replacen("[1, 0, 0, 0, 0.99628", "[1, 0.3, 0, 0, 0.99628", 1)),
        "calibration.json: CalibrationInformation.Cameras[1].Rt.Rotation",
    );
    expect_err(
        "mm translation",
        p(&AZURE.replacen("[-0.0321,", "[-32.1,", 1)),
        "calibration.json: CalibrationInformation.Cameras[1].Rt.Translation",
    );
    expect_err("no colour camera", p(&AZURE.replacen("PhotoVideo", "Other", 1)), "calibration.json: CalibrationInformation.Cameras[Purpose=CALIBRATION_CameraPurposePhotoVideo]");
    expect_err(
        "missing Rt",
        p(&AZURE.replacen("\"Rt\"", "\"Rx\"", 1)),
        &format!("calibration.json: {cam0}.Rt"),
    );
    expect_err(
        "lens model",
        p(&AZURE.replacen("BrownConrady", "Theta", 1)),
        &format!("calibration.json: {cam0}.Intrinsics.ModelType"),
    );
    expect_err(
        "unknown size",
        azure::parse_azure_kinect(AZURE, (1280, 720), (600, 500)),
        "calibration.json: depth image size",
    );
    expect_err("garbage", p("not json"), "calibration.json");
    expect_err(
        "truncated",
        p(&AZURE[..AZURE.len() / 2]),
        "calibration.json",
    );
}

#[test]
fn azure_rational_6kt_is_refused_not_read_as_brown_conrady() {
    let p = |t: &str| azure::parse_azure_kinect(t, (1280, 720), (640, 576));
    let e = expect_err(
        "Rational6KT",
        p(&AZURE.replacen("BrownConrady", "Rational6KT", 1)),
        "calibration.json: CalibrationInformation.Cameras[0].Intrinsics.ModelType",
    );
    assert!(e.to_string().contains("Rational6KT"), "{e}");
}

/// Finite but absurd values in every format: an error naming the file role and the field, never "0 pixels with
/// depth" later.
#[test]
fn absurd_finite_values_are_refused_in_every_format() {
    let r = rig();
    let mut bad = Vec::new();
    for (what, f) in [
        (
            "fx 1e308",
            (|c: &mut RgbdCalibration| c.color.intrinsics.fx = 1e308) as fn(&mut RgbdCalibration),
        ),
        ("fx 1e-308", |c| c.color.intrinsics.fx = 1e-308),
        ("cx 1e6", |c| c.depth.intrinsics.cx = 1e6),
        ("cx -1e6", |c| c.depth.intrinsics.cx = -1e6),
        ("k1 1e300", |c| c.color.distortion.k1 = 1e300),
        ("p2 5", |c| c.depth.distortion.p2 = 5.0),
        ("translation 100 m", |c| {
            c.color_from_depth = RigidTransform::from_translation([100.0, 0.0, 0.0])
        }),
        ("translation 1e300", |c| {
            c.color_from_depth = RigidTransform::from_translation([0.0, 1e300, 0.0])
        }),
        ("depth shift 1e30", |c| c.depth_shift_mm = 1e30),
    ] {
        let mut c = r;
        f(&mut c);
        bad.push((what, c));
    }
    for (what, c) in &bad {
        assert!(c.validate().is_err(), "{what}");
        // Sunlit TOML names the field
        let e = sunlit::parse_rgbd_toml(&sunlit::write_rgbd_toml(c)).expect_err(what);
        let want = match *what {
            "fx 1e308" | "fx 1e-308" => "color.fx",
            "cx 1e6" | "cx -1e6" => "depth.cx",
            "k1 1e300" => "color.k1",
            "p2 5" => "depth.p2",
            "depth shift 1e30" => "depth_shift_mm",
            _ => "color_from_depth.translation_m",
        };
        assert_eq!(located(&e), want, "{what}: {e}");
        // iai_kinect2 names the file and the key
        let (file, text) = match *what {
            "fx 1e308" | "fx 1e-308" | "k1 1e300" => {
                ("calib_color.yaml", iai::write_calib_camera(&c.color))
            }
            "cx 1e6" | "cx -1e6" | "p2 5" => ("calib_ir.yaml", iai::write_calib_camera(&c.depth)),
            "depth shift 1e30" => ("calib_depth.yaml", iai::write_calib_depth(c.depth_shift_mm)),
            _ => (
                "calib_pose.yaml",
                iai::write_calib_pose(&c.color_from_depth),
            ),
        };
        let e = match file {
            "calib_color.yaml" => iai::parse_calib_camera(&text, file, (1920, 1080)).map(|_| ()),
            "calib_ir.yaml" => iai::parse_calib_camera(&text, file, (512, 424)).map(|_| ()),
            "calib_depth.yaml" => iai::parse_calib_depth(&text).map(|_| ()),
            _ => iai::parse_calib_pose(&text).map(|_| ()),
        }
        .expect_err(what);
        assert!(e.to_string().contains(file), "{what}: {e}");
    }
    // ROS CameraInfo
    let mut cam = r.color;
    cam.intrinsics.fx = 1e308;
    let e = ros::parse_camera_info(&ros::write_camera_info(&cam, "c")).unwrap_err();
    assert!(located(&e).ends_with("camera_matrix (fx)"), "{e}");
    assert!(e.to_string().contains("1e308 px"), "{e}");
    cam = r.color;
    cam.distortion.k1 = 1e300;
    let e = ros::parse_camera_info(&ros::write_camera_info(&cam, "c")).unwrap_err();
    assert!(located(&e).ends_with("distortion_coefficients (k1)"), "{e}");
    // the real values stay accepted
    assert!(r.validate().is_ok());
}

#[test]
fn iai_files_applied_to_images_of_another_size_are_refused() {
    let r = rig();
    let color = iai::write_calib_camera(&r.color);
    let ir = iai::write_calib_camera(&r.depth);
    let pose = iai::write_calib_pose(&r.color_from_depth);
    // a 1920x1080 calibration on 320x180 (cx = 959.75 lies outside) and on 1280x720 (inside, but off-centre)
    for size in [(320, 180), (1280, 720)] {
        let e = iai::parse_kinect2_sized(&color, &ir, &pose, None, size, (512, 424)).unwrap_err();
        let t = e.to_string();
        assert!(
            t.contains("calib_color.yaml") && t.contains("another"),
            "{size:?}: {t}"
        );
    }
    assert!(iai::parse_kinect2_sized(&color, &ir, &pose, None, (1920, 1080), (512, 424)).is_ok());
    // a calibration made at another size, applied at that size, is fine
    let mut half = r;
    half.color.intrinsics = r.color.intrinsics.scaled_to(960, 540).unwrap();
    let c2 = iai::write_calib_camera(&half.color);
    assert!(iai::parse_kinect2_sized(&c2, &ir, &pose, None, (960, 540), (512, 424)).is_ok());
}
