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

/// Vertical blend of two source rows (exact 16-bit: weights sum to 256).
#[inline(always)]
fn vline_impl(r0: &[u8], r1: &[u8], w0: u16, w1: u16, out: &mut [u16]) {
    for ((o, &a), &b) in out.iter_mut().zip(r0).zip(r1) {
        *o = a as u16 * w0 + b as u16 * w1;
    }
}
crate::simd::dispatch!(fn vline(r0: &[u8], r1: &[u8], w0: u16, w1: u16, out: &mut [u16]) -> () = vline_impl);

/// Horizontal blend of the vertical result, rounded from 16 fractional bits.
///
/// `x0[x]` is the first source value index (times `CH`) and `w1[x]` the second tap's weight; the second
/// tap is always `x0 + CH` (`v` carries `CH` spare values so the right edge, whose `w1` is 0, stays in range).
#[inline(always)]
fn hline_impl<const CH: usize>(v: &[u16], x0: &[u32], w1: &[u16], out: &mut [u8]) {
    for ((o, &i), &b) in out.chunks_exact_mut(CH).zip(x0).zip(w1) {
        let i = i as usize;
        let (Some(p), Some(q)) = (v.get(i..i + CH), v.get(i + CH..i + 2 * CH)) else {
            continue;
        };
        let (w1, w0) = (b as u32, 256 - b as u32);
        for c in 0..CH {
            o[c] = ((p[c] as u32 * w0 + q[c] as u32 * w1 + (1 << 15)) >> 16) as u8;
        }
    }
}
crate::simd::dispatch!(fn hline1(v: &[u16], x0: &[u32], w1: &[u16], out: &mut [u8]) -> () = hline_impl::<1>);

/// Colour rows: SSE4.1 (under the AVX2 check) handles one pixel per step, the scalar form the last pixel.
fn hline3(v: &[u16], x0: &[u32], w1: &[u16], out: &mut [u8]) {
    let n = x0.len().min(w1.len()).min(out.len() / 3);
    #[cfg(target_arch = "x86_64")]
    {
        // Each step reads 8 values at x0 and writes 4 bytes: keep both inside the slices.
        let fits = x0[..n].iter().all(|&i| i as usize + 8 <= v.len());
        let n4 = (n - 1) / 4 * 4;
        if n > 1 && fits && n4 > 0 && sunlit_core::simd::has_avx512_vbmi() {
            // SAFETY: AVX-512 F/BW/VBMI present (checked); reads `v[i..i + 8]` with i + 8 <= v.len() (checked)
            // and writes `out[3x..3x + 12]` for x < n4 <= n - 1 in steps of 4, inside `out` (len >= 3n).
            unsafe { hline3_avx512(v, &x0[..n4], &w1[..n4], out) };
            hline_impl::<3>(v, &x0[n4..n], &w1[n4..n], &mut out[3 * n4..3 * n]);
            return;
        }
        if crate::simd::has_avx2() && n > 1 && fits {
            // SAFETY: AVX2 (so SSE4.1) present; reads `v[i..i + 8]` with i + 8 <= v.len() (checked) and writes
            // `out[3x..3x + 4]` for x < n - 1, inside `out` (len >= 3n).
            unsafe { hline3_sse41(v, &x0[..n - 1], &w1[..n - 1], out) };
            hline_impl::<3>(
                v,
                &x0[n - 1..n],
                &w1[n - 1..n],
                &mut out[3 * (n - 1)..3 * n],
            );
            return;
        }
    }
    hline_impl::<3>(v, x0, w1, out)
}

