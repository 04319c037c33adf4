//! Parity with OpenCV (test-time peer `cv2`): FileStorage reads what we write and we read what it writes;
//! our undistortion map equals `initUndistortRectifyMap` and our remap `cv2.remap`.

use std::fs;

use sunlit_camera::formats::iai::{parse_calib_camera, write_calib_camera, KINECT2_IR_SIZE};
use sunlit_camera::formats::opencv::{parse_xml, parse_yaml, FsNode};
use sunlit_camera::UndistortMap;

fn f32s(bytes: &[u8]) -> Vec<f32> {
    bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

#[test]
fn opencv_filestorage_and_undistort_map_agree() {
    // shared data first: without the peers its check would never run
    let Some(dir) = sunlit_testdata::shared("data/kinect2-calib/004429261047") else {
        return;
    };
    let Some(py) = sunlit_testdata::peer_python(&["cv2", "numpy"]) else {
        return;
    };
    let ir_text = fs::read_to_string(dir.join("calib_ir.yaml")).unwrap();
    let ir = parse_calib_camera(&ir_text, "calib_ir.yaml", KINECT2_IR_SIZE).unwrap();
    let tmp = sunlit_testdata::TempDir::new("camera-peer");
    fs::write(tmp.path().join("ours.yaml"), write_calib_camera(&ir)).unwrap();
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/peers/opencv_filestorage.py"
    );
    let stdout = sunlit_testdata::run_peer(
        &py,
        std::path::Path::new(script),
        &[&tmp.path(), &"512", &"424"],
    );
    let json = String::from_utf8(stdout).unwrap();

    // OpenCV read exactly our numbers.
    let read: serde_json::Value = serde_json::from_str(&json).unwrap();
    let k: Vec<f64> = read["K"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let d: Vec<f64> = read["D"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let i = ir.intrinsics;
    assert_eq!(k, vec![i.fx, 0.0, i.cx, 0.0, i.fy, i.cy, 0.0, 0.0, 1.0]);
    assert_eq!(d, ir.distortion.coeffs().to_vec());

    // We read what OpenCV wrote, YAML and XML alike.
    for name in ["cv.yaml", "cv.xml"] {
        let text = fs::read_to_string(tmp.path().join(name)).unwrap();
        let root = if name.ends_with("xml") {
            parse_xml(&text)
        } else {
            parse_yaml(&text)
        }
        .unwrap_or_else(|e| panic!("{name}: {e}\n{text}"));
        if name == "cv.yaml" {
            assert_eq!(
                parse_calib_camera(&text, "calib_ir.yaml", KINECT2_IR_SIZE).unwrap(),
                ir
            );
        }
        assert_eq!(root.mat("cameraMatrix").unwrap().data, k, "{name}");
        assert_eq!(root.str("name").unwrap(), "kinect2 ir", "{name}");
        assert_eq!(root.i64("count").unwrap(), 7, "{name}");
        assert_eq!(
            root.f64("depthShift").unwrap(),
            -23.750166734104035,
            "{name}"
        );
        let floats = root.mat("floats").unwrap();
        assert_eq!(
            (floats.rows, floats.cols, floats.dt.as_str()),
            (1, 3, "f"),
            "{name}"
        );
        // OpenCV writes f32 with 8 significant digits: equal once read back as f32.
        assert_eq!(
            floats.data.iter().map(|&v| v as f32).collect::<Vec<_>>(),
            vec![1.5f32, -2.25, 3e-5],
            "{name}"
        );
        let nested = root.map("nested").unwrap();
        assert_eq!(nested.i64("a").unwrap(), 1);
        assert_eq!(
            nested.seq("list").unwrap(),
            &[FsNode::Int(1), FsNode::Int(2), FsNode::Int(3)],
            "{name}"
        );
    }

    // initUndistortRectifyMap(K, D, I, K, 512x424, CV_32FC1) vs ours.
    let (mx, my) = (
        f32s(&fs::read(tmp.path().join("mapx.f32")).unwrap()),
        f32s(&fs::read(tmp.path().join("mapy.f32")).unwrap()),
    );
    let map = UndistortMap::new(&ir, &ir.intrinsics);
    assert_eq!(mx.len(), map.map_x().len());
    let worst = mx
        .iter()
        .zip(map.map_x())
        .chain(my.iter().zip(map.map_y()))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    eprintln!("undistort map vs OpenCV initUndistortRectifyMap: max |diff| = {worst:.2e} px");
    assert!(worst < 1e-3, "max map difference {worst} px");

    // cv2.remap with those maps: nearest on depth, bilinear on RGB.
    let read = |name: &str| fs::read(tmp.path().join(name)).unwrap();
    let u16s = |b: Vec<u8>| {
        b.chunks_exact(2)
            .map(|c| u16::from_le_bytes([c[0], c[1]]))
            .collect::<Vec<_>>()
    };
    let depth =
        sunlit_core::Image::<sunlit_core::DepthMm>::from_vec(512, 424, u16s(read("depth.u16")))
            .unwrap();
    let ours = map.remap_depth(&depth).unwrap();
    let theirs = u16s(read("depth_remap.u16"));
    let differ = ours
        .as_slice()
        .iter()
        .zip(&theirs)
        .filter(|(a, b)| a != b)
        .count();
    eprintln!(
        "remap nearest vs cv2.remap: {differ} of {} pixels differ",
        theirs.len()
    );
    assert_eq!(differ, 0, "{differ} depth pixels differ");
    let rgb = sunlit_core::Image::<sunlit_core::Rgb8>::from_vec(512, 424, read("rgb.u8")).unwrap();
    let ours = map.remap_rgb(&rgb).unwrap();
    let theirs = read("rgb_remap.u8");
    let worst = ours
        .as_slice()
        .iter()
        .zip(&theirs)
        .map(|(&a, &b)| (a as i32 - b as i32).abs())
        .max()
        .unwrap();
    let off = ours
        .as_slice()
        .iter()
        .zip(&theirs)
        .filter(|(a, b)| a != b)
        .count();
    eprintln!(
        "remap bilinear vs cv2.remap: max |diff| {worst}, {off} of {} values differ",
        theirs.len()
    );
    assert_eq!((worst, off), (0, 0), "bilinear differs");
}

/// The Azure Kinect conventions (mode crop offsets, extrinsics direction) put depth edges on colour edges in the
/// real frame better than the plausible wrong ones.
#[test]
fn azure_kinect_calibration_aligns_depth_edges_with_colour_edges() {
    // shared data first: without the peers its check would never run
    let Some(dir) = sunlit_testdata::shared("data/azure-kinect") else {
        return;
    };
    let Some(py) = sunlit_testdata::peer_python(&["cv2", "numpy"]) else {
        return;
    };
    let json = fs::read_to_string(dir.join("calibration.json")).unwrap();
    let rig =
        sunlit_camera::formats::azure::parse_azure_kinect(&json, (1280, 720), (640, 576)).unwrap();
    let cam = |c: &sunlit_camera::CameraModel| {
        let (k, d) = (c.intrinsics, c.distortion);
        serde_json::json!([k.fx, k.fy, k.cx, k.cy, d.k1, d.k2, d.p1, d.p2, d.k3])
    };
    let r = rig.color_from_depth.rotation();
    let cal = serde_json::json!({
        "depth": cam(&rig.depth), "color": cam(&rig.color),
        "R": r.iter().flatten().collect::<Vec<_>>(), "t": rig.color_from_depth.translation(),
    });
    let tmp = sunlit_testdata::TempDir::new("azure-align");
    let cal_path = tmp.path().join("cal.json");
    fs::write(&cal_path, cal.to_string()).unwrap();
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/peers/azure_alignment.py"
    );
    let stdout = sunlit_testdata::run_peer(&py, std::path::Path::new(script), &[&dir, &cal_path]);
    let scores: serde_json::Value = serde_json::from_slice(&stdout).unwrap();
    eprintln!("depth-edge on colour-edge scores: {scores}");
    let ours = scores["sunlit"].as_f64().unwrap();
    assert!(scores["edge_pixels"].as_u64().unwrap() > 50, "{scores}");
    for wrong in [
        "depth crop y 224 (centred)",
        "colour not cropped",
        "extrinsics inverted",
    ] {
        let s = scores[wrong].as_f64().unwrap();
        assert!(ours > 2.0 * s, "{wrong}: {s} vs ours {ours}");
    }
    // Along x ours is the local optimum (8 px either way scores lower). Not along y: the frame's depth edges are
    // two horizontal lines (rows 344 and 374) facing several parallel colour edges, so y has several peaks.
    for shifted in ["colour x -8 px", "colour x +8 px"] {
        let s = scores[shifted].as_f64().unwrap();
        assert!(ours > s, "{shifted}: {s} vs ours {ours}");
    }
}
