//! `sunlit train` / `sunlit evaluate-model` end to end on generated images (self-contained: no shared data),
//! and their bad-input errors.

use std::path::PathBuf;
use std::process::Command;
use sunlit_core::{Image, Rgb8};

fn sunlit(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sunlit"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

struct Dir(PathBuf);
impl Dir {
    fn new(tag: &str) -> Self {
        let p = std::env::temp_dir().join(format!("sunlit-cli-train-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }
    fn sub(&self, name: &str) -> PathBuf {
        let p = self.0.join(name);
        std::fs::create_dir_all(&p).unwrap();
        p
    }
}
impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Cheap deterministic noise.
fn noise(seed: u64, x: usize, y: usize) -> u8 {
    let mut h = seed
        ^ (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    h = (h ^ (h >> 29)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    (h >> 56) as u8
}

/// A 96x160 "person" crop: a bright upright figure (head + body) centred on a noisy background.
fn person(seed: u64, mirrored_pair: bool) -> (Image<Rgb8>, Image<Rgb8>) {
    let img = Image::<Rgb8>::from_vec(
        96,
        160,
        (0..160)
            .flat_map(|y| (0..96).map(move |x| (x, y)))
            .flat_map(|(x, y)| {
                let dx = x as f64 - 48.0 - (seed % 5) as f64;
                let head = dx * dx + (y as f64 - 40.0).powi(2) < 100.0;
                let body = dx.abs() < 14.0 && (52..130).contains(&y);
                let legs = (dx + 7.0).abs() < 4.0 && (130..144).contains(&y)
                    || (dx - 7.0).abs() < 4.0 && (130..144).contains(&y);
                let v = if head || body || legs {
                    220
                } else {
                    noise(seed, x, y) / 3
                };
                [v, v, v]
            })
            .collect(),
    )
    .unwrap();
    let m = if mirrored_pair {
        let w = 96;
        let mut d = Vec::new();
        for row in img.rows() {
            for x in (0..w).rev() {
                d.extend_from_slice(&row[x * 3..x * 3 + 3]);
            }
        }
        Image::from_vec(96, 160, d).unwrap()
    } else {
        img.clone()
    };
    (img, m)
}

fn background(seed: u64) -> Image<Rgb8> {
    Image::<Rgb8>::from_vec(
        320,
        256,
        (0..256)
            .flat_map(|y| (0..320).map(move |x| (x, y)))
            .flat_map(|(x, y)| {
                let v =
                    noise(seed, x / 4, y / 4) / 2 + if (x / 32 + y / 48) % 2 == 0 { 60 } else { 0 };
                [v, v / 2, v]
            })
            .collect(),
    )
    .unwrap()
}

fn write_set(dir: &Dir) -> (PathBuf, PathBuf) {
    let pos = dir.sub("pos");
    let neg = dir.sub("neg");
    for g in 0..24u64 {
        let (a, b) = person(g, true);
        sunlit_io::image_io::write_png(&pos.join(format!("crop{g:04}a.png")), &a).unwrap();
        sunlit_io::image_io::write_png(&pos.join(format!("crop{g:04}b.png")), &b).unwrap();
    }
    for g in 0..6u64 {
        sunlit_io::image_io::write_png(&neg.join(format!("bg_{g:03}.png")), &background(100 + g))
            .unwrap();
    }
    // An unreadable file and images smaller than the window: counted skips, not failures.
    std::fs::write(pos.join("crop9999a.png"), b"not a png").unwrap();
    sunlit_io::image_io::write_png(
        &pos.join("crop9998a.png"),
        &Image::<Rgb8>::filled(40, 80, 9),
    )
    .unwrap();
    sunlit_io::image_io::write_png(&neg.join("bg_999.png"), &Image::<Rgb8>::filled(50, 50, 9))
        .unwrap();
    (pos, neg)
}

#[test]
fn bad_folders_are_clear_errors() {
    let dir = Dir::new("bad");
    let empty = dir.sub("empty");
    let out = dir.0.join("m.json");
    let (ok, _, err) = sunlit(&[
        "train",
        "--pos",
        empty.to_str().unwrap(),
        "--neg",
        empty.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(!ok);
    assert!(
        err.contains("no PNG or JPEG files in") && err.contains("empty"),
        "{err}"
    );
    let missing = dir.0.join("nope");
    let (ok, _, err) = sunlit(&[
        "train",
        "--pos",
        missing.to_str().unwrap(),
        "--neg",
        empty.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        !ok && err.contains("cannot read folder") && err.contains("nope"),
        "{err}"
    );
    let (ok, _, err) = sunlit(&[
        "train", "--pos", "x", "--neg", "y", "--out", "z", "--window", "60x128",
    ]);
    assert!(!ok && err.contains("multiples of 8"), "{err}");
    let (ok, _, err) = sunlit(&[
        "evaluate-model",
        "--pos",
        empty.to_str().unwrap(),
        "--neg",
        empty.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("no PNG or JPEG files"), "{err}");
    assert!(!out.exists());
}

#[test]
fn a_bad_output_fails_before_training() {
    let dir = Dir::new("bad-out");
    let (pos, neg) = write_set(&dir);
    for (out, want) in [
        (dir.sub("a-folder"), "is a folder"),
        (dir.0.clone(), "holds the input"),
        (dir.0.join("no-such-dir").join("m.json"), "m.json"),
        (pos.join("m.json"), "inside the input"),
    ] {
        let (ok, stdout, err) = sunlit(&[
            "train",
            "--pos",
            pos.to_str().unwrap(),
            "--neg",
            neg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(!ok && err.contains(want), "{}: {err}", out.display());
        assert!(!stdout.contains("trained"), "{stdout}");
    }
    // nothing was left beside the outputs
    let stray: Vec<_> = std::fs::read_dir(&dir.0)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
}

#[test]
fn evaluate_model_without_one_decodable_crop_is_an_error_naming_one() {
    let dir = Dir::new("no-crops");
    let (_, neg) = write_set(&dir);
    let pos = dir.sub("broken");
    for k in 0..10 {
        std::fs::write(pos.join(format!("crop{k:04}a.png")), b"not a png").unwrap();
    }
    let (ok, stdout, err) = sunlit(&[
        "evaluate-model",
        "--pos",
        pos.to_str().unwrap(),
        "--neg",
        neg.to_str().unwrap(),
        "--model",
        "opencv-default",
        "--people-per-image",
        "0",
        "--quiet",
    ]);
    assert!(!ok, "{stdout}");
    assert!(
        err.contains("broken") && err.contains("positive crops") && err.contains("crop0"),
        "{err}"
    );
}

#[test]
fn training_is_deterministic_counts_skips_and_evaluates() {
    let dir = Dir::new("run");
    let (pos, neg) = write_set(&dir);
    let run = |name: &str| {
        let out = dir.0.join(format!("{name}.json"));
        let yml = dir.0.join(format!("{name}.yml"));
        let (ok, stdout, err) = sunlit(&[
            "train",
            "--pos",
            pos.to_str().unwrap(),
            "--neg",
            neg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--rounds",
            "1",
            "--seed",
            "3",
            "--validation",
            "0.25",
            "--scale-step",
            "1.3",
            "--opencv-yaml",
            yml.to_str().unwrap(),
            "--name",
            "synthetic",
            "--quiet",
        ]);
        assert!(ok, "{err}");
        assert!(std::fs::read_to_string(&yml)
            .unwrap()
            .starts_with("%YAML:1.0"));
        (std::fs::read(&out).unwrap(), stdout, out)
    };
    let (a, stdout, model) = run("a");
    let (b, _, _) = run("b");
    assert_eq!(a, b, "same seed, same model bytes");
    assert!(stdout.contains("skipped"), "{stdout}");
    let m: serde_json::Value = serde_json::from_slice(&a).unwrap();
    let t = &m["training"];
    let skipped: Vec<String> = t["train"]["skipped"]
        .as_array()
        .unwrap()
        .iter()
        .chain(t["validation_data"]["skipped"].as_array().unwrap())
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    assert_eq!(skipped.len(), 3, "{skipped:?}");
    assert!(
        skipped.iter().any(|s| s.contains("crop9999a.png")),
        "{skipped:?}"
    );
    assert!(
        skipped
            .iter()
            .any(|s| s.contains("crop9998a.png") && s.contains("smaller than")),
        "{skipped:?}"
    );
    assert_eq!(m["weights"].as_array().unwrap().len(), 3780);
    // Mirrored pairs were recognised: one window per crop.
    assert_eq!(t["train"]["positive_windows"], t["train"]["positive_crops"]);
    // The synthetic people are easy: the trained model separates the held-out windows.
    let miss = t["validation"]["miss_rate_at_1e_3_fppw"].as_f64().unwrap();
    assert!(miss < 0.2, "miss rate {miss}");

    let (ok, stdout, err) = sunlit(&[
        "evaluate-model",
        "--pos",
        pos.to_str().unwrap(),
        "--neg",
        neg.to_str().unwrap(),
        "--model",
        "opencv-default",
        "--model",
        model.to_str().unwrap(),
        "--scale-step",
        "1.3",
        "--people-per-image",
        "1",
        "--quiet",
    ]);
    assert!(ok, "{err}");
    assert!(
        stdout.contains("opencv-default")
            && stdout.contains("a.json")
            && stdout.contains("miss@1e-4"),
        "{stdout}"
    );
}
