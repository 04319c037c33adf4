#![no_main]
//! ROS CameraInfo YAML: never panics; parsed cameras round-trip.
use libfuzzer_sys::fuzz_target;
use sunlit_camera::formats::ros::{parse_camera_info, write_camera_info};

fuzz_target!(|data: &[u8]| {
    let Ok(s) = std::str::from_utf8(data) else { return };
    if let Ok(cam) = parse_camera_info(s) {
        assert_eq!(parse_camera_info(&write_camera_info(&cam, "fuzz")).expect("written CameraInfo must parse"), cam);
    }
});
