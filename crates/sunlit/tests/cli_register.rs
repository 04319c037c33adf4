//! `sunlit register` end to end on a generated frame, and its bad-input behaviour: a clear error naming the file
//! and field, a non-zero exit, and no partial outputs.

mod common;

use common::{generate, sunlit};
use std::path::{Path, PathBuf};
use sunlit_testdata::TempDir;

fn first(dir: &Path) -> PathBuf {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v.remove(0)
}

struct Frame {
    _tmp: TempDir,
    calib: PathBuf,
    depth: PathBuf,
    color: PathBuf,
    ir: PathBuf,
    root: PathBuf,
}

fn frame() -> Frame {
    let tmp = TempDir::new("cli-register");
    let rec = generate(tmp.path(), "1");
    Frame {
        calib: rec.join("calibration.toml"),
        depth: first(&rec.join("depth")),
        color: first(&rec.join("color")),
        ir: first(&rec.join("ir")),
        root: tmp.path().to_path_buf(),
        _tmp: tmp,
    }
}

fn register(f: &Frame, depth: &Path, calib: &Path, out: &Path) -> std::process::Output {
    sunlit(&[
        "register",
        "--calib",
        calib.to_str().unwrap(),
        "--depth",
        depth.to_str().unwrap(),
        "--color",
        f.color.to_str().unwrap(),
        "--ir",
        f.ir.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--cloud",
        out.join("cloud.ply").to_str().unwrap(),
    ])
}

#[test]
fn registers_a_frame_and_writes_every_output() {
    let f = frame();
    let out = f.root.join("out");
    let o = register(&f, &f.depth, &f.calib, &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for name in [
        "registered_depth.png",
        "overlay.png",
        "color_on_depth.png",
        "ir_on_color.png",
        "cloud.ply",
    ] {
        assert!(out.join(name).exists(), "{name} missing");
    }
    let reg = image::open(out.join("registered_depth.png")).unwrap();
    assert_eq!((reg.width(), reg.height()), (480, 270));
    let reg = reg.into_luma16();
    let valid = reg.pixels().filter(|p| p.0[0] > 0).count();
    // the scene fills the view: nearly every colour pixel inside the ToF view gets depth
    assert!(valid as f64 > 0.7 * 480.0 * 270.0, "{valid}");
    let ply = std::fs::read(out.join("cloud.ply")).unwrap();
    assert!(ply.starts_with(b"ply\nformat binary_little_endian 1.0"));
}

#[test]
fn wrong_size_corrupt_depth_and_broken_calibration_fail_cleanly() {
    let f = frame();
    // a depth image of the wrong size
    let small = f.root.join("small.png");
    image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(100, 80, vec![1000; 8000])
        .unwrap()
        .save(&small)
        .unwrap();
    let out = f.root.join("o1");
    let o = register(&f, &small, &f.calib, &out);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("small.png") && err.contains("512x424") && err.contains("100x80"),
        "{err}"
    );
    assert!(!out.exists(), "no partial outputs");

    // a truncated PNG
    let bad = f.root.join("truncated.png");
    let bytes = std::fs::read(&f.depth).unwrap();
    std::fs::write(&bad, &bytes[..bytes.len() / 3]).unwrap();
    let out = f.root.join("o2");
    let o = register(&f, &bad, &f.calib, &out);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("truncated.png"));
    assert!(!out.exists());

    // an 8-bit image where depth is expected
    let o = register(&f, &f.color, &f.calib, &f.root.join("o3"));
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("16-bit"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );

    // a calibration with fx = 0
    let text = std::fs::read_to_string(&f.calib).unwrap();
    let broken = f.root.join("broken.toml");
    let fixed = text.replacen("fx = 365", "fx = 0", 1);
    assert_ne!(fixed, text, "the test edits the depth camera's fx");
    std::fs::write(&broken, fixed).unwrap();
    let out = f.root.join("o4");
    let o = register(&f, &f.depth, &broken, &out);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("broken.toml") && err.contains("fx"), "{err}");
    assert!(!out.exists());
}

#[test]
fn a_bad_output_path_fails_before_anything_is_written() {
    let f = frame();
    let out = f.root.join("o5");
    let cloud = f.root.join("nonexistent").join("c.ply");
    let o = sunlit(&[
        "register",
        "--calib",
        f.calib.to_str().unwrap(),
        "--depth",
        f.depth.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--cloud",
        cloud.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("c.ply"), "{err}");
    assert!(
        !out.exists(),
        "overlay.png / registered_depth.png written before the failure"
    );
    // an output folder inside an input (the calibration's folder) is refused
    let inside = f.calib.parent().unwrap().join("calibration.toml").join("x");
    let o = register(&f, &f.depth, &f.calib, &inside);
    assert!(!o.status.success());
}

#[test]
fn images_of_another_size_need_an_explicit_scale() {
    let f = frame();
    // the colour image at half size: the calibration is for 480x270
    let half = f.root.join("half.png");
    image::open(&f.color)
        .unwrap()
        .resize_exact(240, 135, image::imageops::FilterType::Triangle)
        .save(&half)
        .unwrap();
    let args = |out: &Path, scale: bool| {
        let mut v = vec![
            "register".to_string(),
            "--calib".into(),
            f.calib.display().to_string(),
            "--depth".into(),
            f.depth.display().to_string(),
            "--color".into(),
            half.display().to_string(),
            "--out".into(),
            out.display().to_string(),
        ];
        if scale {
            v.push("--scale-calibration".into());
        }
        v
    };
    let out = f.root.join("o6");
    let a = args(&out, false);
    let o = sunlit(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("half.png") && err.contains("240x135"), "{err}");
    assert!(!out.exists());
    let a = args(&out, true);
    let o = sunlit(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let reg = image::open(out.join("registered_depth.png")).unwrap();
    assert_eq!((reg.width(), reg.height()), (240, 135));
}
