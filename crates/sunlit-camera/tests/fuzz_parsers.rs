//! Stable stand-in for the cargo-fuzz targets in `fuzz/`: every calibration parser is fed mutated real files
//! (and writer output, so it also runs on a fresh clone) and must return `Ok` or `Err`, never panic. Whatever
//! parses must survive a write → parse round trip unchanged.
//!
//! `SUNLIT_FUZZ_ITERS` (default 3000 per seed) runs it longer.

use std::fs;

use sunlit_camera::formats::{azure, iai, opencv, ros, sunlit};
use sunlit_camera::{CameraModel, Distortion, Intrinsics, RgbdCalibration, RigidTransform};

/// xorshift64*: deterministic, so a failure names a reproducible case.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const TOKENS: &[&[u8]] = &[
    b"[",
    b"]",
    b"{",
    b"}",
    b":",
    b": ",
    b"- ",
    b"\n",
    b"\n   ",
    b" ",
    b"\"",
    b"'",
    b"#",
    b",",
    b"!!opencv-matrix",
    b"<",
    b">",
    b"</",
    b"/>",
    b"<_>",
    b"&amp;",
    b"0",
    b"-1",
    b"1e308",
    b"1e999",
    b".Nan",
    b".Inf",
    b"nan",
    b"inf",
    b"99999999999999999999",
    b"rows: 0",
    b"cols: 9999999",
    b"dt: 3d",
    b"%YAML:1.0\n",
    b"---",
    b"\t",
    b"\\",
    b"\xc3\xa9",
    b"= ",
    b"[[",
    b"true",
    b"null",
];

