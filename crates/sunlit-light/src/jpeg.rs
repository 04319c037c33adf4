//! What baseline JPEG does to pixels, without the bitstream: JFIF YCbCr, 4:2:0 chroma, 8x8 DCT, the IJG quality
//! scaling of the Annex K tables, quantisation, and back. Entropy coding is lossless, so a real encode + decode
//! differs from this only by the codec's rounding and its chroma upsampling filter.

use sunlit_core::{Image, Rgb8};

/// ITU T.81 Annex K.1 tables (natural order).
const LUMA_Q: [u16; 64] = [
    16, 11, 10, 16, 24, 40, 51, 61, 12, 12, 14, 19, 26, 58, 60, 55, 14, 13, 16, 24, 40, 57, 69, 56,
    14, 17, 22, 29, 51, 87, 80, 62, 18, 22, 37, 56, 68, 109, 103, 77, 24, 35, 55, 64, 81, 104, 113,
    92, 49, 64, 78, 87, 103, 121, 120, 101, 72, 92, 95, 98, 112, 100, 103, 99,
];
const CHROMA_Q: [u16; 64] = [
    17, 18, 24, 47, 99, 99, 99, 99, 18, 21, 26, 66, 99, 99, 99, 99, 24, 26, 56, 99, 99, 99, 99, 99,
    47, 66, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99,
    99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99, 99,
];

/// IJG's `jpeg_quality_scaling`: quality 1..=100 → table entries, clamped to 1..=255 (baseline).
fn scaled(table: &[u16; 64], quality: u8) -> [f32; 64] {
    let q = quality.clamp(1, 100) as u32;
    let s = if q < 50 { 5000 / q } else { 200 - 2 * q };
    table.map(|t| ((t as u32 * s + 50) / 100).clamp(1, 255) as f32)
}

/// cos((2x + 1) u π / 16) · c(u) / 2, the orthonormal 8-point DCT-II basis.
fn basis() -> [[f32; 8]; 8] {
    let mut b = [[0f32; 8]; 8];
    for (u, row) in b.iter_mut().enumerate() {
        let c = if u == 0 { (0.5f64).sqrt() } else { 1.0 };
        for (x, v) in row.iter_mut().enumerate() {
            *v = (c * 0.5 * ((2 * x + 1) as f64 * u as f64 * std::f64::consts::PI / 16.0).cos())
                as f32;
        }
    }
    b
}

/// One plane (values 0..255, row-major `w x h`) through DCT, quantisation by `q` and the inverse, in place.
/// The plane is padded to whole blocks by repeating its last row and column, as encoders do.
// The separable transform reads as the index arithmetic of its formula.
#[allow(clippy::needless_range_loop)]
fn code_plane(p: &mut [f32], w: usize, h: usize, q: &[f32; 64], b: &[[f32; 8]; 8]) {
    let mut blk = [0f32; 64];
    let mut tmp = [0f32; 64];
    for by in (0..h).step_by(8) {
        for bx in (0..w).step_by(8) {
            for y in 0..8 {
                for x in 0..8 {
                    let (sx, sy) = ((bx + x).min(w - 1), (by + y).min(h - 1));
                    blk[y * 8 + x] = p[sy * w + sx] - 128.0;
                }
            }
            // Forward: rows, then columns.
            for y in 0..8 {
                for u in 0..8 {
                    tmp[y * 8 + u] = (0..8).map(|x| b[u][x] * blk[y * 8 + x]).sum();
                }
            }
            for v in 0..8 {
                for u in 0..8 {
                    let c: f32 = (0..8).map(|y| b[v][y] * tmp[y * 8 + u]).sum();
                    let k = v * 8 + u;
                    blk[k] = (c / q[k]).round() * q[k];
                }
            }
            // Inverse: columns, then rows.
            for y in 0..8 {
                for u in 0..8 {
                    tmp[y * 8 + u] = (0..8).map(|v| b[v][y] * blk[v * 8 + u]).sum();
                }
            }
            for y in 0..8 {
                for x in 0..8 {
                    let (px, py) = (bx + x, by + y);
                    if px < w && py < h {
                        let s: f32 = (0..8).map(|u| b[u][x] * tmp[y * 8 + u]).sum();
                        p[py * w + px] = (s + 128.0).round().clamp(0.0, 255.0);
                    }
                }
            }
        }
    }
}

