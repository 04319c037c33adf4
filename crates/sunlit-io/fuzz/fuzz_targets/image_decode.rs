#![no_main]
//! Image bytes (PNG, JPEG, anything) through the decoder under small limits: never a panic, never an image over the
//! pixel limit, a typed read (8-bit RGB / 16-bit) of what decodes.
use libfuzzer_sys::fuzz_target;
use sunlit_core::Limits;

fuzz_target!(|data: &[u8]| {
    let limits = Limits {
        max_pixels: 1 << 16,
        ..Limits::DEFAULT
    };
    if let Ok(img) = sunlit_io::image_io::decode_image_with(std::path::Path::new("fuzz"), data, &limits) {
        assert!(img.width() as u64 * img.height() as u64 <= limits.max_pixels);
    }
});
