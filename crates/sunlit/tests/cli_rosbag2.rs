//! `sunlit convert IN OUT --rosbag2`: a rosbag2 bag folder (`OUT/OUT_0.mcap` + `metadata.yaml`) whose MCAP file
//! `sunlit run` reads like any bag; an existing folder is refused and left as it was. (The folder's compatibility
//! with rosbag2's readers is checked in `sunlit-io/tests/mcap_ros2_peer.rs`.)

mod common;

use common::{generate, sunlit};
use std::path::Path;
use sunlit_testdata::TempDir;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn convert_writes_a_rosbag2_folder() {
    let tmp = TempDir::new("cli-rosbag2");
    // 7 fps: 91 ToF frames of the 13 s demo
    let rec = generate(tmp.path(), "7");
    let bag = tmp.path().join("walk");
    let o = sunlit(&["convert", s(&rec), s(&bag), "--rosbag2", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut names: Vec<String> = std::fs::read_dir(&bag)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["metadata.yaml", "walk_0.mcap"]);
    let meta = std::fs::read_to_string(bag.join("metadata.yaml")).unwrap();
    // 91 depth + 91 IR + 46 colour images, a CameraInfo with each ToF pair and colour image, one transform
    assert!(meta.contains("message_count: 366"), "{meta}");
    assert!(meta.contains("name: /kinect2/sd/image_depth"), "{meta}");
    assert!(meta.contains("storage_identifier: mcap"), "{meta}");

    let out = tmp.path().join("run");
    let o = sunlit(&[
        "run",
        s(&bag.join("walk_0.mcap")),
        "--out",
        s(&out),
        "--quiet",
        "--draw-every",
        "0",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["frames_processed"], 91, "{summary}");

    let o = sunlit(&["convert", s(&rec), s(&bag), "--rosbag2", "--quiet"]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("walk") && e.contains("exists"), "{e}");
    assert_eq!(
        std::fs::read_to_string(bag.join("metadata.yaml")).unwrap(),
        meta
    );
}
