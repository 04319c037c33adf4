//! `sunlit eval --simulate` end to end on a tiny self-contained set (no ../shared): the per-condition table,
//! the confusion matrix and the report files.

#[allow(dead_code)] // this test uses `sunlit` only
mod common;

use common::sunlit;
use sunlit_testdata::TempDir;

#[test]
fn simulated_conditions_give_a_table_a_confusion_matrix_and_files() {
    let tmp = TempDir::new("cli-eval-light");
    let mut gt = String::new();
    for k in 0..2usize {
        let data: Vec<u8> = (0..320 * 240 * 3)
            .map(|i| (((i / 3) % 320 * 7 + (i / 960) * (3 + k) + i % 3 * 50) % 200 + 30) as u8)
            .collect();
        let img = sunlit_core::Image::<sunlit_core::Rgb8>::from_vec(320, 240, data).unwrap();
        let name = format!("img_{k}.png");
        sunlit_io::image_io::write_png(&tmp.path().join(&name), &img).unwrap();
        gt.push_str(&format!(
            "{{\"image\":\"{name}\",\"boxes\":[{{\"box\":[100,50,64,128]}}]}}\n"
        ));
    }
    let gt_path = tmp.path().join("gt.jsonl");
    std::fs::write(&gt_path, gt).unwrap();
    let out = tmp.path().join("report");
    let o = sunlit(&[
        "eval",
        "--gt",
        gt_path.to_str().unwrap(),
        "--simulate",
        "clean,dark,overexposed",
        "--ir",
        "--match",
        "window",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for want in [
        "off / auto / ir / both",
        "overexposed",
        "accuracy",
        "expected \\ got",
    ] {
        assert!(stdout.contains(want), "{want} missing:\n{stdout}");
    }
    for f in [
        "report.md",
        "lighting.csv",
        "conditions.txt",
        "sample_dark.png",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let csv = std::fs::read_to_string(out.join("lighting.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 3);
    // An unknown condition is an error naming it.
    let bad = sunlit(&[
        "eval",
        "--gt",
        gt_path.to_str().unwrap(),
        "--simulate",
        "fog",
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("fog"));
    // Model B, and the images as they are.
    let o = sunlit(&[
        "eval",
        "--gt",
        gt_path.to_str().unwrap(),
        "--simulate",
        "raw,dark",
        "--sim-model",
        "b",
        "--match",
        "window",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("degradation model b"), "{stdout}");
    assert!(stdout.lines().any(|l| l.starts_with("raw ")), "{stdout}");
    let csv = std::fs::read_to_string(out.join("lighting.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 2);
    let bad = sunlit(&[
        "eval",
        "--gt",
        gt_path.to_str().unwrap(),
        "--simulate",
        "dark",
        "--sim-model",
        "c",
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("`c`"));
}
