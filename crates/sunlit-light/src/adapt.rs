//! Lighting-adaptive preprocessing: what the analysis calls for, each step on its own switch.
//!
//! - [`denoise_gray`]: luma at 12-bit precision (averaging three noisy channels) smoothed by a separable binomial
//!   filter in integer arithmetic, then mapped to 8 bits through a [`Tone`] curve: denoising before gradients,
//!   and the dark frame's few codes spread over the full range without a second rounding.
//! - [`smooth_rgb`]: the same binomial filter on each colour channel, for noisy frames the colour detector reads.
//! - [`Tone`] / [`tone_rgb`]: a contrast stretch with gamma, per channel through one table: lifts the shadows of a
//!   dim dark frame; can expand the compressed highlights of an overexposed frame (off by default:
//!   `AdaptiveOptions::over_gamma` is 1).
//! - [`remove_veil`]: veiling-glare removal in linear light, for glare frames (off by default:
//!   `AdaptiveOptions::veil_removal` is 0).
//!
//! All integer, one pass over the frame each: about a millisecond at 640x480 on one core (see `benches/light.rs`).

use crate::color::luma;
use crate::error::{check_range, LightError};
use sunlit_core::{Gray8, Image, Rgb8};

/// 12-bit tone curve: input `v · 16` (v in 0..=255, with 4 fractional bits) → 8-bit output.
#[derive(Clone, PartialEq)]
pub struct Tone {
    lut: Box<[u8; 4096]>,
}

impl std::fmt::Debug for Tone {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tone")
            .field(
                "lut[0,1024,2048,4095]",
                &[self.lut[0], self.lut[1024], self.lut[2048], self.lut[4095]],
            )
            .finish()
    }
}

impl Tone {
    /// The identity (12-bit input rounded to 8 bits).
    pub fn identity() -> Self {
        let mut lut = Box::new([0u8; 4096]);
        for (i, v) in lut.iter_mut().enumerate() {
            *v = ((i + 8) / 16).min(255) as u8;
        }
        Self { lut }
    }

    /// Maps input codes `lo..=hi` onto 0..=255 with `out = 255 · t^gamma` (t the position in `lo..hi`);
    /// below `lo` is 0, above `hi` is 255. `gamma` < 1 lifts shadows, > 1 expands highlights.
    ///
    /// ```
    /// let t = sunlit_light::Tone::stretch(20.0, 120.0, 1.0).unwrap();
    /// assert_eq!((t.map8(20), t.map8(70), t.map8(120), t.map8(200)), (0, 128, 255, 255));
    /// assert!(sunlit_light::Tone::stretch(50.0, 50.0, 1.0).is_err());
    /// ```
    pub fn stretch(lo: f64, hi: f64, gamma: f64) -> Result<Self, LightError> {
        check_range("tone lo", lo, 0.0, 254.0)?;
        check_range("tone hi", hi, lo + 1.0, 255.0)?;
        check_range("tone gamma", gamma, 0.1, 10.0)?;
        let mut lut = Box::new([0u8; 4096]);
        for (i, v) in lut.iter_mut().enumerate() {
            let t = ((i as f64 / 16.0 - lo) / (hi - lo)).clamp(0.0, 1.0);
            *v = (255.0 * t.powf(gamma)).round() as u8;
        }
        Ok(Self { lut })
    }

    /// The output for an 8-bit input code.
    pub fn map8(&self, v: u8) -> u8 {
        self.lut[v as usize * 16]
    }
    #[inline]
    fn map12(&self, v: u16) -> u8 {
        self.lut[(v as usize).min(4095)]
    }
}

