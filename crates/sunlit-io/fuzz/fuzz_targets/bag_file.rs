#![no_main]
//! MCAP and ROS 1 bag readers: any bytes index without a panic, and every indexed message can be loaded.
use libfuzzer_sys::fuzz_target;
use sunlit_io::bag::{Bag, BagSource, BagTopics};
use sunlit_io::recording::Stream;

fuzz_target!(|data: &[u8]| {
    let Ok(bag) = Bag::from_bytes(std::path::Path::new("fuzz.bag"), data.to_vec()) else { return };
    for i in 0..bag.messages.len() {
        let _ = bag.with_message(i, |b| b.len());
    }
    if let Ok(src) = BagSource::from_bag(bag, &BagTopics::default()) {
        for s in Stream::ALL {
            if let Some(st) = src.stream(s) {
                for &i in &st.messages {
                    let _ = src.load(s, i);
                }
            }
        }
        let _ = src.calibration(Default::default());
    }
});
