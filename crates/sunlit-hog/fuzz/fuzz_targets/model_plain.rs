#![no_main]
// Any bytes: the plain-vector model parser must return Ok or a structured error, never panic.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = sunlit_hog::Model::from_plain(text, (64, 128));
        let _ = sunlit_hog::Model::from_plain(text, (48, 96));
    }
});