/// Luma of `img`, smoothed by the binomial filter of `radius` (0: none, 1: [1 2 1]/4, 2: [1 4 6 4 1]/16, in
/// both directions; borders replicate), then through `tone`.
pub fn denoise_gray(img: &Image<Rgb8>, radius: usize, tone: &Tone) -> Image<Gray8> {
    let (w, h) = img.size();
    // 12-bit luma: BT.601 weights scaled by 16 · 256.
    let l12: Vec<u16> = img
        .as_slice()
        .chunks_exact(3)
        .map(|p| ((p[0] as u32 * 1224 + p[1] as u32 * 2404 + p[2] as u32 * 467 + 128) >> 8) as u16)
        .collect();
    smooth_tone(&l12, w, h, radius, tone)
}

/// Grey input: as [`denoise_gray`].
pub fn denoise_gray8(img: &Image<Gray8>, radius: usize, tone: &Tone) -> Image<Gray8> {
    let (w, h) = img.size();
    let l12: Vec<u16> = img.as_slice().iter().map(|&v| (v as u16) << 4).collect();
    smooth_tone(&l12, w, h, radius, tone)
}

fn smooth_tone(l12: &[u16], w: usize, h: usize, radius: usize, tone: &Tone) -> Image<Gray8> {
    if w == 0 || h == 0 {
        return Image::new(w, h);
    }
    let (k, shift): (&[u16], u32) = match radius {
        0 => (&[1], 0),
        1 => (&[1, 2, 1], 2),
        _ => (&[1, 4, 6, 4, 1], 4),
    };
    let r = k.len() / 2;
    // Horizontal pass, back to 12 bits (max 4095 · 16 fits u16).
    let mut hp = vec![0u16; w * h];
    for y in 0..h {
        let src = &l12[y * w..(y + 1) * w];
        let dst = &mut hp[y * w..(y + 1) * w];
        if w > 2 * r {
            for x in r..w - r {
                let mut s = 0u16;
                for (j, &kj) in k.iter().enumerate() {
                    s += kj * src[x + j - r];
                }
                dst[x] = s >> shift;
            }
        }
        for x in (0..r.min(w)).chain(w.saturating_sub(r).max(r.min(w))..w) {
            let mut s = 0u16;
            for (j, &kj) in k.iter().enumerate() {
                let xx = (x + j).saturating_sub(r).min(w - 1);
                s += kj * src[xx];
            }
            dst[x] = s >> shift;
        }
    }
    // Vertical pass straight into the tone table.
    let mut out = vec![0u8; w * h];
    let mut acc = vec![0u16; w];
    for y in 0..h {
        acc.iter_mut().for_each(|a| *a = 0);
        for (j, &kj) in k.iter().enumerate() {
            let yy = (y + j).saturating_sub(r).min(h - 1);
            let row = &hp[yy * w..(yy + 1) * w];
            for (a, &v) in acc.iter_mut().zip(row) {
                *a += kj * v;
            }
        }
        for (o, &a) in out[y * w..(y + 1) * w].iter_mut().zip(&acc) {
            *o = tone.map12(a >> shift);
        }
    }
    Image::from_vec(w, h, out).expect("size kept")
}

