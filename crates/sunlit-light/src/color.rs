//! sRGB transfer curves and luma: simulation works on linear light, analysis on 8-bit luma.

use std::sync::OnceLock;

/// sRGB code value → linear light (0..1), all 256 codes.
pub fn srgb_to_linear_lut() -> &'static [f32; 256] {
    static LUT: OnceLock<[f32; 256]> = OnceLock::new();
    LUT.get_or_init(|| {
        let mut t = [0f32; 256];
        for (i, v) in t.iter_mut().enumerate() {
            let c = i as f64 / 255.0;
            *v = if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            } as f32;
        }
        t
    })
}

const ENC_BITS: usize = 16;

/// Linear light (clamped to 0..1) → sRGB 8-bit code, by a 65536-entry table (finer than any 8-bit step).
pub fn linear_to_srgb8(v: f32) -> u8 {
    static LUT: OnceLock<Vec<u8>> = OnceLock::new();
    let lut = LUT.get_or_init(|| {
        (0..1usize << ENC_BITS)
            .map(|i| {
                let l = (i as f64 + 0.5) / (1usize << ENC_BITS) as f64;
                let c = if l <= 0.003_130_8 {
                    12.92 * l
                } else {
                    1.055 * l.powf(1.0 / 2.4) - 0.055
                };
                (c * 255.0).round().clamp(0.0, 255.0) as u8
            })
            .collect()
    });
    // The darkest codes matter in the dark: below the table's first bin use the exact linear segment.
    if v.is_nan() || v < 1.0 / (1usize << ENC_BITS) as f32 {
        return if v.is_nan() {
            0
        } else {
            (v.max(0.0) * 12.92 * 255.0).round() as u8
        };
    }
    let i = ((v.min(1.0) * (1usize << ENC_BITS) as f32) as usize).min((1usize << ENC_BITS) - 1);
    lut[i]
}

/// BT.601 luma of an RGB pixel, rounded (as `Image::<Rgb8>::to_gray`).
#[inline]
pub fn luma(r: u8, g: u8, b: u8) -> u8 {
    ((299 * r as u32 + 587 * g as u32 + 114 * b as u32 + 500) / 1000) as u8
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn round_trip_is_exact_for_every_code() {
        let lut = srgb_to_linear_lut();
        for c in 0..=255u8 {
            assert_eq!(linear_to_srgb8(lut[c as usize]), c, "code {c}");
        }
        assert_eq!(linear_to_srgb8(-1.0), 0);
        assert_eq!(linear_to_srgb8(7.0), 255);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
    }
}
