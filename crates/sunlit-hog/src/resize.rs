//! Bilinear resize bit-compatible with OpenCV's `INTER_LINEAR_EXACT` on 8-bit images.
//!
//! Documented behaviour reimplemented: half-pixel centres (`src = (dst + 0.5) * in/out - 0.5` in double),
//! weights as 8-bit fixed-point fractions (`round_half_even(frac * 256)`, the other weight `256 - w`),
//! edge pixels replicated, the horizontal pass exact in 16 bits, the vertical pass rounded from 16 fractional
//! bits. The level images of the detection pyramid are made with this, as OpenCV makes them.
use rayon::prelude::*;

/// Per destination index: source indices and their weights (sum 256).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Tap {
    pub i0: usize,
    pub i1: usize,
    pub w0: u32,
    pub w1: u32,
}

pub(crate) fn taps(src: usize, dst: usize) -> Vec<Tap> {
    let scale = 1.0 / (dst as f64 / src as f64);
    (0..dst)
        .map(|d| {
            let f = scale * (d as f64 + 0.5) - 0.5;
            let i = f.floor();
            if i >= 0.0 && src > 1 {
                let i = i as usize;
                if i < src - 1 {
                    let w1 = ((f - i as f64) * 256.0).round_ties_even() as u32;
                    let w1 = w1.min(256);
                    return Tap {
                        i0: i,
                        i1: i + 1,
                        w0: 256 - w1,
                        w1,
                    };
                }
                return Tap {
                    i0: src - 1,
                    i1: src - 1,
                    w0: 256,
                    w1: 0,
                };
            }
            Tap {
                i0: 0,
                i1: 0,
                w0: 256,
                w1: 0,
            }
        })
        .collect()
}

/// Resizes an interleaved 8-bit image with `ch` channels from `sw x sh` to `dw x dh`.
pub(crate) fn resize_u8(
    src: &[u8],
    sw: usize,
    sh: usize,
    ch: usize,
    dw: usize,
    dh: usize,
) -> Vec<u8> {
    let tx = taps(sw, dw);
    let ty = taps(sh, dh);
    let row_len = dw * ch;
    let mut out = vec![0u8; row_len * dh];
    if row_len == 0 || sw == 0 || sh == 0 {
        return out;
    }
    let hline = |y: usize, buf: &mut [u32]| {
        let row = &src[y * sw * ch..(y + 1) * sw * ch];
        for (x, t) in tx.iter().enumerate() {
            for c in 0..ch {
                buf[x * ch + c] =
                    row[t.i0 * ch + c] as u32 * t.w0 + row[t.i1 * ch + c] as u32 * t.w1;
            }
        }
    };
    out.par_chunks_mut(row_len * 16)
        .enumerate()
        .for_each(|(chunk, rows)| {
            // Cache the two most recent horizontal lines: consecutive output rows mostly share source rows.
            let mut cache: [(usize, Vec<u32>); 2] = [
                (usize::MAX, vec![0; row_len]),
                (usize::MAX, vec![0; row_len]),
            ];
            for (k, orow) in rows.chunks_mut(row_len).enumerate() {
                let t = ty[chunk * 16 + k];
                let mut get = |y: usize, keep: usize| {
                    if cache[0].0 == y {
                        return 0;
                    }
                    if cache[1].0 == y {
                        return 1;
                    }
                    let s = if cache[0].0 == keep { 1 } else { 0 };
                    hline(y, &mut cache[s].1);
                    cache[s].0 = y;
                    s
                };
                let s0 = get(t.i0, t.i1);
                let s1 = get(t.i1, t.i0);
                let (a, b) = (&cache[s0].1, &cache[s1].1);
                for ((o, &p), &q) in orow.iter_mut().zip(a.iter()).zip(b.iter()) {
                    *o = ((p * t.w0 + q * t.w1 + (1 << 15)) >> 16) as u8;
                }
            }
        });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taps_follow_half_pixel_centres() {
        // Halving: dst 0 maps to src 0.5 -> weights 128/128 on pixels 0 and 1.
        let t = taps(4, 2);
        assert_eq!(
            t[0],
            Tap {
                i0: 0,
                i1: 1,
                w0: 128,
                w1: 128
            }
        );
        assert_eq!(
            t[1],
            Tap {
                i0: 2,
                i1: 3,
                w0: 128,
                w1: 128
            }
        );
        // Doubling: dst 0 maps to -0.25 -> replicated edge.
        let t = taps(2, 4);
        assert_eq!(
            t[0],
            Tap {
                i0: 0,
                i1: 0,
                w0: 256,
                w1: 0
            }
        );
        assert_eq!(
            t[1],
            Tap {
                i0: 0,
                i1: 1,
                w0: 192,
                w1: 64
            }
        );
        assert_eq!(
            t[3],
            Tap {
                i0: 1,
                i1: 1,
                w0: 256,
                w1: 0
            }
        );
    }

    #[test]
    fn identity_and_constant() {
        let src: Vec<u8> = (0..60).map(|i| (i * 4) as u8).collect();
        assert_eq!(resize_u8(&src, 10, 6, 1, 10, 6), src);
        let c = vec![77u8; 3 * 40 * 30];
        assert!(resize_u8(&c, 40, 30, 3, 37, 29).iter().all(|&v| v == 77));
    }
}
