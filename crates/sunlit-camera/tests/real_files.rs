//! Every real calibration in ../shared loads, with plausible values, and round-trips through the writers.
#![allow(clippy::excessive_precision)] // values copied from the real files

use std::fs;
use std::path::Path;

use sunlit_camera::formats::opencv::{parse_xml, parse_yaml};
use sunlit_camera::formats::{iai, ros, sunlit};

const SENSORS: [&str; 9] = [
    "001530565347",
    "002061565347",
    "004429261047",
    "017436750747",
    "155954635247",
    "196605135147",
    "299150235147",
    "307004735147",
    "501467543042",
];

fn read(dir: &Path, name: &str) -> Option<String> {
    fs::read_to_string(dir.join(name)).ok()
}

#[test]
fn all_nine_kinect2_sensors_load_and_round_trip() {
    let Some(root) = sunlit_testdata::shared("data/kinect2-calib") else {
        return;
    };
    let mut without_shift = Vec::new();
    for s in SENSORS {
        let dir = root.join(s);
        let (c, i, p) = (
            read(&dir, "calib_color.yaml").unwrap(),
            read(&dir, "calib_ir.yaml").unwrap(),
            read(&dir, "calib_pose.yaml").unwrap(),
        );
        let d = read(&dir, "calib_depth.yaml");
        if d.is_none() {
            without_shift.push(s);
        }
        let cal =
            iai::parse_kinect2(&c, &i, &p, d.as_deref()).unwrap_or_else(|e| panic!("{s}: {e}"));
        assert_eq!(
            (
                cal.color.width(),
                cal.color.height(),
                cal.depth.width(),
                cal.depth.height()
            ),
            (1920, 1080, 512, 424)
        );
        let (kc, kd) = (cal.color.intrinsics, cal.depth.intrinsics);
        assert!(
            (1000.0..1130.0).contains(&kc.fx) && (kc.fx / kc.fy - 1.0).abs() < 0.01,
            "{s}: colour {kc:?}"
        );
        assert!(
            (930.0..990.0).contains(&kc.cx) && (510.0..570.0).contains(&kc.cy),
            "{s}: colour {kc:?}"
        );
        assert!(
            (300.0..400.0).contains(&kd.fx)
                && (240.0..275.0).contains(&kd.cx)
                && (190.0..230.0).contains(&kd.cy),
            "{s}: ir {kd:?}"
        );
        let t = cal.color_from_depth.translation();
        assert!(
            (t[0] + 0.052).abs() < 0.02 && t[1].abs() < 0.01 && t[2].abs() < 0.1,
            "{s}: T = {t:?}"
        );
        assert!(
            cal.depth_shift_mm.abs() < 100.0,
            "{s}: depth shift {}",
            cal.depth_shift_mm
        );
        if d.is_none() {
            assert_eq!(cal.depth_shift_mm, 0.0);
        }
        // The values are the file's exactly: compare with the generic reader.
        let raw = parse_yaml(&c).unwrap();
        assert_eq!(raw.mat("cameraMatrix").unwrap().data[0], kc.fx);
        // Writers round-trip exactly.
        let back = iai::parse_kinect2(
            &iai::write_calib_camera(&cal.color),
            &iai::write_calib_camera(&cal.depth),
            &iai::write_calib_pose_full(&cal),
            Some(&iai::write_calib_depth(cal.depth_shift_mm)),
        )
        .unwrap();
        assert_eq!(back, cal, "{s}");
        assert_eq!(
            sunlit::parse_rgbd_toml(&sunlit::write_rgbd_toml(&cal)).unwrap(),
            cal,
            "{s}"
        );
        assert_eq!(
            ros::parse_camera_info(&ros::write_camera_info(&cal.color, s)).unwrap(),
            cal.color,
            "{s}"
        );
        // Our fundamental matrix agrees with the one kinect2_calibration wrote.
        let f_file = parse_yaml(&p)
            .unwrap()
            .mat("fundamental")
            .unwrap()
            .data
            .clone();
        let f_ours = parse_yaml(&iai::write_calib_pose_full(&cal))
            .unwrap()
            .mat("fundamental")
            .unwrap()
            .data
            .clone();
        let scale = f_file.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = f_file
            .iter()
            .zip(&f_ours)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            diff < 1e-3 * scale,
            "{s}: fundamental differs by {diff} (scale {scale})\n{f_file:?}\n{f_ours:?}"
        );
    }
    assert_eq!(without_shift, ["299150235147"]);
}