/// `img` after a baseline JPEG encode at `quality` (1..=100) and a decode.
pub(crate) fn round_trip(img: &Image<Rgb8>, quality: u8) -> Image<Rgb8> {
    let (w, h) = img.size();
    if w == 0 || h == 0 {
        return img.clone();
    }
    let b = basis();
    let (cw, ch) = (w.div_ceil(2), h.div_ceil(2));
    let mut yp = vec![0f32; w * h];
    let mut cb = vec![0f32; cw * ch];
    let mut cr = vec![0f32; cw * ch];
    let mut n = vec![0f32; cw * ch];
    for (i, p) in img.as_slice().chunks_exact(3).enumerate() {
        let (r, g, bl) = (p[0] as f32, p[1] as f32, p[2] as f32);
        let (x, y) = (i % w, i / w);
        yp[i] = (0.299 * r + 0.587 * g + 0.114 * bl).round();
        let k = (y / 2) * cw + x / 2;
        cb[k] += -0.168_736 * r - 0.331_264 * g + 0.5 * bl + 128.0;
        cr[k] += 0.5 * r - 0.418_688 * g - 0.081_312 * bl + 128.0;
        n[k] += 1.0;
    }
    for ((b1, r1), k) in cb.iter_mut().zip(cr.iter_mut()).zip(&n) {
        *b1 = (*b1 / k).round();
        *r1 = (*r1 / k).round();
    }
    code_plane(&mut yp, w, h, &scaled(&LUMA_Q, quality), &b);
    let cq = scaled(&CHROMA_Q, quality);
    code_plane(&mut cb, cw, ch, &cq, &b);
    code_plane(&mut cr, cw, ch, &cq, &b);
    let mut out = Vec::with_capacity(w * h * 3);
    for y in 0..h {
        for x in 0..w {
            let k = (y / 2) * cw + x / 2;
            let (l, u, v) = (yp[y * w + x], cb[k] - 128.0, cr[k] - 128.0);
            for c in [
                l + 1.402 * v,
                l - 0.344_136 * u - 0.714_136 * v,
                l + 1.772 * u,
            ] {
                out.push(c.round().clamp(0.0, 255.0) as u8);
            }
        }
    }
    Image::from_vec(w, h, out).expect("size kept")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mean_abs(a: &Image<Rgb8>, b: &Image<Rgb8>) -> f64 {
        a.as_slice()
            .iter()
            .zip(b.as_slice())
            .map(|(&x, &y)| (x as f64 - y as f64).abs())
            .sum::<f64>()
            / a.as_slice().len() as f64
    }

    #[test]
    fn flat_grey_survives_and_quality_orders_the_error() {
        // Flat grey: only the DC term, whose step at quality 50 is 16 / 8 = 2 grey levels.
        let mid = Image::<Rgb8>::filled(19, 11, 128);
        assert_eq!(round_trip(&mid, 50), mid);
        let flat = Image::<Rgb8>::filled(19, 11, 97);
        assert!(mean_abs(&round_trip(&flat, 50), &flat) <= 1.0);
        // Busy texture: the error grows as the quality falls.
        let tex = Image::<Rgb8>::from_vec(
            40,
            24,
            (0..40 * 24 * 3)
                .map(|i| (((i / 3) % 40 * 37 + (i / 120) * 11 + i % 3 * 50) % 256) as u8)
                .collect(),
        )
        .unwrap();
        let (e95, e50, e10) = (
            mean_abs(&round_trip(&tex, 95), &tex),
            mean_abs(&round_trip(&tex, 50), &tex),
            mean_abs(&round_trip(&tex, 10), &tex),
        );
        assert!(e95 < e50 && e50 < e10, "{e95} {e50} {e10}");
        // A smooth ramp at high quality is nearly untouched.
        let ramp = Image::<Rgb8>::from_vec(
            40,
            24,
            (0..40 * 24 * 3)
                .map(|i| (40 + (i / 3) % 40 * 3 + (i / 120) * 2) as u8)
                .collect(),
        )
        .unwrap();
        assert!(mean_abs(&round_trip(&ramp, 95), &ramp) < 1.0);
        assert_eq!(round_trip(&Image::new(0, 0), 80).size(), (0, 0));
        assert_eq!(round_trip(&Image::filled(1, 1, 3), 80).size(), (1, 1));
    }

    #[test]
    fn the_basis_is_orthonormal() {
        let b = basis();
        for u in 0..8 {
            for v in 0..8 {
                let d: f32 = (0..8).map(|x| b[u][x] * b[v][x]).sum();
                assert!((d - f32::from(u == v)).abs() < 1e-5, "{u} {v} {d}");
            }
        }
    }
}