fn mutate(rng: &mut Rng, seed: &[u8]) -> String {
    let mut b = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(b.len() + 1);
        match rng.below(7) {
            0 => b.truncate(at),
            1 if !b.is_empty() => {
                let i = at.min(b.len() - 1);
                b[i] = rng.next() as u8;
            }
            2 => {
                let t = TOKENS[rng.below(TOKENS.len())];
                b.splice(at..at, t.iter().copied());
            }
            3 => {
                let end = (at + rng.below(40)).min(b.len());
                b.drain(at..end);
            }
            4 => {
                // Duplicate a chunk (repeated keys, deeper nesting).
                let end = (at + rng.below(200)).min(b.len());
                let chunk = b[at..end].to_vec();
                let to = rng.below(b.len() + 1);
                b.splice(to..to, chunk);
            }
            5 => {
                let t = TOKENS[rng.below(TOKENS.len())];
                let end = (at + t.len()).min(b.len());
                b.splice(at..end, t.iter().copied());
            }
            _ => {
                let n = rng.below(300);
                let c = *b"[{-"[rng.below(3)].to_le_bytes().first().unwrap_or(&b'[');
                b.splice(at..at, std::iter::repeat_n(c, n));
            }
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

fn iters() -> usize {
    std::env::var("SUNLIT_FUZZ_ITERS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3000)
}

/// Runs `body` on `iters()` mutations of every seed. `body` says whether its input parsed: every seed must, and
/// some mutants must too (mutants that all fail the first check would test nothing past it).
fn fuzz(name: &str, seeds: &[String], body: impl FnMut(&str) -> bool) {
    fuzz_n(name, seeds, iters(), body)
}

fn fuzz_n(name: &str, seeds: &[String], iters: usize, mut body: impl FnMut(&str) -> bool) {
    assert!(!seeds.is_empty(), "{name}: no seeds");
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ name.len() as u64);
    let start = std::time::Instant::now();
    let (mut n, mut parsed) = (0, 0);
    for (k, seed) in seeds.iter().enumerate() {
        assert!(body(seed), "{name}: seed {k} does not parse:\n{seed}");
        for _ in 0..iters {
            parsed += body(&mutate(&mut rng, seed.as_bytes())) as usize;
            n += 1;
        }
    }
    eprintln!(
        "fuzz {name}: {n} inputs ({parsed} parsed) in {:.2} s",
        start.elapsed().as_secs_f64()
    );
    assert!(
        parsed > 0 && parsed < n,
        "{name}: {parsed} of {n} mutants parsed"
    );
}

fn rig() -> RgbdCalibration {
    let cam = |w, h, f: f64, k1| {
        CameraModel::new(
            Intrinsics::new(
                w,
                h,
                f,
                f * 1.001,
                w as f64 / 2.0 - 0.3,
                h as f64 / 2.0 + 0.2,
            )
            .unwrap(),
            Distortion {
                k1,
                k2: -0.1,
                p1: 1e-3,
                p2: -2e-4,
                k3: 0.05,
            },
        )
    };
    RgbdCalibration {
        color: cam(1920, 1080, 1066.0, 0.07),
        depth: cam(512, 424, 365.0, 0.13),
        color_from_depth: RigidTransform::from_rodrigues(
            [0.001, 0.003, -0.007],
            [-0.052, 0.0007, -0.007],
        ),
        depth_shift_mm: -23.75,
    }
}

fn shared_files(rel: &[&str]) -> Vec<String> {
    rel.iter()
        .filter_map(|r| sunlit_testdata::shared(r))
        .filter_map(|p| fs::read_to_string(p).ok())
        .collect()
}

fn yaml_body(s: &str) -> bool {
    let Ok(node) = opencv::parse_yaml(s) else {
        return false;
    };
    let text = opencv::write_yaml(&node);
    let back = opencv::parse_yaml(&text)
        .unwrap_or_else(|e| panic!("re-read failed: {e}\ninput:\n{s}\nwritten:\n{text}"));
    // NaN != NaN: compare the text instead.
    assert_eq!(opencv::write_yaml(&back), text, "input:\n{s}");
    true
}

/// XML parses to the same tree YAML writes and reads back.
fn xml_body(s: &str) -> bool {
    let Ok(node) = opencv::parse_xml(s) else {
        return false;
    };
    let text = opencv::write_yaml(&node);
    let back = opencv::parse_yaml(&text).unwrap_or_else(|e| {
        panic!("XML tree does not survive YAML: {e}\ninput:\n{s}\nwritten:\n{text}")
    });
    assert_eq!(opencv::write_yaml(&back), text, "input:\n{s}");
    true
}

fn iai_body(s: &str) -> bool {
    let size = iai::KINECT2_IR_SIZE;
    let mut any = false;
    if let Ok(cam) = iai::parse_calib_camera(s, "calib_ir.yaml", size) {
        any = true;
        cam.check_plausible().unwrap();
        assert_eq!(
            iai::parse_calib_camera(&iai::write_calib_camera(&cam), "calib_ir.yaml", size).unwrap(),
            cam
        );
    }
    if let Ok(pose) = iai::parse_calib_pose(s) {
        any = true;
        assert_eq!(
            iai::parse_calib_pose(&iai::write_calib_pose(&pose)).unwrap(),
            pose
        );
    }
    if let Ok(shift) = iai::parse_calib_depth(s) {
        any = true;
        assert_eq!(
            iai::parse_calib_depth(&iai::write_calib_depth(shift)).unwrap(),
            shift
        );
    }
    any
}

fn ros_body(s: &str) -> bool {
    let Ok(cam) = ros::parse_camera_info(s) else {
        return false;
    };
    assert_eq!(
        ros::parse_camera_info(&ros::write_camera_info(&cam, "x")).unwrap(),
        cam,
        "input:\n{s}"
    );
    true
}

fn azure_body(s: &str) -> bool {
    let Ok(rig) = azure::parse_azure_kinect(s, (1280, 720), (640, 576)) else {
        // the raw file may still hold other modes: they must answer, never panic
        if let Ok(raw) = azure::parse_azure_kinect_raw(s) {
            let _ = raw.depth.mode((320, 288));
            let _ = raw.color.mode((4096, 3072));
        }
        return false;
    };
    rig.validate().unwrap();
    assert_eq!(
        sunlit::parse_rgbd_toml(&sunlit::write_rgbd_toml(&rig)).unwrap(),
        rig
    );
    true
}

fn toml_body(s: &str) -> bool {
    let mut any = false;
    if let Ok(c) = sunlit::parse_rgbd_toml(s) {
        any = true;
        assert_eq!(
            sunlit::parse_rgbd_toml(&sunlit::write_rgbd_toml(&c)).unwrap(),
            c,
            "input:\n{s}"
        );
    }
    if let Ok(c) = sunlit::parse_camera_toml(s) {
        any = true;
        assert_eq!(
            sunlit::parse_camera_toml(&sunlit::write_camera_toml(&c)).unwrap(),
            c,
            "input:\n{s}"
        );
    }
    any
}

/// Inputs libFuzzer found (`tests/fuzz_regressions/<target>-<what>`), replayed through every parser body.
#[test]
fn fuzz_regressions() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fuzz_regressions");
    let mut n = 0;
    for entry in fs::read_dir(dir).unwrap() {
        let bytes = fs::read(entry.unwrap().path()).unwrap();
        let s = String::from_utf8_lossy(&bytes);
        yaml_body(&s);
        iai_body(&s);
        xml_body(&s);
        ros_body(&s);
        azure_body(&s);
        toml_body(&s);
        n += 1;
    }
    assert!(n >= 1);
}

#[test]
fn fuzz_opencv_yaml_and_xml() {
    let mut seeds = vec![
        iai::write_calib_camera(&rig().color),
        iai::write_calib_pose_full(&rig()),
    ];
    seeds.extend(shared_files(&[
        "data/kinect2-calib/001530565347/calib_color.yaml",
        "data/opencv-samples/intrinsics.yml",
        "data/opencv-samples/left_intrinsics.yml",
    ]));
    fuzz("opencv yaml", &seeds, yaml_body);
    let mut xml = vec!["<?xml version=\"1.0\"?>\n<opencv_storage>\n<K type_id=\"opencv-matrix\"><rows>1</rows><cols>2</cols><dt>d</dt><data>1. 2.</data></K>\n<l><_>1</_><_><a>\"x y\"</a></_></l><w>64 128</w></opencv_storage>\n".to_string()];
    xml.extend(shared_files(&["data/opencv-samples/stereo_calib.xml"]));
    fuzz("opencv xml", &xml, xml_body);
}

#[test]
fn fuzz_iai_kinect2() {
    let r = rig();
    let mut seeds = vec![
        iai::write_calib_camera(&r.depth),
        iai::write_calib_pose_full(&r),
        iai::write_calib_depth(-23.75),
    ];
    let dir = "data/kinect2-calib/004429261047";
    seeds.extend(shared_files(&[
        &format!("{dir}/calib_ir.yaml"),
        &format!("{dir}/calib_pose.yaml"),
        &format!("{dir}/calib_depth.yaml"),
    ]));
    let (color, ir, pose, depth) = (
        iai::write_calib_camera(&r.color),
        iai::write_calib_camera(&r.depth),
        iai::write_calib_pose(&r.color_from_depth),
        iai::write_calib_depth(r.depth_shift_mm),
    );
    fuzz("iai_kinect2", &seeds, |s| {
        // a whole rig with one file replaced by the mutant: what parses is a valid calibration
        for rig in [
            iai::parse_kinect2(&color, s, &pose, Some(&depth)),
            iai::parse_kinect2(s, &ir, s, None),
        ]
        .into_iter()
        .flatten()
        {
            rig.validate().unwrap();
        }
        iai_body(s)
    });
}

#[test]
fn fuzz_ros_camera_info() {
    let r = rig();
    let seeds = vec![
        ros::write_camera_info(&r.color, "rgb"),
        ros::write_camera_info(&r.depth, "a \"quoted\" name"),
    ];
    fuzz("ros camera_info", &seeds, ros_body);
}

#[test]
fn fuzz_azure_kinect_json() {
    let seeds = shared_files(&["data/azure-kinect/calibration.json"]);
    if seeds.is_empty() {
        return;
    }
    // Each successful parse fits the rational lens model (~1.5 ms): fewer iterations.
    fuzz_n("azure kinect json", &seeds, iters() / 6, azure_body);
}

#[test]
fn fuzz_sunlit_toml() {
    let r = rig();
    let seeds = vec![
        sunlit::write_rgbd_toml(&r),
        sunlit::write_camera_toml(&r.color),
    ];
    fuzz("sunlit toml", &seeds, toml_body);
}

/// The seeds of the cargo-fuzz targets that ../shared does not provide.
#[test]
fn fuzz_seeds_are_current() {
    let r = rig();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    sunlit_testdata::check_fuzz_seeds(
        &dir,
        &[
            ("sunlit_toml", "rig.toml", sunlit::write_rgbd_toml(&r).into_bytes()),
            ("sunlit_toml", "camera.toml", sunlit::write_camera_toml(&r.color).into_bytes()),
            ("ros_camera_info", "color.yaml", ros::write_camera_info(&r.color, "rgb").into_bytes()),
            ("ros_camera_info", "depth.yaml", ros::write_camera_info(&r.depth, "ir").into_bytes()),
            ("iai_kinect2", "calib_pose.yaml", iai::write_calib_pose_full(&r).into_bytes()),
            ("iai_kinect2", "calib_depth.yaml", iai::write_calib_depth(r.depth_shift_mm).into_bytes()),
            ("opencv_xml", "small.xml", b"<?xml version=\"1.0\"?>\n<opencv_storage>\n<K type_id=\"opencv-matrix\"><rows>1</rows><cols>2</cols><dt>d</dt><data>1. 2.</data></K>\n<l><_>1</_><_><a>\"x y\"</a></_></l><w>64 128</w></opencv_storage>\n".to_vec()),
        ],
    );
}
