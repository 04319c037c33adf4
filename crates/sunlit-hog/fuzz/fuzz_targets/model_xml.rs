#![no_main]
// Any bytes: the OpenCV xml model parser must return Ok or a structured error, never panic.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(m) = sunlit_hog::Model::from_opencv_xml(text) {
            // Whatever parses must write and parse back.
            let _ = sunlit_hog::Model::from_opencv_xml(&m.to_opencv_xml()).expect("round trip");
        }
    }
});
