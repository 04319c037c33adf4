#![no_main]
//! Azure Kinect calibration.json: never panics, at every known mode.
use libfuzzer_sys::fuzz_target;
use sunlit_camera::formats::azure::{parse_azure_kinect, parse_azure_kinect_raw};

fuzz_target!(|data: &[u8]| {
    let Ok(s) = std::str::from_utf8(data) else { return };
    let _ = parse_azure_kinect(s, (1280, 720), (640, 576));
    if let Ok(raw) = parse_azure_kinect_raw(s) {
        let _ = raw.depth.mode((1024, 1024));
        let _ = raw.color.mode((3840, 2160));
    }
});
