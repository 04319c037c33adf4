#![no_main]
//! CDR and ROS 1 message decoders and image conversions: never panic; decoded messages re-encode to themselves.
use libfuzzer_sys::fuzz_target;
use sunlit_io::ros::*;

fuzz_target!(|data: &[u8]| {
    for wire in [Wire::Cdr, Wire::Ros1] {
        if let Ok(m) = ImageMsg::decode(data, wire) {
            let _ = depth_from_image(&m);
            let _ = ir_from_image(&m);
            let _ = color_from_image(&m);
            assert_eq!(ImageMsg::decode(&m.encode(wire), wire).expect("re-encoded image"), m);
        }
        if let Ok(m) = CompressedImageMsg::decode(data, wire) {
            let _ = color_from_compressed(&m);
            let _ = depth_from_compressed(&m);
        }
        if let Ok(m) = CameraInfoMsg::decode(data, wire) {
            let _ = camera_info_from_msg(&m);
        }
        let _ = TfMessage::decode(data, wire);
    }
});
