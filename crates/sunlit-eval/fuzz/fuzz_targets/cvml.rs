#![no_main]
//! Fuzz `sunlit_eval::annotations::parse_cvml`: any input must give Ok or an error, never a panic.
//! Seed corpus: `../tests/data/`. The same body runs on stable in `tests/parsers.rs` (mutated samples).

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(s) = std::str::from_utf8(data) {
        let _ = sunlit_eval::annotations::parse_cvml(s);
    }
});
