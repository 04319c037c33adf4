#![no_main]
//! OpenCV FileStorage YAML: never panics; whatever parses survives write → parse.
use libfuzzer_sys::fuzz_target;
use sunlit_camera::formats::opencv::{parse_yaml, write_yaml};

fuzz_target!(|data: &[u8]| {
    let Ok(s) = std::str::from_utf8(data) else { return };
    if let Ok(node) = parse_yaml(s) {
        let text = write_yaml(&node);
        let back = parse_yaml(&text).expect("written YAML must parse");
        assert_eq!(write_yaml(&back), text);
    }
});
