#![no_main]
//! OpenCV FileStorage XML: never panics.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(s) = std::str::from_utf8(data) else { return };
    let _ = sunlit_camera::formats::opencv::parse_xml(s);
});