/// Four colour pixels per step in 16-bit lanes: each 128-bit lane holds one pixel's two taps, and
/// `(p * w0 + q * w1 + 2^15) >> 16` is computed exactly from the high and low bytes of p and q:
/// with `A = ph * w0 + qh * w1` and `B = pl * w0 + ql * w1` (each at most 65,280) it equals
/// `(A + (B >> 8) + 128) >> 8`, which never exceeds 16 bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512bw,avx512vbmi")]
unsafe fn hline3_avx512(v: &[u16], x0: &[u32], w1: &[u16], out: &mut [u8]) {
    // SAFETY: the caller upholds this function's contract (the CPU has the features it is compiled with;
    // the slice bounds below are its documented preconditions), which is all the operations below rely on.
    unsafe {
        use std::arch::x86_64::*;
        let vp = v.as_ptr();
        let op = out.as_mut_ptr();
        // Word j of lane l <- weight l (lane-wise broadcast of 4 weights).
        let widx = _mm512_set_epi64(
            0x0003_0003_0003_0003,
            0x0003_0003_0003_0003,
            0x0002_0002_0002_0002,
            0x0002_0002_0002_0002,
            0x0001_0001_0001_0001,
            0x0001_0001_0001_0001,
            0,
            0,
        );
        // Output byte 3l + c <- low byte of word c of lane l.
        let mut pick = [0u8; 64];
        for l in 0..4 {
            for c in 0..3 {
                pick[3 * l + c] = (16 * l + 2 * c) as u8;
            }
        }
        let pick = _mm512_loadu_si512(pick.as_ptr() as *const _);
        let lo8 = _mm512_set1_epi16(0xff);
        let c256 = _mm512_set1_epi16(256);
        let c128 = _mm512_set1_epi16(128);
        let n = x0.len();
        let mut x = 0;
        while x + 4 <= n {
            let ld = |j: usize| {
                _mm_loadu_si128(vp.add(*x0.get_unchecked(x + j) as usize) as *const __m128i)
            };
            let raw = _mm512_inserti32x4::<3>(
                _mm512_inserti32x4::<2>(
                    _mm512_inserti32x4::<1>(_mm512_castsi128_si512(ld(0)), ld(1)),
                    ld(2),
                ),
                ld(3),
            );
            let q = _mm512_bsrli_epi128::<6>(raw);
            let wq = _mm512_permutexvar_epi16(
                widx,
                _mm512_castsi128_si512(_mm_loadl_epi64(w1.as_ptr().add(x) as *const __m128i)),
            );
            let wp = _mm512_sub_epi16(c256, wq);
            let a = _mm512_add_epi16(
                _mm512_mullo_epi16(_mm512_srli_epi16::<8>(raw), wp),
                _mm512_mullo_epi16(_mm512_srli_epi16::<8>(q), wq),
            );
            let b = _mm512_add_epi16(
                _mm512_mullo_epi16(_mm512_and_si512(raw, lo8), wp),
                _mm512_mullo_epi16(_mm512_and_si512(q, lo8), wq),
            );
            let r = _mm512_srli_epi16::<8>(_mm512_add_epi16(
                _mm512_add_epi16(a, _mm512_srli_epi16::<8>(b)),
                c128,
            ));
            let bytes = _mm512_permutexvar_epi8(pick, r);
            // A plain 16-byte store (masked byte stores are slow) where its 4 spare bytes stay inside `out`: the
            // next step overwrites them.
            if 3 * x + 16 <= out.len() {
                _mm_storeu_si128(op.add(3 * x) as *mut __m128i, _mm512_castsi512_si128(bytes));
            } else {
                _mm512_mask_storeu_epi8(op.add(3 * x) as *mut i8, 0xfff, bytes);
            }
            x += 4;
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn hline3_sse41(v: &[u16], x0: &[u32], w1: &[u16], out: &mut [u8]) {
    // SAFETY: the caller upholds this function's contract (the CPU has the features it is compiled with;
    // the slice bounds below are its documented preconditions), which is all the operations below rely on.
    unsafe {
        use std::arch::x86_64::*;
        let round = _mm_set1_epi32(1 << 15);
        let vp = v.as_ptr();
        let op = out.as_mut_ptr();
        for (x, (&i, &b)) in x0.iter().zip(w1).enumerate() {
            let raw = _mm_loadu_si128(vp.add(i as usize) as *const __m128i);
            let lo = _mm_cvtepu16_epi32(raw); // p0 p1 p2 q0
            let hi = _mm_cvtepu16_epi32(_mm_srli_si128::<8>(raw)); // q1 q2 . .
            let q = _mm_alignr_epi8::<12>(hi, lo); // q0 q1 q2 .
            let r = _mm_add_epi32(
                _mm_add_epi32(
                    _mm_mullo_epi32(lo, _mm_set1_epi32(256 - b as i32)),
                    _mm_mullo_epi32(q, _mm_set1_epi32(b as i32)),
                ),
                round,
            );
            let r = _mm_srli_epi32::<16>(r);
            let bytes = _mm_packus_epi16(_mm_packus_epi32(r, r), _mm_setzero_si128());
            (op.add(3 * x) as *mut i32).write_unaligned(_mm_cvtsi128_si32(bytes));
        }
    }
}

/// [`resize_u8`] computed only inside `rect = (x0, y0, x1, y1)` (destination pixels, end exclusive): the same
/// values there, zeros elsewhere. For scoring a few windows of a pyramid level without resizing the whole level.
pub(crate) fn resize_u8_rect(
    src: &[u8],
    (sw, sh, ch): (usize, usize, usize),
    (dw, dh): (usize, usize),
    (x0, y0, x1, y1): (usize, usize, usize, usize),
) -> Vec<u8> {
    let mut out = vec![0u8; dw * dh * ch];
    let (x1, y1) = (x1.min(dw), y1.min(dh));
    if x0 >= x1 || y0 >= y1 || sw == 0 || sh == 0 || src.len() < sw * sh * ch {
        return out;
    }
    let tx = &taps(sw, dw)[x0..x1];
    let ty = taps(sh, dh);
    // The source columns these destination columns blend.
    let s0 = tx.iter().map(|t| t.i0).min().unwrap_or(0);
    let s1 = tx.iter().map(|t| t.i1.max(t.i0)).max().unwrap_or(0) + 1;
    let xs: Vec<u32> = tx.iter().map(|t| ((t.i0 - s0) * ch) as u32).collect();
    let w1: Vec<u16> = tx.iter().map(|t| t.w1 as u16).collect();
    let srow = |y: usize| &src[(y * sw + s0) * ch..(y * sw + s1) * ch];
    let mut v = vec![0u16; (s1 - s0 + 1) * ch + 8];
    for (y, t) in ty.iter().enumerate().take(y1).skip(y0) {
        vline(
            srow(t.i0),
            srow(t.i1),
            t.w0 as u16,
            t.w1 as u16,
            &mut v[..(s1 - s0) * ch],
        );
        let orow = &mut out[(y * dw + x0) * ch..(y * dw + x1) * ch];
        match ch {
            1 => hline1(&v, &xs, &w1, orow),
            _ => hline3(&v, &xs, &w1, orow),
        }
    }
    out
}

/// Resizes an interleaved 8-bit image with `ch` (1 or 3) channels from `sw x sh` to `dw x dh`.
///
/// OpenCV interpolates horizontally first, then vertically, rounding once at the end. All intermediate
/// values are exact integers, so blending vertically first (contiguous, vectorisable) gives the same bits.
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
    if row_len == 0 || sw == 0 || sh == 0 || src.len() < sw * sh * ch {
        return out;
    }
    let srow = |y: usize| &src[y * sw * ch..(y + 1) * sw * ch];
    // A right-edge tap (weight 0 on the second pixel) reads the spare values after the row.
    let x0: Vec<u32> = tx.iter().map(|t| (t.i0 * ch) as u32).collect();
    let w1: Vec<u16> = tx.iter().map(|t| t.w1 as u16).collect();
    out.par_chunks_mut(row_len * 8)
        .enumerate()
        .for_each(|(chunk, rows)| {
            let mut v = vec![0u16; (sw + 1) * ch + 8];
            for (k, orow) in rows.chunks_mut(row_len).enumerate() {
                let t = ty[chunk * 8 + k];
                vline(
                    srow(t.i0),
                    srow(t.i1),
                    t.w0 as u16,
                    t.w1 as u16,
                    &mut v[..sw * ch],
                );
                match ch {
                    1 => hline1(&v, &x0, &w1, orow),
                    _ => hline3(&v, &x0, &w1, orow),
                }
            }
        });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn a_rect_of_the_resize_is_the_resize_there(sw in 8usize..90, sh in 8usize..70, dw in 4usize..120, dh in 4usize..90,
                                                   ch in prop::sample::select(vec![1usize, 3]), a in 0.0..1.0f64, b in 0.0..1.0f64,
                                                   c in 0.0..1.0f64, d in 0.0..1.0f64, seed in 0u32..1000) {
            let src: Vec<u8> = (0..sw * sh * ch).map(|i| (((i as u32).wrapping_mul(2654435761) ^ seed) >> 13) as u8).collect();
            let full = resize_u8(&src, sw, sh, ch, dw, dh);
            let (x0, x1) = ((a * dw as f64) as usize, (b * dw as f64) as usize);
            let (y0, y1) = ((c * dh as f64) as usize, (d * dh as f64) as usize);
            let (x0, x1) = (x0.min(x1), x0.max(x1) + 1);
            let (y0, y1) = (y0.min(y1), y0.max(y1) + 1);
            let part = resize_u8_rect(&src, (sw, sh, ch), (dw, dh), (x0, y0, x1, y1));
            for y in 0..dh {
                for x in 0..dw {
                    for k in 0..ch {
                        let i = (y * dw + x) * ch + k;
                        let inside = x >= x0 && x < x1 && y >= y0 && y < y1;
                        prop_assert_eq!(part[i], if inside { full[i] } else { 0 }, "({}, {}) ch {}", x, y, k);
                    }
                }
            }
        }
    }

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
    fn simd_paths_equal_the_formula() {
        // Every SIMD path (AVX-512 four pixels, SSE one pixel, scalar tail) against the documented formula.
        let (sw, sh) = (97, 61);
        for ch in [1, 3] {
            let src: Vec<u8> = (0..sw * sh * ch).map(|i| (i * 7919 % 251) as u8).collect();
            for (dw, dh) in [(71, 45), (92, 58), (30, 20)] {
                let got = resize_u8(&src, sw, sh, ch, dw, dh);
                let (tx, ty) = (taps(sw, dw), taps(sh, dh));
                for y in 0..dh {
                    for x in 0..dw {
                        for c in 0..ch {
                            let p = |yy: usize, xx: usize| src[(yy * sw + xx) * ch + c] as u32;
                            let (a, b) = (tx[x], ty[y]);
                            let v = |xx: usize| p(b.i0, xx) * b.w0 + p(b.i1, xx) * b.w1;
                            let want = ((v(a.i0) * a.w0 + v(a.i1) * a.w1 + (1 << 15)) >> 16) as u8;
                            assert_eq!(
                                got[(y * dw + x) * ch + c],
                                want,
                                "ch {ch} {dw}x{dh} at {x},{y},{c}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn identity_and_constant() {
        let src: Vec<u8> = (0..60).map(|i| (i * 4) as u8).collect();
        assert_eq!(resize_u8(&src, 10, 6, 1, 10, 6), src);
        let c = vec![77u8; 3 * 40 * 30];
        assert!(resize_u8(&c, 40, 30, 3, 37, 29).iter().all(|&v| v == 77));
    }
}
