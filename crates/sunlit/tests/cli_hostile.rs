//! The hostile-input reproductions of issue 19 through the binary: each ends quickly with a clear error (or the
//! right result) instead of hanging, aborting or taking gigabytes.

mod common;

use common::sunlit;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use sunlit_testdata::TempDir;

/// Runs `sunlit ARGS` and kills it if it has not finished in `limit` (a hang fails the test, not CI).
fn bounded(args: &[&str], limit: Duration) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_sunlit"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("sunlit {args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn err(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[cfg(unix)]
#[test]
fn fifos_and_devices_are_refused_at_once() {
    let dir = TempDir::new("hostile-fifo");
    let fifo = dir.path().join("img.png");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let zero = dir.path().join("zero.yml");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let f = fifo.to_str().unwrap();
    let z = zero.to_str().unwrap();
    for args in [
        vec!["detect", f],
        vec!["detect", "/dev/zero"],
        vec!["detect", "--model", z, f],
        vec!["eval", "--gt", z, "--pred", z],
    ] {
        let o = bounded(&args, Duration::from_secs(30));
        assert!(!o.status.success(), "{args:?}");
        let e = err(&o);
        assert!(e.contains("FIFO") || e.contains("device"), "{args:?}: {e}");
    }
}

/// A 13000x13000 PNG is 493 KB of zeros; decoded it is 169 M pixels (4 GB as floats in the detector).
#[test]
fn a_huge_image_is_refused_from_its_header_and_the_limit_is_a_flag() {
    let dir = TempDir::new("hostile-huge");
    let p = dir.path().join("big.png");
    // the header of a 13000x13000 8-bit grey PNG: enough for the check, no pixel data needed
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let chunk = |out: &mut Vec<u8>, kind: &[u8], data: &[u8]| {
        out.extend((data.len() as u32).to_be_bytes());
        let mut c = kind.to_vec();
        c.extend_from_slice(data);
        out.extend_from_slice(&c);
        out.extend(crc32(&c).to_be_bytes());
    };
    let mut ihdr = Vec::new();
    ihdr.extend(13000u32.to_be_bytes());
    ihdr.extend(13000u32.to_be_bytes());
    ihdr.extend([8, 0, 0, 0, 0]);
    chunk(&mut png, b"IHDR", &ihdr);
    chunk(
        &mut png,
        b"IDAT",
        &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01],
    );
    chunk(&mut png, b"IEND", &[]);
    std::fs::write(&p, png).unwrap();
    let o = bounded(&["detect", p.to_str().unwrap()], Duration::from_secs(30));
    assert!(!o.status.success());
    let e = err(&o);
    assert!(e.contains("big.png") && e.contains("--max-pixels"), "{e}");
    // the flag is read (and a bad value names itself)
    let o = sunlit(&["detect", "--max-pixels", "lots", p.to_str().unwrap()]);
    assert!(
        !o.status.success() && err(&o).contains("--max-pixels"),
        "{}",
        err(&o)
    );
}

fn crc32(b: &[u8]) -> u32 {
    let mut c = !0u32;
    for &x in b {
        c ^= x as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// One frame of 20,000 ground-truth and 20,000 predicted boxes (MOT text, 1.4 MB): once an 8 GB allocation and a
/// SIGABRT; scored now (a generous bound of 120 s guards against a hang on a loaded machine).
#[test]
fn a_crowd_frame_of_20000_boxes_is_scored() {
    let dir = TempDir::new("hostile-crowd");
    let (mut gt, mut pred) = (String::new(), String::new());
    let mut s = 12345u64;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for k in 0..20_000 {
        let (x, y) = (rnd() * 1880.0, rnd() * 980.0);
        gt.push_str(&format!("1,{k},{x:.1},{y:.1},40,100,1,1,1\n"));
        pred.push_str(&format!(
            "1,{},{:.1},{:.1},40,100,0.9\n",
            k + 100_000,
            x + 1.0,
            y - 1.0
        ));
    }
    let g = dir.path().join("gt.txt");
    let p = dir.path().join("pred.txt");
    std::fs::write(&g, gt).unwrap();
    std::fs::write(&p, pred).unwrap();
    let o = bounded(
        &[
            "eval",
            "--gt",
            g.to_str().unwrap(),
            "--pred",
            p.to_str().unwrap(),
        ],
        Duration::from_secs(120),
    );
    assert!(o.status.success(), "{}", err(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    // greedy matching by score may let a copy take a neighbour (a few); the optimal assignment finds them all
    let tp: usize = out
        .split("TP ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap();
    assert!(tp >= 19_900, "{out}");
    assert!(
        out.contains("MOTA 1.000") && out.contains("IDsw 0"),
        "{out}"
    );
}

/// 200,000 sibling elements in an OpenCV XML model (1.6 MB): parsed in linear time, refused as a model (no
/// winSize) at once; with a low --max-elements the count is the error.
#[test]
fn a_model_of_200000_elements_is_read_in_linear_time() {
    let dir = TempDir::new("hostile-xml");
    let mut t = String::from("<?xml version=\"1.0\"?>\n<opencv_storage>\n<h>\n");
    for k in 0..200_000 {
        t.push_str(&format!("<e{}>1</e{}>\n", k % 10, k % 10));
    }
    t.push_str("</h>\n</opencv_storage>\n");
    let m = dir.path().join("m.xml");
    std::fs::write(&m, t).unwrap();
    let img = dir.path().join("i.png");
    image::GrayImage::from_pixel(64, 128, image::Luma([9]))
        .save(&img)
        .unwrap();
    let args = [
        "detect",
        "--model",
        m.to_str().unwrap(),
        img.to_str().unwrap(),
    ];
    let o = bounded(&args, Duration::from_secs(60));
    assert!(!o.status.success());
    assert!(err(&o).contains("winSize"), "{}", err(&o));
    let mut low = vec!["--max-elements", "1000"];
    low.extend(args);
    let o = bounded(&low, Duration::from_secs(60));
    assert!(err(&o).contains("1001 elements"), "{}", err(&o));
}

#[test]
fn an_empty_prediction_file_warns_naming_it() {
    let dir = TempDir::new("hostile-empty");
    let g = dir.path().join("gt.txt");
    std::fs::write(&g, "1,1,0,0,40,100,1,1,1\n").unwrap();
    let p = dir.path().join("empty.txt");
    std::fs::write(&p, "").unwrap();
    let o = sunlit(&[
        "eval",
        "--gt",
        g.to_str().unwrap(),
        "--pred",
        p.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", err(&o));
    assert!(err(&o).contains("empty.txt: no predictions"), "{}", err(&o));
    // and an empty ground truth is the ground truth's error
    let o = sunlit(&[
        "eval",
        "--gt",
        p.to_str().unwrap(),
        "--pred",
        g.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = err(&o);
    assert!(
        e.contains("empty.txt") && e.contains("no ground-truth frames"),
        "{e}"
    );
    let _ = Path::new("");
}