/// Every channel of `img` smoothed by the binomial filter [1 2 1]/4 in both directions (borders replicate),
/// rounded once: sensor noise down by about half, edges kept at the scale of a HOG cell. The colour detector
/// takes the strongest channel's gradient per pixel, so it picks up each channel's noise; smoothing the channels
/// keeps the colour contrast a grey conversion would lose.
///
/// ```
/// use sunlit_core::{Image, Rgb8};
/// // One bright red column (x = 1) in a 4x3 frame.
/// let px = |x: usize| [if x == 1 { 200 } else { 40 }, 7, 255];
/// let img = Image::<Rgb8>::from_vec(4, 3, (0..12).flat_map(|i| px(i % 4)).collect()).unwrap();
/// let s = sunlit_light::adapt::smooth_rgb(&img);
/// assert_eq!(s.pixel(0, 0), Some(&[80, 7, 255][..])); // (3·40 + 200) / 4 across, flat down
/// assert_eq!(s.pixel(1, 2), Some(&[120, 7, 255][..])); // (40 + 2·200 + 40) / 4
/// ```
pub fn smooth_rgb(img: &Image<Rgb8>) -> Image<Rgb8> {
    let (w, h) = img.size();
    if w == 0 || h == 0 {
        return img.clone();
    }
    let src = img.as_slice();
    let row_len = w * 3;
    // Horizontal [1 2 1] per channel (≤ 1020: u16).
    let mut hp = vec![0u16; src.len()];
    for (s, d) in src.chunks_exact(row_len).zip(hp.chunks_exact_mut(row_len)) {
        if w >= 2 {
            // Interior as three shifted slices (vectorises); the first and last pixel replicate the border.
            let n = row_len - 6;
            for (((o, &l), &m), &r) in d[3..3 + n]
                .iter_mut()
                .zip(&s[..n])
                .zip(&s[3..3 + n])
                .zip(&s[6..6 + n])
            {
                *o = l as u16 + 2 * m as u16 + r as u16;
            }
        }
        for i in (0..3).chain(row_len.saturating_sub(3).max(3)..row_len) {
            let left = if i >= 3 { s[i - 3] } else { s[i] };
            let right = if i + 3 < row_len { s[i + 3] } else { s[i] };
            d[i] = left as u16 + 2 * s[i] as u16 + right as u16;
        }
    }
    // Vertical [1 2 1] (≤ 4080: u16) and one rounding.
    let mut out = vec![0u8; src.len()];
    for y in 0..h {
        let up = &hp[y.saturating_sub(1) * row_len..][..row_len];
        let mid = &hp[y * row_len..][..row_len];
        let down = &hp[(y + 1).min(h - 1) * row_len..][..row_len];
        let dst = &mut out[y * row_len..][..row_len];
        for (((o, &u), &m), &d) in dst.iter_mut().zip(up).zip(mid).zip(down) {
            *o = ((u + 2 * m + d + 8) >> 4) as u8;
        }
    }
    Image::from_vec(w, h, out).expect("size kept")
}

/// Every channel of `img` through `tone`.
pub fn tone_rgb(img: &Image<Rgb8>, tone: &Tone) -> Image<Rgb8> {
    let mut t8 = [0u8; 256];
    for (v, t) in t8.iter_mut().enumerate() {
        *t = tone.map8(v as u8);
    }
    let data = img.as_slice().iter().map(|&v| t8[v as usize]).collect();
    Image::from_vec(img.width(), img.height(), data).expect("size kept")
}

