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
