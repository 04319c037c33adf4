//! Parity with OpenCV: our Bhattacharyya distance equals `cv2.compareHist(..., HISTCMP_BHATTACHARYYA)` on the same
//! normalised histograms (OpenCV computes in f32, hence the 1e-5 tolerance).

mod common;

use common::Rng;
use std::io::Write;
use std::process::{Command, Stdio};
use sunlit_people::ColorHistogram;

#[test]
fn bhattacharyya_matches_opencv_compare_hist() {
    let Some(py) = sunlit_testdata::peer_python(&["cv2", "numpy"]) else {
        return;
    };
    let mut rng = Rng::new(99);
    let mut hist = |n: usize, base: [f64; 3]| {
        let px: Vec<[u8; 3]> = (0..n)
            .map(|_| base.map(|c| (c + 60.0 * rng.normal()).clamp(0.0, 255.0) as u8))
            .collect();
        ColorHistogram::from_pixels(&px).unwrap()
    };
    let mut pairs = Vec::new();
    for i in 0..40 {
        let a = hist(50 + i * 10, [200.0, 40.0, 40.0]);
        let b = hist(80, [40.0 + i as f64 * 5.0, 100.0, 200.0 - i as f64 * 4.0]);
        pairs.push((a, b));
    }
    pairs.push((pairs[0].0, pairs[0].0));
    let json: Vec<[Vec<f64>; 2]> = pairs
        .iter()
        .map(|(a, b)| [a.bins().to_vec(), b.bins().to_vec()])
        .collect();
    let script =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/compare_hist.py");
    let mut child = Command::new(py)
        .arg(script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(serde_json::to_string(&json).unwrap().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let theirs: Vec<f64> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(theirs.len(), pairs.len());
    let mut spread = 0.0f64;
    for ((a, b), t) in pairs.iter().zip(&theirs) {
        let ours = a.bhattacharyya(b);
        assert!((ours - t).abs() < 1e-5, "ours {ours}, OpenCV {t}");
        spread = spread.max(ours);
    }
    // The pairs span similar to very different, so the check is not vacuous.
    assert!(
        spread > 0.5 && theirs.last().copied().unwrap_or(1.0).abs() < 1e-5,
        "{theirs:?}"
    );
}