/// Removes veiling glare, which is light *added* by the lens: in linear light, a smooth veil map is estimated from
/// the darkest channel of coarse cells (16x16 pixels; eroded, then smoothed, so dark objects keep their
/// darkness) and `strength` of it is subtracted, `(L − s·V) / (1 − s·V)`. It takes out the halo's gradient as
/// well as the pedestal, which a global stretch cannot.
pub fn remove_veil(img: &Image<Rgb8>, strength: f64) -> Image<Rgb8> {
    const CELL: usize = 16;
    let (w, h) = img.size();
    if w == 0 || h == 0 {
        return img.clone();
    }
    let src = img.as_slice();
    let (nx, ny) = (w.div_ceil(CELL), h.div_ceil(CELL));
    let mut dark = vec![255u8; nx * ny];
    // Every other pixel and row is enough for a minimum that is eroded anyway.
    for y in (0..h).step_by(2) {
        let row = &src[y * w * 3..(y + 1) * w * 3];
        let cy = (y / CELL) * nx;
        for x in (0..w).step_by(2) {
            let p = &row[x * 3..x * 3 + 3];
            let m = p[0].min(p[1]).min(p[2]);
            let d = &mut dark[cy + x / CELL];
            *d = (*d).min(m);
        }
    }
    let at = |v: &[f32], x: isize, y: isize| {
        v[(y.clamp(0, ny as isize - 1) as usize) * nx + x.clamp(0, nx as isize - 1) as usize]
    };
    let lin = crate::color::srgb_to_linear_lut();
    let d0: Vec<f32> = dark.iter().map(|&v| lin[v as usize]).collect();
    let mut eroded = vec![0f32; nx * ny];
    let mut veil = vec![0f32; nx * ny];
    for pass in 0..2 {
        let (from, to) = if pass == 0 {
            (&d0, &mut eroded)
        } else {
            (&eroded.clone(), &mut veil)
        };
        for y in 0..ny as isize {
            for x in 0..nx as isize {
                let mut acc = if pass == 0 { f32::MAX } else { 0.0 };
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let v = at(from, x + dx, y + dy);
                        acc = if pass == 0 { acc.min(v) } else { acc + v / 9.0 };
                    }
                }
                to[y as usize * nx + x as usize] = acc;
            }
        }
    }
    let s = strength.clamp(0.0, 1.0) as f32;
    let mut out = vec![0u8; src.len()];
    let mut vrow = vec![0f32; w];
    for y in 0..h {
        // Bilinear between cell centres.
        let fy = ((y as f32 + 0.5) / CELL as f32 - 0.5).clamp(0.0, (ny - 1) as f32);
        let (y0, ty) = (fy.floor() as usize, fy.fract());
        let y1 = (y0 + 1).min(ny - 1);
        for (x, v) in vrow.iter_mut().enumerate() {
            let fx = ((x as f32 + 0.5) / CELL as f32 - 0.5).clamp(0.0, (nx - 1) as f32);
            let (x0, tx) = (fx.floor() as usize, fx.fract());
            let x1 = (x0 + 1).min(nx - 1);
            let top = veil[y0 * nx + x0] * (1.0 - tx) + veil[y0 * nx + x1] * tx;
            let bot = veil[y1 * nx + x0] * (1.0 - tx) + veil[y1 * nx + x1] * tx;
            *v = (s * (top * (1.0 - ty) + bot * ty)).min(0.95);
        }
        let r = y * w * 3;
        for (x, &v) in vrow.iter().enumerate() {
            let k = 1.0 / (1.0 - v);
            for c in 0..3 {
                let i = r + x * 3 + c;
                out[i] = crate::color::linear_to_srgb8((lin[src[i] as usize] - v) * k);
            }
        }
    }
    Image::from_vec(w, h, out).expect("size kept")
}

