#![no_main]
//! iai_kinect2 camera / pose / depth files: never panic; parsed values round-trip through the writers.
use libfuzzer_sys::fuzz_target;
use sunlit_camera::formats::iai;

fuzz_target!(|data: &[u8]| {
    let Ok(s) = std::str::from_utf8(data) else { return };
    if let Ok(cam) = iai::parse_calib_camera(s, "calib_ir.yaml", iai::KINECT2_IR_SIZE) {
        let back = iai::parse_calib_camera(&iai::write_calib_camera(&cam), "calib_ir.yaml", iai::KINECT2_IR_SIZE);
        assert_eq!(back.expect("written camera must parse"), cam);
    }
    if let Ok(pose) = iai::parse_calib_pose(s) {
        assert_eq!(iai::parse_calib_pose(&iai::write_calib_pose(&pose)).expect("written pose must parse"), pose);
    }
    if let Ok(shift) = iai::parse_calib_depth(s) {
        assert_eq!(iai::parse_calib_depth(&iai::write_calib_depth(shift)).expect("written shift must parse"), shift);
    }
});