#[test]
fn opencv_sample_files_load() {
    let Some(dir) = sunlit_testdata::shared("data/opencv-samples") else {
        return;
    };
    let xml = parse_xml(&fs::read_to_string(dir.join("stereo_calib.xml")).unwrap()).unwrap();
    let list = xml.seq("imagelist").unwrap();
    assert_eq!(list.len(), 26);
    assert_eq!(
        list[0].clone(),
        sunlit_camera::formats::opencv::FsNode::Str("left01.jpg".into())
    );
    let intr = parse_yaml(&fs::read_to_string(dir.join("intrinsics.yml")).unwrap()).unwrap();
    let m1 = intr.mat("M1").unwrap().mat3("M1").unwrap();
    assert_eq!(m1[0][0], 5.3480326845051309e+02);
    assert_eq!(
        intr.mat("D1").unwrap().vector(5, "D1").unwrap()[1],
        -1.0354662043042675e+00
    );
    let left = parse_yaml(&fs::read_to_string(dir.join("left_intrinsics.yml")).unwrap()).unwrap();
    assert!(matches!(left, sunlit_camera::formats::opencv::FsNode::Map(ref e) if !e.is_empty()));
}

#[test]
fn azure_kinect_calibration_loads_at_the_sample_modes() {
    use sunlit_camera::formats::azure::{parse_azure_kinect, parse_azure_kinect_raw};
    let Some(path) = sunlit_testdata::shared("data/azure-kinect/calibration.json") else {
        return;
    };
    let json = fs::read_to_string(path).unwrap();
    let rig = parse_azure_kinect(&json, (1280, 720), (640, 576)).unwrap();
    let (c, d) = (rig.color.intrinsics, rig.depth.intrinsics);
    // Normalised 0.4927808940410614 x 1024 etc. (see the module docs for the mode arithmetic).
    assert!((d.fx - 0.4927808940410614 * 1024.0).abs() < 1e-9, "{d:?}");
    assert!(
        (d.cx - (0.5129697918891907 * 1024.0 - 192.0 - 0.5)).abs() < 1e-9,
        "{d:?}"
    );
    assert!(
        (d.cy - (0.5169235467910767 * 1024.0 - 180.0 - 0.5)).abs() < 1e-9,
        "{d:?}"
    );
    assert!(
        (c.fx - 0.4779651165008545 * 1280.0).abs() < 1e-9
            && (c.fy - 0.6374239325523376 * 960.0).abs() < 1e-9,
        "{c:?}"
    );
    assert!(
        (c.cy - (0.5066176056861877 * 960.0 - 120.0 - 0.5)).abs() < 1e-9,
        "{c:?}"
    );
    assert!((c.fx / c.fy - 1.0).abs() < 0.01 && (d.fx / d.fy - 1.0).abs() < 0.01);
    // p1 is the file's last parameter, p2 the one before.
    assert_eq!(rig.depth.distortion.p1, 2.0557534298859537e-5);
    assert_eq!(rig.depth.distortion.p2, -7.2104157879948616e-5);
    let t = rig.color_from_depth.translation();
    assert!(
        (t[0] + 0.032083429396152496).abs() < 1e-12 && (t[2] - 0.003883692668750882).abs() < 1e-12,
        "{t:?}"
    );
    let raw = parse_azure_kinect_raw(&json).unwrap();
    let (cm, dm) = (
        raw.color.mode((1280, 720)).unwrap(),
        raw.depth.mode((640, 576)).unwrap(),
    );
    eprintln!(
        "polynomial fit of the rational model: colour 720p max {:.4} px, depth NFOV max {:.4} px",
        cm.fit_max_error_px, dm.fit_max_error_px
    );
    assert!(
        dm.fit_max_error_px < 0.75 && cm.fit_max_error_px < 0.85,
        "{} {}",
        dm.fit_max_error_px,
        cm.fit_max_error_px
    );
    assert_eq!(cm.model, rig.color);
    assert_eq!(
        sunlit::parse_rgbd_toml(&sunlit::write_rgbd_toml(&rig)).unwrap(),
        rig
    );
    for (size, what) in [((1920, 1080), "colour"), ((1000, 700), "colour")] {
        let r = parse_azure_kinect(&json, size, (640, 576));
        if what == "colour" && size.0 == 1000 {
            let e = r.unwrap_err();
            assert!(
                e.to_string()
                    .contains("calibration.json: colour image size"),
                "{e}"
            );
        } else {
            assert_eq!(r.unwrap().color.width(), 1920);
        }
    }
    let e = parse_azure_kinect(&json, (1280, 720), (640, 480)).unwrap_err();
    assert!(e.to_string().contains("depth image size"), "{e}");
    // Each full-sensor and binned mode loads.
    for size in [(320, 288), (512, 512), (1024, 1024)] {
        assert_eq!(raw.depth.mode(size).unwrap().model.width(), size.0);
    }
}
