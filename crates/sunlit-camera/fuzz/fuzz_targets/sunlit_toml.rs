#![no_main]
//! Sunlit TOML (rig and single camera): never panics; parsed values round-trip exactly.
use libfuzzer_sys::fuzz_target;
use sunlit_camera::formats::sunlit;

fuzz_target!(|data: &[u8]| {
    let Ok(s) = std::str::from_utf8(data) else { return };
    if let Ok(c) = sunlit::parse_rgbd_toml(s) {
        assert_eq!(sunlit::parse_rgbd_toml(&sunlit::write_rgbd_toml(&c)).expect("written rig must parse"), c);
    }
    if let Ok(c) = sunlit::parse_camera_toml(s) {
        assert_eq!(sunlit::parse_camera_toml(&sunlit::write_camera_toml(&c)).expect("written camera must parse"), c);
    }
});
