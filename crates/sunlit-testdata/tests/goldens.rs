//! The OpenCV goldens in ../shared/data/opencv-reference are reproduced by the project's own generators
//! (`scripts/goldens/`, run by `scripts/regenerate-goldens.sh --check`): a golden whose origin cannot be redone
//! cannot be trusted to mean what the tests say it means.

#[test]
fn opencv_goldens_are_reproduced_by_the_generators() {
    let Some(_) = sunlit_testdata::shared("data/opencv-reference/hog_detect_reference.json") else {
        return;
    };
    let Some(py) = sunlit_testdata::peer_python(&["cv2", "numpy"]) else {
        return;
    };
    let script = sunlit_testdata::workspace_root().join("scripts/regenerate-goldens.sh");
    let out = std::process::Command::new("bash")
        .arg(&script)
        .arg("--check")
        .env("PYTHON", &py)
        .env("SUNLIT_SHARED", sunlit_testdata::shared_root())
        .output()
        .expect("run scripts/regenerate-goldens.sh");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("goldens: reproduced"), "{text}");
}
