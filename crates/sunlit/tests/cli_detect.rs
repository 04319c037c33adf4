//! `sunlit detect` end to end: JSON lines per image, IR input, drawings, and a bad file among good ones.

mod common;

use common::{generate, sunlit};
use sunlit_testdata::TempDir;

fn first(dir: &std::path::Path) -> std::path::PathBuf {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v.remove(0)
}

fn lines(stdout: &[u8]) -> Vec<serde_json::Value> {
    String::from_utf8_lossy(stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn detects_people_in_colour_and_ir_and_reports_bad_files() {
    let tmp = TempDir::new("cli-detect");
    let rec = generate(tmp.path(), "1");
    let color = first(&rec.join("color"));
    let ir = first(&rec.join("ir"));
    let draw = tmp.path().join("draw");

    // colour: the 480x270 demo frame's people are small, so upscale 2x (coordinates come back in the input image)
    let o = sunlit(&[
        "detect",
        color.to_str().unwrap(),
        "--upscale",
        "2",
        "--draw",
        draw.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = lines(&o.stdout);
    assert_eq!(out.len(), 1);
    assert_eq!(
        (out[0]["width"].as_u64(), out[0]["height"].as_u64()),
        (Some(480), Some(270))
    );
    let dets = out[0]["detections"].as_array().unwrap();
    assert!(dets.len() >= 2, "{}", out[0]);
    for d in dets {
        let w = d["window"].as_array().unwrap();
        let b = d["box"].as_array().unwrap();
        // the person box lies inside its window, and both inside the input image
        assert!(
            b[0].as_f64() >= w[0].as_f64() && b[1].as_f64() >= w[1].as_f64(),
            "{d}"
        );
        assert!(
            w[0].as_f64().unwrap() >= 0.0
                && w[0].as_f64().unwrap() + w[2].as_f64().unwrap() <= 480.0 + 1e-9,
            "{d}"
        );
        assert!(d["score"].as_f64().unwrap() >= 0.0);
    }
    let stem = color.file_stem().unwrap().to_str().unwrap();
    assert!(draw.join(format!("{stem}.png")).exists());

    // IR: 16-bit input through the IR mapping
    let o = sunlit(&["detect", "--ir", ir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = lines(&o.stdout);
    assert_eq!(out[0]["width"].as_u64(), Some(512));
    assert!(
        !out[0]["detections"].as_array().unwrap().is_empty(),
        "{}",
        out[0]
    );

    // a corrupt file among good ones: the good ones are still printed, the bad one is named, the exit is non-zero
    let bad = tmp.path().join("broken.png");
    std::fs::write(&bad, b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let o = sunlit(&[
        "detect",
        color.to_str().unwrap(),
        bad.to_str().unwrap(),
        color.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert_eq!(lines(&o.stdout).len(), 2);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("broken.png") && err.contains("1 of 3 images"),
        "{err}"
    );

    // bad options are errors, not panics
    let o = sunlit(&["detect", color.to_str().unwrap(), "--scale", "0.9"]);
    assert!(!o.status.success());
    let o = sunlit(&[
        "detect",
        color.to_str().unwrap(),
        "--model",
        "no-such-model",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("opencv-default"));
}

#[test]
fn lighting_auto_reports_the_analysis_and_survives_black_white_and_flat_frames() {
    let tmp = TempDir::new("cli-detect-light");
    let mut files = Vec::new();
    for (name, rgb) in [
        ("black", [0u8; 3]),
        ("white", [255; 3]),
        ("teal", [0, 128, 128]),
    ] {
        let img =
            sunlit_core::Image::<sunlit_core::Rgb8>::from_vec(640, 480, rgb.repeat(640 * 480))
                .unwrap();
        let p = tmp.path().join(format!("{name}.png"));
        sunlit_io::image_io::write_png(&p, &img).unwrap();
        files.push(p);
    }
    for mode in ["off", "auto"] {
        let mut args = vec!["detect", "--lighting", mode];
        args.extend(files.iter().map(|p| p.to_str().unwrap()));
        let o = sunlit(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let out = lines(&o.stdout);
        assert_eq!(out.len(), 3);
        let want = ["dark", "overexposed", "normal"];
        for (v, cond) in out.iter().zip(want) {
            assert_eq!(v["detections"].as_array().unwrap().len(), 0, "{v}");
            assert_eq!(v["lighting"]["condition"], cond, "{v}");
            for k in [
                "mean_luminance",
                "exposure_ev",
                "noise_sigma",
                "noise_floor",
                "noise_coarse",
                "clipped_share",
                "crushed_share",
            ] {
                assert!(
                    v["lighting"][k].as_f64().is_some_and(f64::is_finite),
                    "{k}: {v}"
                );
            }
        }
        assert_eq!(
            out[0]["lighting"]["applied"].as_array().unwrap().is_empty(),
            mode == "off"
        );
    }
}