/// Plain 8-bit luma (for callers that want the detector's grey path without smoothing).
pub fn luma_gray(img: &Image<Rgb8>) -> Image<Gray8> {
    let data = img
        .as_slice()
        .chunks_exact(3)
        .map(|p| luma(p[0], p[1], p[2]))
        .collect();
    Image::from_vec(img.width(), img.height(), data).expect("size kept")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_without_smoothing_is_luma() {
        let img =
            Image::<Rgb8>::from_vec(7, 5, (0..35 * 3).map(|i| ((i * 37) % 256) as u8).collect())
                .unwrap();
        let g = denoise_gray(&img, 0, &Tone::identity());
        let want = img.to_gray();
        for (a, b) in g.as_slice().iter().zip(want.as_slice()) {
            assert!((*a as i32 - *b as i32).abs() <= 1);
        }
    }

    #[test]
    fn smoothing_keeps_flat_images_and_reduces_noise() {
        for r in 0..3 {
            let flat = denoise_gray(&Image::filled(9, 4, 77), r, &Tone::identity());
            assert!(flat.as_slice().iter().all(|&v| v == 77), "radius {r}");
        }
        let noisy = Image::<Gray8>::from_vec(
            64,
            64,
            (0..64 * 64)
                .map(|i| if (i * 7919) % 13 < 6 { 90 } else { 110 })
                .collect(),
        )
        .unwrap();
        let sd = |g: &Image<Gray8>| {
            let v: Vec<f64> = g.as_slice().iter().map(|&x| x as f64).collect();
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
        };
        let s = denoise_gray8(&noisy, 2, &Tone::identity());
        assert!(sd(&s) < 0.5 * sd(&noisy), "{} {}", sd(&s), sd(&noisy));
        // Tiny images do not panic.
        for (w, h) in [(1, 1), (2, 3), (4, 1)] {
            assert_eq!(
                denoise_gray8(&Image::filled(w, h, 9), 2, &Tone::identity()).size(),
                (w, h)
            );
        }
        assert_eq!(
            denoise_gray(&Image::new(0, 0), 2, &Tone::identity()).size(),
            (0, 0)
        );
    }

    #[test]
    fn smooth_rgb_is_the_binomial_filter_at_every_size() {
        let mut k = 1u32;
        for (w, h) in [(1, 1), (1, 4), (2, 1), (2, 3), (3, 3), (7, 5), (16, 2)] {
            let img = Image::<Rgb8>::from_vec(
                w,
                h,
                (0..w * h * 3)
                    .map(|_| {
                        k = k.wrapping_mul(1103515245).wrapping_add(12345);
                        (k >> 23) as u8
                    })
                    .collect(),
            )
            .unwrap();
            let s = smooth_rgb(&img);
            let at = |x: isize, y: isize, c: usize| {
                let (x, y) = (
                    x.clamp(0, w as isize - 1) as usize,
                    y.clamp(0, h as isize - 1) as usize,
                );
                img.pixel(x, y).unwrap()[c] as u32
            };
            for y in 0..h as isize {
                for x in 0..w as isize {
                    for c in 0..3 {
                        let row = |y| at(x - 1, y, c) + 2 * at(x, y, c) + at(x + 1, y, c);
                        let want = (row(y - 1) + 2 * row(y) + row(y + 1) + 8) >> 4;
                        assert_eq!(
                            s.pixel(x as usize, y as usize).unwrap()[c] as u32,
                            want,
                            "{w}x{h}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn veil_removal_restores_a_veiled_frame() {
        let lin = crate::color::srgb_to_linear_lut();
        let clean = Image::<Rgb8>::from_vec(
            64,
            64,
            (0..64 * 64 * 3)
                .map(|i| if (i / 3 / 8) % 2 == 0 { 10 } else { 120 })
                .collect(),
        )
        .unwrap();
        let veiled = Image::<Rgb8>::from_vec(
            64,
            64,
            clean
                .as_slice()
                .iter()
                .map(|&v| crate::color::linear_to_srgb8(lin[v as usize] + 0.1))
                .collect(),
        )
        .unwrap();
        let back = remove_veil(&veiled, 1.0);
        let err = |a: &Image<Rgb8>| {
            a.as_slice()
                .iter()
                .zip(clean.as_slice())
                .map(|(&x, &y)| (x as i32 - y as i32).abs())
                .max()
                .unwrap()
        };
        // The darkest surface's own light is taken for veil too (dark-channel prior): code 10 may go to 0.
        assert!(
            err(&back) <= 10,
            "{} vs veiled {}",
            err(&back),
            err(&veiled)
        );
        assert!(err(&veiled) > 50);
        assert_eq!(remove_veil(&Image::new(0, 0), 1.0).size(), (0, 0));
        assert_eq!(remove_veil(&Image::filled(1, 1, 255), 1.0).size(), (1, 1));
    }

    #[test]
    fn tone_stretch_keeps_fractional_precision() {
        // A dark ramp with half-code steps: 12-bit luma keeps them apart after stretching.
        let t = Tone::stretch(0.0, 32.0, 1.0).unwrap();
        assert!(t.lut[16] < t.lut[24] && t.lut[24] < t.lut[32]);
        let rgb = tone_rgb(&Image::filled(2, 2, 16), &t);
        assert_eq!(rgb.as_slice()[0], 128);
        assert!(Tone::stretch(0.0, 10.0, f64::NAN).is_err());
    }
}
