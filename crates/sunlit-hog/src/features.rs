//! Gradients, orientation binning and normalised block histograms for a whole image region at once.
//!
//! OpenCV computes each block from the per-pixel gradients with a 16x16 weight table. That table is the
//! product of a Gaussian and tent cell weights and both factors are separable, so a block's cell histograms
//! are a horizontal weighted sum (per row, per block column) followed by a vertical one. Both passes are
//! shared by every window that uses the block, so each block is built and normalised exactly once.
use rayon::prelude::*;

use crate::error::{HogError, Result};
use crate::params::HogSpec;
use crate::simd::dispatch;

/// 8-bit input pixels: grey, or interleaved R,G,B.
#[derive(Clone, Copy)]
pub(crate) enum Src<'a> {
    Gray(&'a [u8]),
    Rgb(&'a [u8]),
}

/// A rectangle of image coordinates (may extend past the image: that part is reflect-101 padding).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Region {
    pub x0: isize,
    pub y0: isize,
    pub w: usize,
    pub h: usize,
}

/// Normalised block histograms on a regular grid over a region of one image (one pyramid level).
///
/// Block `(i, j)` has its top-left pixel at region pixel `(i * step.0, j * step.1)`; blocks are stored
/// row-major, each `block_len` values in OpenCV's in-block order (cells column-major, then bins).
/// Any window whose origin lies on the grid reads its descriptor from here without recomputation.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockMap {
    pub(crate) nx: usize,
    pub(crate) ny: usize,
    pub(crate) step: (usize, usize),
    pub(crate) block_len: usize,
    pub(crate) data: Vec<f32>,
    /// Image coordinate of the region's top-left pixel (negative inside the padding).
    pub(crate) origin: (isize, isize),
    pub(crate) region: (usize, usize),
}

impl BlockMap {
    /// Number of block positions `(x, y)`.
    pub fn grid(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }
    /// Grid step in pixels.
    pub fn step(&self) -> (usize, usize) {
        self.step
    }
    /// Image coordinate of the region's top-left pixel (negative = padding).
    pub fn origin(&self) -> (isize, isize) {
        self.origin
    }
    /// Region size in pixels (image plus padding).
    pub fn region_size(&self) -> (usize, usize) {
        self.region
    }
    /// The normalised histogram of block `(i, j)`.
    pub fn block(&self, i: usize, j: usize) -> Option<&[f32]> {
        if i >= self.nx || j >= self.ny {
            return None;
        }
        let o = (j * self.nx + i) * self.block_len;
        self.data.get(o..o + self.block_len)
    }
    /// One block row (all `nx` blocks, contiguous).
    pub(crate) fn row(&self, j: usize) -> &[f32] {
        let n = self.nx * self.block_len;
        &self.data[j * n..(j + 1) * n]
    }

    /// Writes the descriptor (OpenCV element order) of the window whose top-left is region pixel `(x, y)`.
    ///
    /// `out` must hold `spec.descriptor_len()` values; `(x, y)` must be on the grid.
    pub fn window_descriptor(
        &self,
        spec: &HogSpec,
        x: usize,
        y: usize,
        out: &mut [f32],
    ) -> Result<()> {
        let (win_w, win_h) = spec.window();
        let outside = HogError::WindowOutside {
            x,
            y,
            step_x: self.step.0,
            step_y: self.step.1,
        };
        if !x.is_multiple_of(self.step.0)
            || !y.is_multiple_of(self.step.1)
            || x + win_w > self.region.0
            || y + win_h > self.region.1
        {
            return Err(outside);
        }
        if out.len() != spec.descriptor_len() || spec.block_len != self.block_len {
            return Err(HogError::InvalidParam {
                field: "descriptor buffer",
                reason: format!(
                    "holds {} values, the window needs {}",
                    out.len(),
                    spec.descriptor_len()
                ),
            });
        }
        let (gx, gy) = (x / self.step.0, y / self.step.1);
        let (sx, sy) = (
            spec.params.block_stride.0 / self.step.0,
            spec.params.block_stride.1 / self.step.1,
        );
        let (nbx, nby) = spec.blocks_per_window;
        let l = self.block_len;
        for bx in 0..nbx {
            for by in 0..nby {
                let block = self
                    .block(gx + bx * sx, gy + by * sy)
                    .ok_or(outside.clone())?;
                let o = (bx * nby + by) * l;
                out[o..o + l].copy_from_slice(block);
            }
        }
        Ok(())
    }
}

/// OpenCV's `BORDER_REFLECT_101` index (`gfedcb|abcdefgh|gfedcba`).
pub(crate) fn reflect101(mut i: isize, n: usize) -> usize {
    let n = n as isize;
    if n <= 1 {
        return 0;
    }
    while i < 0 || i >= n {
        i = if i < 0 { -i } else { 2 * n - 2 - i };
    }
    i as usize
}

// OpenCV's core atan polynomial (degrees), in float as OpenCV evaluates it (constants as published).
#[allow(clippy::excessive_precision)]
mod poly {
    pub(super) const RAD2DEG: f32 = (180.0 / std::f64::consts::PI) as f32;
    pub(super) const P1: f32 = 0.999_787_841_279_480_7_f32 * RAD2DEG;
    pub(super) const P3: f32 = -0.325_808_397_464_097_5_f32 * RAD2DEG;
    pub(super) const P5: f32 = 0.155_578_651_846_328_1_f32 * RAD2DEG;
    pub(super) const P7: f32 = -0.044_326_555_547_921_28_f32 * RAD2DEG;
    pub(super) const DEG2RAD: f32 = (std::f64::consts::PI / 180.0) as f32;
}
use poly::{DEG2RAD, P1, P3, P5, P7};

/// Magnitude and two-bin orientation split of one row of gradients, vectorisable (no branches).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn bin_row_impl(
    dx: &[f32],
    dy: &[f32],
    angle_scale: f32,
    nbins: i32,
    g0: &mut [f32],
    g1: &mut [f32],
    q0: &mut [u32],
    q1: &mut [u32],
) {
    let n = dx
        .len()
        .min(dy.len())
        .min(g0.len())
        .min(g1.len())
        .min(q0.len())
        .min(q1.len());
    for k in 0..n {
        let (x, y) = (dx[k], dy[k]);
        let (ax, ay) = (x.abs(), y.abs());
        let mag = (x * x + y * y).sqrt();
        let c = ax.min(ay) / (ax.max(ay) + f64::EPSILON as f32);
        let c2 = c * c;
        let mut a = (((P7 * c2 + P5) * c2 + P3) * c2 + P1) * c;
        a = if ax < ay { 90.0 - a } else { a };
        a = if x < 0.0 { 180.0 - a } else { a };
        a = if y < 0.0 { 360.0 - a } else { a };
        let t = (a * DEG2RAD) * angle_scale - 0.5;
        let f = t.floor();
        let frac = t - f;
        let mut h = f as i32;
        h = if h < 0 {
            h + nbins
        } else if h >= nbins {
            h - nbins
        } else {
            h
        };
        h = h.clamp(0, nbins - 1);
        let h1 = if h + 1 >= nbins { 0 } else { h + 1 };
        g0[k] = mag * (1.0 - frac);
        g1[k] = mag * frac;
        q0[k] = h as u32;
        q1[k] = h1 as u32;
    }
}
/// A SIMD binning kernel: (dx, dy, angle scale, bins, g0, g1, bin, next bin).
#[cfg(target_arch = "x86_64")]
type BinKernel =
    unsafe fn(&[f32], &[f32], f32, i32, &mut [f32], &mut [f32], &mut [u32], &mut [u32]);

/// Magnitude and two-bin orientation split of one row (explicit AVX-512 or AVX2 when available).
#[allow(clippy::too_many_arguments)]
fn bin_row(
    dx: &[f32],
    dy: &[f32],
    angle_scale: f32,
    nbins: i32,
    g0: &mut [f32],
    g1: &mut [f32],
    q0: &mut [u32],
    q1: &mut [u32],
) {
    let n = dx
        .len()
        .min(dy.len())
        .min(g0.len())
        .min(g1.len())
        .min(q0.len())
        .min(q1.len());
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    {
        // The widest kernel the CPU has, and the pixels per step it handles.
        let kernel: Option<(BinKernel, usize)> = if crate::simd::has_avx512() {
            Some((bin_row_avx512, 16))
        } else if crate::simd::has_avx2() {
            Some((bin_row_avx2, 8))
        } else {
            None
        };
        if let Some((kernel, lanes)) = kernel {
            // SAFETY: the kernel's CPU features are present (checked above); it touches indices < n - n % lanes
            // of slices of length >= n.
            unsafe {
                kernel(
                    &dx[..n],
                    &dy[..n],
                    angle_scale,
                    nbins,
                    &mut g0[..n],
                    &mut g1[..n],
                    &mut q0[..n],
                    &mut q1[..n],
                )
            };
            done = n - n % lanes;
        }
    }
    bin_row_impl(
        &dx[done..n],
        &dy[done..n],
        angle_scale,
        nbins,
        &mut g0[done..n],
        &mut g1[done..n],
        &mut q0[done..n],
        &mut q1[done..n],
    );
}

/// The AVX-512 form of [`bin_row_impl`]'s arithmetic on 16 pixels (same operations, same order).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Bin16 {
    angle_scale: f32,
    nbins: i32,
}

#[cfg(target_arch = "x86_64")]
impl Bin16 {
    fn new(angle_scale: f32, nbins: i32) -> Self {
        Self { angle_scale, nbins }
    }

    /// `(g0, g1, bin, next bin)` of gradients `(x, y)` whose squared magnitude is `m2` (`x * x + y * y`).
    #[inline(always)]
    unsafe fn votes(
        self,
        x: std::arch::x86_64::__m512,
        y: std::arch::x86_64::__m512,
        m2: std::arch::x86_64::__m512,
    ) -> (
        std::arch::x86_64::__m512,
        std::arch::x86_64::__m512,
        std::arch::x86_64::__m512i,
        std::arch::x86_64::__m512i,
    ) {
        // SAFETY: the caller upholds this function's contract (the CPU has the features it is compiled with;
        // the slice bounds below are its documented preconditions), which is all the operations below rely on.
        unsafe {
            use std::arch::x86_64::*;
            let ax = _mm512_abs_ps(x);
            let ay = _mm512_abs_ps(y);
            let mag = _mm512_sqrt_ps(m2);
            let c = _mm512_div_ps(
                _mm512_min_ps(ax, ay),
                _mm512_add_ps(_mm512_max_ps(ax, ay), _mm512_set1_ps(f64::EPSILON as f32)),
            );
            let c2 = _mm512_mul_ps(c, c);
            let mut a = _mm512_add_ps(_mm512_mul_ps(_mm512_set1_ps(P7), c2), _mm512_set1_ps(P5));
            a = _mm512_add_ps(_mm512_mul_ps(a, c2), _mm512_set1_ps(P3));
            a = _mm512_add_ps(_mm512_mul_ps(a, c2), _mm512_set1_ps(P1));
            a = _mm512_mul_ps(a, c);
            let zero = _mm512_setzero_ps();
            a = _mm512_mask_sub_ps(
                a,
                _mm512_cmp_ps_mask::<_CMP_LT_OQ>(ax, ay),
                _mm512_set1_ps(90.0),
                a,
            );
            a = _mm512_mask_sub_ps(
                a,
                _mm512_cmp_ps_mask::<_CMP_LT_OQ>(x, zero),
                _mm512_set1_ps(180.0),
                a,
            );
            a = _mm512_mask_sub_ps(
                a,
                _mm512_cmp_ps_mask::<_CMP_LT_OQ>(y, zero),
                _mm512_set1_ps(360.0),
                a,
            );
            let t = _mm512_sub_ps(
                _mm512_mul_ps(
                    _mm512_mul_ps(a, _mm512_set1_ps(DEG2RAD)),
                    _mm512_set1_ps(self.angle_scale),
                ),
                _mm512_set1_ps(0.5),
            );
            let f = _mm512_roundscale_ps::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(t);
            let frac = _mm512_sub_ps(t, f);
            let nb = _mm512_set1_epi32(self.nbins);
            let izero = _mm512_setzero_si512();
            let mut h = _mm512_cvttps_epi32(f);
            h = _mm512_mask_add_epi32(h, _mm512_cmplt_epi32_mask(h, izero), h, nb);
            h = _mm512_mask_sub_epi32(h, _mm512_cmpge_epi32_mask(h, nb), h, nb);
            h = _mm512_min_epi32(
                _mm512_max_epi32(h, izero),
                _mm512_set1_epi32(self.nbins - 1),
            );
            let h1 = _mm512_add_epi32(h, _mm512_set1_epi32(1));
            let h1 = _mm512_maskz_mov_epi32(_mm512_cmplt_epi32_mask(h1, nb), h1);
            (
                _mm512_mul_ps(mag, _mm512_sub_ps(_mm512_set1_ps(1.0), frac)),
                _mm512_mul_ps(mag, frac),
                h,
                h1,
            )
        }
    }
}

/// [`Bin16`] over a row, whole groups of 16 pixels.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[allow(clippy::too_many_arguments)]
unsafe fn bin_row_avx512(
    dx: &[f32],
    dy: &[f32],
    angle_scale: f32,
    nbins: i32,
    g0: &mut [f32],
    g1: &mut [f32],
    q0: &mut [u32],
    q1: &mut [u32],
) {
    // SAFETY: the caller upholds this function's contract (the CPU has the features it is compiled with;
    // the slice bounds below are its documented preconditions), which is all the operations below rely on.
    unsafe {
        use std::arch::x86_64::*;
        let n16 = dx.len() - dx.len() % 16;
        let k16 = Bin16::new(angle_scale, nbins);
        let mut k = 0;
        while k < n16 {
            let x = _mm512_loadu_ps(dx.as_ptr().add(k));
            let y = _mm512_loadu_ps(dy.as_ptr().add(k));
            let m2 = _mm512_add_ps(_mm512_mul_ps(x, x), _mm512_mul_ps(y, y));
            let (a, b, h, h1) = k16.votes(x, y, m2);
            _mm512_storeu_ps(g0.as_mut_ptr().add(k), a);
            _mm512_storeu_ps(g1.as_mut_ptr().add(k), b);
            _mm512_storeu_si512(q0.as_mut_ptr().add(k) as *mut _, h);
            _mm512_storeu_si512(q1.as_mut_ptr().add(k) as *mut _, h1);
            k += 16;
        }
    }
}

/// The AVX2 form of [`bin_row_impl`] on whole groups of 8 pixels (same operations, same order).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
unsafe fn bin_row_avx2(
    dx: &[f32],
    dy: &[f32],
    angle_scale: f32,
    nbins: i32,
    g0: &mut [f32],
    g1: &mut [f32],
    q0: &mut [u32],
    q1: &mut [u32],
) {
    // SAFETY: the caller upholds this function's contract (the CPU has the features it is compiled with;
    // the slice bounds below are its documented preconditions), which is all the operations below rely on.
    unsafe {
        use std::arch::x86_64::*;
        let n8 = dx.len() - dx.len() % 8;
        let sign = _mm256_set1_ps(-0.0);
        let eps = _mm256_set1_ps(f64::EPSILON as f32);
        let (p1, p3, p5, p7) = (
            _mm256_set1_ps(P1),
            _mm256_set1_ps(P3),
            _mm256_set1_ps(P5),
            _mm256_set1_ps(P7),
        );
        let (c90, c180, c360) = (
            _mm256_set1_ps(90.0),
            _mm256_set1_ps(180.0),
            _mm256_set1_ps(360.0),
        );
        let zero = _mm256_setzero_ps();
        let one = _mm256_set1_ps(1.0);
        let deg2rad = _mm256_set1_ps(DEG2RAD);
        let ascale = _mm256_set1_ps(angle_scale);
        let half = _mm256_set1_ps(0.5);
        let nb = _mm256_set1_epi32(nbins);
        let izero = _mm256_setzero_si256();
        let nbm1 = _mm256_set1_epi32(nbins - 1);
        let mut k = 0;
        while k < n8 {
            let x = _mm256_loadu_ps(dx.as_ptr().add(k));
            let y = _mm256_loadu_ps(dy.as_ptr().add(k));
            let ax = _mm256_andnot_ps(sign, x);
            let ay = _mm256_andnot_ps(sign, y);
            let mag = _mm256_sqrt_ps(_mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y)));
            let c = _mm256_div_ps(
                _mm256_min_ps(ax, ay),
                _mm256_add_ps(_mm256_max_ps(ax, ay), eps),
            );
            let c2 = _mm256_mul_ps(c, c);
            let mut a = _mm256_add_ps(_mm256_mul_ps(p7, c2), p5);
            a = _mm256_add_ps(_mm256_mul_ps(a, c2), p3);
            a = _mm256_add_ps(_mm256_mul_ps(a, c2), p1);
            a = _mm256_mul_ps(a, c);
            a = _mm256_blendv_ps(
                a,
                _mm256_sub_ps(c90, a),
                _mm256_cmp_ps::<_CMP_LT_OQ>(ax, ay),
            );
            a = _mm256_blendv_ps(
                a,
                _mm256_sub_ps(c180, a),
                _mm256_cmp_ps::<_CMP_LT_OQ>(x, zero),
            );
            a = _mm256_blendv_ps(
                a,
                _mm256_sub_ps(c360, a),
                _mm256_cmp_ps::<_CMP_LT_OQ>(y, zero),
            );
            let t = _mm256_sub_ps(_mm256_mul_ps(_mm256_mul_ps(a, deg2rad), ascale), half);
            let f = _mm256_floor_ps(t);
            let frac = _mm256_sub_ps(t, f);
            let mut h = _mm256_cvttps_epi32(f);
            h = _mm256_add_epi32(h, _mm256_and_si256(_mm256_cmpgt_epi32(izero, h), nb));
            h = _mm256_sub_epi32(h, _mm256_andnot_si256(_mm256_cmpgt_epi32(nb, h), nb));
            h = _mm256_min_epi32(_mm256_max_epi32(h, izero), nbm1);
            let h1 = _mm256_add_epi32(h, _mm256_set1_epi32(1));
            let h1 = _mm256_and_si256(h1, _mm256_cmpgt_epi32(nb, h1));
            _mm256_storeu_ps(
                g0.as_mut_ptr().add(k),
                _mm256_mul_ps(mag, _mm256_sub_ps(one, frac)),
            );
            _mm256_storeu_ps(g1.as_mut_ptr().add(k), _mm256_mul_ps(mag, frac));
            _mm256_storeu_si256(q0.as_mut_ptr().add(k) as *mut __m256i, h);
            _mm256_storeu_si256(q1.as_mut_ptr().add(k) as *mut __m256i, h1);
            k += 8;
        }
    }
}

/// Per pixel of a colour row keep the (dx, dy) of the channel with the largest squared magnitude, with
/// OpenCV's tie rules: its SIMD path (columns below `simd_end`) lets B win ties, its scalar tail lets R win.
/// `d` holds dx then dy for channels R, G, B (6 slices).
#[inline(always)]
fn select_rgb_impl(d: &mut [Vec<f32>; 6], from: usize, simd_end: usize) {
    let [rx, ry, gx, gy, bx, by] = d;
    let n = rx
        .len()
        .min(ry.len())
        .min(gx.len())
        .min(gy.len())
        .min(bx.len())
        .min(by.len());
    for k in from..n {
        let mr = rx[k] * rx[k] + ry[k] * ry[k];
        let mg = gx[k] * gx[k] + gy[k] * gy[k];
        let mb = bx[k] * bx[k] + by[k] * by[k];
        let (x, y);
        if k < simd_end {
            let r_wins = mr > mg;
            let (cx, cy, cm) = if r_wins {
                (rx[k], ry[k], mr)
            } else {
                (gx[k], gy[k], mg)
            };
            let top = cm > mb;
            x = if top { cx } else { bx[k] };
            y = if top { cy } else { by[k] };
        } else {
            let (mut cx, mut cy, mut cm) = (rx[k], ry[k], mr);
            if mg > cm {
                (cx, cy, cm) = (gx[k], gy[k], mg);
            }
            if mb > cm {
                (cx, cy) = (bx[k], by[k]);
            }
            x = cx;
            y = cy;
        }
        rx[k] = x;
        ry[k] = y;
    }
}
dispatch!(fn select_rgb(d: &mut [Vec<f32>; 6], from: usize, simd_end: usize) -> () = select_rgb_impl);

/// Horizontal pass for one row: every pixel adds its two weighted orientation votes to each (block column,
/// cell column) histogram it belongs to. `starts`/`entries` are CSR: pixel `x` owns
/// `entries[starts[x]..starts[x + 1]]`, each `(offset of that cell histogram in h, weight)`.
///
/// Cell histograms have one spare bin (`nbins + 1` slots) so the second vote always lands right after the
/// first (the wrap-around vote goes to the spare slot and is folded into bin 0 afterwards): one 2-lane
/// read-modify-write per tap instead of two. Pixels are visited with stride `step` (all offsets 0 of every
/// block column, then all offsets 1, ...), so consecutive updates never hit the same histogram and do not
/// wait on each other's stores.
#[allow(clippy::too_many_arguments)]
fn scatter_row(votes: &Votes, step: usize, g0: &[f32], g1: &[f32], q0: &[u32], h: &mut [f32]) {
    let (starts, entries, nbins) = (&votes.starts[..], &votes.entries[..], votes.nbins);
    let n = g0
        .len()
        .min(g1.len())
        .min(q0.len())
        .min(starts.len().saturating_sub(1));
    h.fill(0.0);
    // The vote table was checked once when built (`Votes::new`); per row only the bins and `h` need checking.
    let ok = h.len() == votes.hlen && q0[..n].iter().all(|&b| (b as usize) < nbins);
    if !ok || step == 0 {
        return;
    }
    #[cfg(target_arch = "x86_64")]
    // SAFETY: every write is at `off + b0` and `off + b0 + 1` with off + nbins < hlen and b0 < nbins
    // (checked by `Votes::new` and above), inside `h`; CSR ranges are ordered and inside `entries` (`Votes::new`).
    unsafe {
        use std::arch::x86_64::*;
        let base = h.as_mut_ptr();
        for u in 0..step.min(n) {
            for x in (u..n).step_by(step) {
                let ab = _mm_setr_ps(*g0.get_unchecked(x), *g1.get_unchecked(x), 0.0, 0.0);
                let dst = base.add(*q0.get_unchecked(x) as usize);
                let (s, e) = (
                    *starts.get_unchecked(x) as usize,
                    *starts.get_unchecked(x + 1) as usize,
                );
                for &(off, w) in entries.get_unchecked(s..e) {
                    let p = dst.add(off as usize) as *mut f64;
                    let cur = _mm_castpd_ps(_mm_load_sd(p));
                    _mm_store_sd(
                        p,
                        _mm_castps_pd(_mm_add_ps(cur, _mm_mul_ps(ab, _mm_set1_ps(w)))),
                    );
                }
            }
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    for u in 0..step.min(n) {
        for x in (u..n).step_by(step) {
            let (a0, a1, b0) = (g0[x], g1[x], q0[x] as usize);
            for &(off, w) in &entries[starts[x] as usize..starts[x + 1] as usize] {
                let o = off as usize + b0;
                h[o] += a0 * w;
                h[o + 1] += a1 * w;
            }
        }
    }
    for cell in h.chunks_exact_mut(nbins + 1) {
        cell[0] += cell[nbins];
        cell[nbins] = 0.0;
    }
}

/// The horizontal weights regrouped by pixel phase, for the AVX-512 horizontal pass: pixel `x = g * step + r`
/// belongs to block columns `g - k` (`k < bw / step`) at in-block offset `k * step + r`, and adds `w[r][a]` times
/// its vote to accumulator `a = k * ncx + c` (cell column `c` of block column `g - k`).
struct Phases {
    step: usize,
    /// Blocks a pixel belongs to (`bw / step`).
    m: usize,
    ncx: usize,
    w: Vec<[f32; 4]>,
    /// OpenCV's default geometry (16-pixel blocks of 8-pixel cells, step 8): in the first half of a group the
    /// second cell of the first block gets no weight, in the second half the first cell of the second block.
    tent8: bool,
}

impl Phases {
    /// `None` when the geometry does not fit the kernel (block width not a multiple of the step, more than four
    /// block phases or cell columns than two, more than 15 bins) or the CPU lacks AVX-512: the scatter pass handles those.
    fn new(spec: &HogSpec, step: usize) -> Option<Self> {
        let bw = spec.params.block.0;
        let ncx = spec.ncells.0;
        let nbins = spec.params.nbins;
        if !crate::simd::has_avx512()
            || step == 0
            || !bw.is_multiple_of(step)
            || bw / step > 2
            || ncx > 2
            || nbins + 1 > 16
        {
            return None;
        }
        let mut w = vec![[0f32; 4]; step];
        for &(t, c, wt) in &spec.taps_x {
            w[t % step][(t / step) * ncx + c] += wt;
        }
        let tent8 = step == 8
            && bw == 16
            && ncx == 2
            && w.iter()
                .enumerate()
                .all(|(r, wr)| if r < 4 { wr[1] == 0.0 } else { wr[2] == 0.0 });
        Some(Self {
            step,
            m: bw / step,
            ncx,
            w,
            tent8,
        })
    }
}

/// Horizontal pass for one row without scatter: each pixel's two-bin vote becomes a 16-lane vector (bins in
/// lanes, spare bin `nbins` for the wrap) and is multiply-added into one register accumulator per
/// (block phase, cell column); after each group of `step` pixels the accumulators are folded (spare lane into
/// bin 0) and written to, or added into, their block columns' histograms. Every histogram of `h` is written.
fn hsum_row(
    ph: &Phases,
    nbx: usize,
    nbins: usize,
    g0: &[f32],
    g1: &[f32],
    q0: &[u32],
    h: &mut [f32],
) {
    let n = g0.len().min(g1.len()).min(q0.len());
    let cell = nbins + 1;
    let ok = h.len() == nbx * ph.ncx * cell
        && n >= (nbx - 1) * ph.step + ph.m * ph.step
        && q0[..n].iter().all(|&b| (b as usize) < nbins)
        && ph.w.len() == ph.step;
    if !ok {
        h.fill(0.0);
        return;
    }
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `Phases::new` checked AVX-512F; bins are < nbins <= 15 (checked above) so the two vote lanes are
    // inside the 16-lane vector; pixel indices are < n; each histogram store starts at `(bx * ncx + c) * cell`
    // with bx < nbx, c < ncx and covers 16 floats where those fit in `h` (length checked above), else `cell`.
    unsafe {
        hsum_row_avx512(ph, nbx, nbins, &g0[..n], &g1[..n], &q0[..n], h)
    };
}

/// Picks the kernel specialised for the phase count and cell columns (accumulators stay in registers).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn hsum_row_avx512(
    ph: &Phases,
    nbx: usize,
    nbins: usize,
    g0: &[f32],
    g1: &[f32],
    q0: &[u32],
    h: &mut [f32],
) {
    // SAFETY: the caller upholds this function's contract (the CPU has the features it is compiled with;
    // the slice bounds below are its documented preconditions), which is all the operations below rely on.
    unsafe {
        if ph.tent8 && g0.len().is_multiple_of(8) {
            return hsum_row_tent8(ph, nbx, nbins, g0, g1, q0, h);
        }
        match (ph.m, ph.ncx) {
            (1, 1) => hsum_row_k::<1, 1>(ph, nbx, nbins, g0, g1, q0, h),
            (1, _) => hsum_row_k::<1, 2>(ph, nbx, nbins, g0, g1, q0, h),
            (_, 1) => hsum_row_k::<2, 1>(ph, nbx, nbins, g0, g1, q0, h),
            _ => hsum_row_k::<2, 2>(ph, nbx, nbins, g0, g1, q0, h),
        }
    }
}

/// Writes one cell histogram of the horizontal pass at `o` in the row `hp[..hlen]`: the spare lane (the
/// wrap-around vote) folded into bin 0 and cleared. Histograms are written in address order, so a full 16-lane
/// store's extra lanes land on the following histograms and are overwritten by their own stores; a store that
/// would pass the row's end is masked (masked stores are slow, and past the row another thread writes).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
unsafe fn store_cell(
    hp: *mut f32,
    hlen: usize,
    o: usize,
    nbins: usize,
    a: std::arch::x86_64::__m512,
) {
    // SAFETY: the caller upholds this function's contract (the CPU has the features it is compiled with;
    // the slice bounds below are its documented preconditions), which is all the operations below rely on.
    unsafe {
        use std::arch::x86_64::*;
        let keep_bins = ((1u32 << nbins) - 1) as __mmask16;
        let wrapped = _mm512_maskz_permutexvar_ps(1, _mm512_set1_epi32(nbins as i32), a);
        let a = _mm512_maskz_add_ps(keep_bins, a, wrapped);
        if o + 16 > hlen {
            _mm512_mask_storeu_ps(hp.add(o), ((1u32 << (nbins + 1)) - 1) as __mmask16, a);
        } else {
            _mm512_storeu_ps(hp.add(o), a);
        }
    }
}

/// [`hsum_row_k`] for OpenCV's default geometry with its zero taps left out: three multiply-adds per pixel
/// instead of four (the multiply-adds are this pass's limit). `g0.len()` is a multiple of 8.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn hsum_row_tent8(
    ph: &Phases,
    nbx: usize,
    nbins: usize,
    g0: &[f32],
    g1: &[f32],
    q0: &[u32],
    h: &mut [f32],
) {
    // SAFETY: the caller upholds this function's contract (the CPU has the features it is compiled with;
    // the slice bounds below are its documented preconditions), which is all the operations below rely on.
    unsafe {
        use std::arch::x86_64::*;
        let cell = nbins + 1;
        let hp = h.as_mut_ptr();
        let hlen = h.len();
        let (g0p, g1p, wp) = (g0.as_ptr(), g1.as_ptr(), ph.w.as_ptr());
        let vote = |x: usize| {
            let m0 = (1u32 << *q0.get_unchecked(x)) as __mmask16;
            let v = _mm512_maskz_broadcastss_ps(m0, _mm_load_ss(g0p.add(x)));
            _mm512_mask_broadcastss_ps(v, m0 << 1, _mm_load_ss(g1p.add(x)))
        };
        let mut carry = [_mm512_setzero_ps(); 2];
        for g in 0..nbx + 1 {
            // a: first block (cells 0, 1), b: second block (cells 0, 1).
            let (mut a0, mut a1, mut b0, mut b1) = (
                _mm512_setzero_ps(),
                _mm512_setzero_ps(),
                _mm512_setzero_ps(),
                _mm512_setzero_ps(),
            );
            let x0 = g * 8;
            for r in 0..4 {
                let v = vote(x0 + r);
                let w = &*wp.add(r);
                a0 = _mm512_fmadd_ps(v, _mm512_set1_ps(w[0]), a0);
                b0 = _mm512_fmadd_ps(v, _mm512_set1_ps(w[2]), b0);
                b1 = _mm512_fmadd_ps(v, _mm512_set1_ps(w[3]), b1);
            }
            for r in 4..8 {
                let v = vote(x0 + r);
                let w = &*wp.add(r);
                a0 = _mm512_fmadd_ps(v, _mm512_set1_ps(w[0]), a0);
                a1 = _mm512_fmadd_ps(v, _mm512_set1_ps(w[1]), a1);
                b1 = _mm512_fmadd_ps(v, _mm512_set1_ps(w[3]), b1);
            }
            let done = [_mm512_add_ps(carry[0], b0), _mm512_add_ps(carry[1], b1)];
            carry = [a0, a1];
            let Some(bx) = g.checked_sub(1) else {
                continue;
            };
            for (c, a) in done.into_iter().enumerate() {
                store_cell(hp, hlen, (bx * 2 + c) * cell, nbins, a);
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn hsum_row_k<const M: usize, const NCX: usize>(
    ph: &Phases,
    nbx: usize,
    nbins: usize,
    g0: &[f32],
    g1: &[f32],
    q0: &[u32],
    h: &mut [f32],
) {
    // SAFETY: the caller upholds this function's contract (the CPU has the features it is compiled with;
    // the slice bounds below are its documented preconditions), which is all the operations below rely on.
    unsafe {
        use std::arch::x86_64::*;
        let n = g0.len();
        let step = ph.step;
        let cell = nbins + 1;
        let hp = h.as_mut_ptr();
        let hlen = h.len();
        let (g0p, g1p, wp) = (g0.as_ptr(), g1.as_ptr(), ph.w.as_ptr());
        let groups = (nbx - 1) + M;
        let mut carry = [_mm512_setzero_ps(); NCX];
        for g in 0..groups {
            let mut acc0 = [_mm512_setzero_ps(); NCX];
            let mut acc1 = [_mm512_setzero_ps(); NCX];
            let x0 = g * step;
            let r_end = step.min(n - x0);
            for r in 0..r_end {
                let x = x0 + r;
                let m0 = (1u32 << *q0.get_unchecked(x)) as __mmask16;
                let v = _mm512_maskz_broadcastss_ps(m0, _mm_load_ss(g0p.add(x)));
                let v = _mm512_mask_broadcastss_ps(v, m0 << 1, _mm_load_ss(g1p.add(x)));
                let w = &*wp.add(r);
                for c in 0..NCX {
                    acc0[c] = _mm512_fmadd_ps(v, _mm512_set1_ps(w[c]), acc0[c]);
                    if M == 2 {
                        acc1[c] = _mm512_fmadd_ps(v, _mm512_set1_ps(w[NCX + c]), acc1[c]);
                    }
                }
            }
            // Block column g - 1 is complete once group g is in: its first half (carried) plus this group's
            // second-phase part. Summing in registers avoids reading back a masked store (those do not forward).
            let bx = if M == 1 { Some(g) } else { g.checked_sub(1) };
            let bx = bx.filter(|&b| b < nbx);
            for c in 0..NCX {
                let a = if M == 1 {
                    acc0[c]
                } else {
                    let done = _mm512_add_ps(carry[c], acc1[c]);
                    carry[c] = acc0[c];
                    done
                };
                if let Some(bx) = bx {
                    store_cell(hp, hlen, (bx * NCX + c) * cell, nbins, a);
                }
            }
        }
    }
}

/// `acc += w * row`, vectorised.
#[inline(always)]
fn axpy_impl(acc: &mut [f32], w: f32, row: &[f32]) {
    for (a, r) in acc.iter_mut().zip(row) {
        *a += w * r;
    }
}
dispatch!(fn axpy(acc: &mut [f32], w: f32, row: &[f32]) -> () = axpy_impl);

/// OpenCV's L2-Hys: scale by 1/(|h| + 0.1 * len), clip at `thr`, renormalise by 1/(|h| + 1e-3).
#[inline(always)]
pub(crate) fn l2hys(h: &mut [f32], thr: f32) {
    let eps = 0.1 * h.len() as f32;
    let mut s = [0f32; 4];
    for c in h.chunks(4) {
        for (i, v) in c.iter().enumerate() {
            s[i] += v * v;
        }
    }
    let scale = 1.0 / (((s[0] + s[1]) + (s[2] + s[3])).sqrt() + eps);
    let mut s = [0f32; 4];
    for c in h.chunks_mut(4) {
        for (i, v) in c.iter_mut().enumerate() {
            *v = (*v * scale).min(thr);
            s[i] += *v * *v;
        }
    }
    let scale = 1.0 / (((s[0] + s[1]) + (s[2] + s[3])).sqrt() + 1e-3);
    for v in h.iter_mut() {
        *v *= scale;
    }
}

/// Block `bx`'s cells from the vertical sums (`ncy` rows of `hlen`), in OpenCV's in-block order.
#[inline(always)]
fn gather_block_impl(
    acc: &[f32],
    hlen: usize,
    bx: usize,
    ncx: usize,
    ncy: usize,
    nbins: usize,
    block: &mut [f32],
) {
    for cx in 0..ncx {
        for cy in 0..ncy {
            let src = cy * hlen + (bx * ncx + cx) * (nbins + 1);
            let dst = (cx * ncy + cy) * nbins;
            block[dst..dst + nbins].copy_from_slice(&acc[src..src + nbins]);
        }
    }
}
dispatch!(fn gather_block(acc: &[f32], hlen: usize, bx: usize, ncx: usize, ncy: usize, nbins: usize, block: &mut [f32]) -> () = gather_block_impl);

/// Gathers block `bx` from the vertical sums and applies [`l2hys`] in registers, one 16-lane register per cell
/// (AVX-512, at most four cells of at most 16 bins). Returns false (nothing written) where that does not apply.
/// Reading the cells straight from the sums avoids copying them first: a masked load of just-copied values
/// would wait for the copy's stores.
#[allow(clippy::too_many_arguments)]
fn normalise_block_fast(
    acc: &[f32],
    hlen: usize,
    bx: usize,
    ncx: usize,
    ncy: usize,
    nbins: usize,
    thr: f32,
    block: &mut [f32],
) -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        let cells = ncx * ncy;
        let fits = cells <= 4
            && nbins <= 16
            && block.len() == cells * nbins
            && acc.len() >= ncy * hlen
            && (bx + 1) * ncx * (nbins + 1) <= hlen;
        if fits && crate::simd::has_avx512() {
            // SAFETY: AVX-512 F present (checked); every masked load reads `nbins` values of one cell inside
            // `acc` (cell ranges checked above); stores write 16 values where they fit in `block`, else `nbins`.
            unsafe { normalise_block_avx512(acc, hlen, bx, ncx, ncy, nbins, thr, block) };
            return true;
        }
    }
    let _ = (acc, hlen, bx, ncx, ncy, nbins, thr, block);
    false
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[allow(clippy::too_many_arguments)]
unsafe fn normalise_block_avx512(
    acc: &[f32],
    hlen: usize,
    bx: usize,
    ncx: usize,
    ncy: usize,
    nbins: usize,
    thr: f32,
    block: &mut [f32],
) {
    // SAFETY: the caller upholds this function's contract (the CPU has the features it is compiled with;
    // the slice bounds below are its documented preconditions), which is all the operations below rely on.
    unsafe {
        use std::arch::x86_64::*;
        let m: __mmask16 = ((1u32 << nbins) - 1) as __mmask16;
        let cells = ncx * ncy;
        let mut v = [_mm512_setzero_ps(); 4];
        let mut ss = _mm512_setzero_ps();
        for cx in 0..ncx {
            for cy in 0..ncy {
                let k = cx * ncy + cy;
                let src = cy * hlen + (bx * ncx + cx) * (nbins + 1);
                v[k] = _mm512_maskz_loadu_ps(m, acc.as_ptr().add(src));
                ss = _mm512_fmadd_ps(v[k], v[k], ss);
            }
        }
        let len = (cells * nbins) as f32;
        let scale = _mm512_set1_ps(1.0 / (_mm512_reduce_add_ps(ss).sqrt() + 0.1 * len));
        let t = _mm512_set1_ps(thr);
        let mut ss = _mm512_setzero_ps();
        for x in v.iter_mut().take(cells) {
            *x = _mm512_min_ps(_mm512_mul_ps(*x, scale), t);
            ss = _mm512_fmadd_ps(*x, *x, ss);
        }
        let scale = _mm512_set1_ps(1.0 / (_mm512_reduce_add_ps(ss).sqrt() + 1e-3));
        // Cells in address order: a full store's extra lanes are overwritten by the following cells' own stores;
        // a store that would pass the block's end is masked.
        for (k, x) in v.iter().enumerate().take(cells) {
            let p = block.as_mut_ptr().add(k * nbins);
            if k * nbins + 16 > block.len() {
                _mm512_mask_storeu_ps(p, m, _mm512_mul_ps(*x, scale));
            } else {
                _mm512_storeu_ps(p, _mm512_mul_ps(*x, scale));
            }
        }
    }
}

/// [`l2hys`] on one block, in three masked 16-lane registers when AVX-512 is there (blocks up to 48 values).
fn l2hys_block(h: &mut [f32], thr: f32) {
    #[cfg(target_arch = "x86_64")]
    {
        if h.len() <= 48 && crate::simd::has_avx512() {
            // SAFETY: AVX-512 F present (checked); the masked loads and stores touch only lanes < h.len().
            unsafe { l2hys_avx512(h, thr) };
            return;
        }
    }
    l2hys(h, thr)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn l2hys_avx512(h: &mut [f32], thr: f32) {
    // SAFETY: the caller upholds this function's contract (the CPU has the features it is compiled with;
    // the slice bounds below are its documented preconditions), which is all the operations below rely on.
    unsafe {
        use std::arch::x86_64::*;
        let n = h.len();
        let p = h.as_mut_ptr();
        let mask = |i: usize| -> __mmask16 {
            let k = n.saturating_sub(16 * i).min(16);
            ((1u32 << k) - 1) as __mmask16
        };
        let (m0, m1, m2) = (mask(0), mask(1), mask(2));
        let v0 = _mm512_maskz_loadu_ps(m0, p);
        let v1 = _mm512_maskz_loadu_ps(m1, p.add(16.min(n)));
        let v2 = _mm512_maskz_loadu_ps(m2, p.add(32.min(n)));
        let sq = |a: __m512, b: __m512, c: __m512| {
            _mm512_reduce_add_ps(_mm512_fmadd_ps(
                c,
                c,
                _mm512_fmadd_ps(b, b, _mm512_mul_ps(a, a)),
            ))
        };
        let scale = _mm512_set1_ps(1.0 / (sq(v0, v1, v2).sqrt() + 0.1 * n as f32));
        let t = _mm512_set1_ps(thr);
        let v0 = _mm512_min_ps(_mm512_mul_ps(v0, scale), t);
        let v1 = _mm512_min_ps(_mm512_mul_ps(v1, scale), t);
        let v2 = _mm512_min_ps(_mm512_mul_ps(v2, scale), t);
        let scale = _mm512_set1_ps(1.0 / (sq(v0, v1, v2).sqrt() + 1e-3));
        _mm512_mask_storeu_ps(p, m0, _mm512_mul_ps(v0, scale));
        _mm512_mask_storeu_ps(p.add(16.min(n)), m1, _mm512_mul_ps(v1, scale));
        _mm512_mask_storeu_ps(p.add(32.min(n)), m2, _mm512_mul_ps(v2, scale));
    }
}

/// The gamma-corrected source rows above, at and below the current one (`nch` planes each).
type RowsAround<'a> = (&'a [Vec<f32>], &'a [Vec<f32>], &'a [Vec<f32>]);

/// Gradients, colour channel choice and two-bin votes of one row from the gamma-corrected rows above, at and below
/// (`nch` planes each). With AVX-512 the three steps run fused on 16 pixels at a time (no intermediate rows); the
/// rest of the row, and CPUs without it, go through [`diff`], [`select_rgb`] and [`bin_row`].
#[allow(clippy::too_many_arguments)]
fn grad_bin_row(
    (prev, cur, next): RowsAround<'_>,
    simd_end: usize,
    angle_scale: f32,
    nbins: i32,
    d: &mut [Vec<f32>; 6],
    g0: &mut [f32],
    g1: &mut [f32],
    q0: &mut [u32],
    q1: &mut [u32],
) {
    let nch = cur.len();
    let w = g0.len().min(g1.len()).min(q0.len()).min(q1.len());
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    {
        let rows_ok = (nch == 1 || nch == 3)
            && prev.len() == nch
            && next.len() == nch
            && [prev, cur, next]
                .iter()
                .all(|r| r.iter().all(|p| p.len() >= w + 2));
        if rows_ok && crate::simd::has_avx512() {
            // OpenCV's tie rule for colour changes at `simd_end`: fuse only before it.
            let end = if nch == 3 { w.min(simd_end) } else { w };
            let n16 = end - end % 16;
            // SAFETY: AVX-512 F present (checked); pixel k < n16 <= w reads planes at k..k + 18 <= w + 2 (lengths
            // checked above) and writes outputs at k < w.
            unsafe { grad_bin_avx512((prev, cur, next), n16, angle_scale, nbins, g0, g1, q0, q1) };
            done = n16;
        }
    }
    if done >= w {
        return;
    }
    for c in 0..nch.min(3) {
        let [dx, dy] = &mut d[2 * c..2 * c + 2] else {
            continue;
        };
        diff(
            &prev[c][done..],
            &cur[c][done..],
            &next[c][done..],
            &mut dx[done..],
            &mut dy[done..],
        );
    }
    if nch == 3 {
        select_rgb(d, done, simd_end);
    }
    bin_row(
        &d[0][done..w],
        &d[1][done..w],
        angle_scale,
        nbins,
        &mut g0[done..w],
        &mut g1[done..w],
        &mut q0[done..w],
        &mut q1[done..w],
    );
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[allow(clippy::too_many_arguments)]
unsafe fn grad_bin_avx512(
    (prev, cur, next): RowsAround<'_>,
    n16: usize,
    angle_scale: f32,
    nbins: i32,
    g0: &mut [f32],
    g1: &mut [f32],
    q0: &mut [u32],
    q1: &mut [u32],
) {
    // SAFETY: the caller upholds this function's contract (the CPU has the features it is compiled with;
    // the slice bounds below are its documented preconditions), which is all the operations below rely on.
    unsafe {
        use std::arch::x86_64::*;
        let nch = cur.len();
        let k16 = Bin16::new(angle_scale, nbins);
        let grad = |c: usize, k: usize| {
            let (p, q, n) = (prev[c].as_ptr(), cur[c].as_ptr(), next[c].as_ptr());
            let dx = _mm512_sub_ps(_mm512_loadu_ps(q.add(k + 2)), _mm512_loadu_ps(q.add(k)));
            let dy = _mm512_sub_ps(_mm512_loadu_ps(n.add(k + 1)), _mm512_loadu_ps(p.add(k + 1)));
            let m = _mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy));
            (dx, dy, m)
        };
        let mut k = 0;
        while k < n16 {
            let (mut x, mut y, mut m) = grad(0, k);
            if nch == 3 {
                // OpenCV's SIMD rule: R against G (G wins ties), the winner against B (B wins ties).
                let (gx, gy, gm) = grad(1, k);
                let (bx, by, bm) = grad(2, k);
                let r_wins = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(m, gm);
                x = _mm512_mask_blend_ps(r_wins, gx, x);
                y = _mm512_mask_blend_ps(r_wins, gy, y);
                m = _mm512_mask_blend_ps(r_wins, gm, m);
                let top = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(m, bm);
                x = _mm512_mask_blend_ps(top, bx, x);
                y = _mm512_mask_blend_ps(top, by, y);
                m = _mm512_mask_blend_ps(top, bm, m);
            }
            let (a, b, h, h1) = k16.votes(x, y, m);
            _mm512_storeu_ps(g0.as_mut_ptr().add(k), a);
            _mm512_storeu_ps(g1.as_mut_ptr().add(k), b);
            _mm512_storeu_si512(q0.as_mut_ptr().add(k) as *mut _, h);
            _mm512_storeu_si512(q1.as_mut_ptr().add(k) as *mut _, h1);
            k += 16;
        }
    }
}

/// Per-row-chunk scratch for the gradient stage: LUT'd source rows (a ring of 3 per channel) and per-pixel votes.
struct RowScratch {
    ring: Vec<Vec<f32>>,
    ring_y: [isize; 3],
    d: [Vec<f32>; 6],
    g0: Vec<f32>,
    g1: Vec<f32>,
    q0: Vec<u32>,
    q1: Vec<u32>,
}

impl RowScratch {
    fn new(w: usize, nch: usize) -> Self {
        Self {
            ring: vec![vec![0f32; w + 2]; 3 * nch],
            ring_y: [isize::MIN; 3],
            d: std::array::from_fn(|_| vec![0f32; w]),
            g0: vec![0f32; w],
            g1: vec![0f32; w],
            q0: vec![0u32; w],
            q1: vec![0u32; w],
        }
    }
}

/// `out[c][k] = lut[row[xm[k] * nch + c]]`: one source row through the gamma table, once. `xm` is the
/// identity plus `first` on `inner` (the interior, no reflection), where the index load is skipped.
#[inline(always)]
fn lut_row(
    lut: &[f32; 256],
    row: &[u8],
    xm: &[usize],
    inner: (usize, usize, usize),
    nch: usize,
    out: &mut [Vec<f32>],
) {
    let (k0, k1, first) = inner;
    let w = xm.len();
    let put = |k: usize, x: usize, out: &mut [Vec<f32>]| {
        for (c, plane) in out.iter_mut().enumerate().take(nch) {
            plane[k] = lut[row[x * nch + c] as usize];
        }
    };
    for k in (0..k0.min(w)).chain(k1.min(w)..w) {
        put(k, xm[k], out);
    }
    if k1 <= w && k0 < k1 && (first + (k1 - k0)) * nch <= row.len() {
        let src = &row[first * nch..(first + (k1 - k0)) * nch];
        // The table is sqrt or identity (`HogParams::validate`): computing it vectorises, looking it up does not.
        let sqrt = lut[4] == 2.0;
        if nch == 3 {
            if let [p0, p1, p2] = out {
                planes_rgb(src, sqrt, &mut p0[k0..k1], &mut p1[k0..k1], &mut p2[k0..k1]);
            }
        } else if let Some(p0) = out.first_mut() {
            plane_gray(src, sqrt, &mut p0[k0..k1]);
        }
    }
}

/// Interleaved R,G,B bytes to three float planes, through sqrt (gamma correction) or as they are.
#[inline(always)]
fn planes_rgb_impl(src: &[u8], sqrt: bool, p0: &mut [f32], p1: &mut [f32], p2: &mut [f32]) {
    let it = src.chunks_exact(3).zip(p0).zip(p1).zip(p2);
    if sqrt {
        for (((px, a), b), c) in it {
            *a = (px[0] as f32).sqrt();
            *b = (px[1] as f32).sqrt();
            *c = (px[2] as f32).sqrt();
        }
    } else {
        for (((px, a), b), c) in it {
            *a = px[0] as f32;
            *b = px[1] as f32;
            *c = px[2] as f32;
        }
    }
}
dispatch!(fn planes_rgb(src: &[u8], sqrt: bool, p0: &mut [f32], p1: &mut [f32], p2: &mut [f32]) -> () = planes_rgb_impl);

/// Grey bytes to a float plane, through sqrt (gamma correction) or as they are.
#[inline(always)]
fn plane_gray_impl(src: &[u8], sqrt: bool, p0: &mut [f32]) {
    if sqrt {
        for (a, &v) in p0.iter_mut().zip(src) {
            *a = (v as f32).sqrt();
        }
    } else {
        for (a, &v) in p0.iter_mut().zip(src) {
            *a = v as f32;
        }
    }
}
dispatch!(fn plane_gray(src: &[u8], sqrt: bool, p0: &mut [f32]) -> () = plane_gray_impl);

/// The longest run of `xm` that is the identity shifted: `(k0, k1, xm[k0])`.
fn inner_run(xm: &[usize]) -> (usize, usize, usize) {
    let mut best = (0, 0, 0);
    let mut k = 0;
    while k < xm.len() {
        let mut e = k + 1;
        while e < xm.len() && xm[e] == xm[e - 1] + 1 {
            e += 1;
        }
        if e - k > best.1 - best.0 {
            best = (k, e, xm[k]);
        }
        k = e;
    }
    best
}

/// Central differences of one channel: `dx[k] = cur[k+2] - cur[k]`, `dy[k] = next[k+1] - prev[k+1]`.
#[inline(always)]
fn diff_impl(prev: &[f32], cur: &[f32], next: &[f32], dx: &mut [f32], dy: &mut [f32]) {
    let n = dx
        .len()
        .min(dy.len())
        .min(cur.len().saturating_sub(2))
        .min(prev.len().saturating_sub(1))
        .min(next.len().saturating_sub(1));
    let (c0, c2) = (&cur[..n], &cur[2..n + 2]);
    let (p1, n1) = (&prev[1..n + 1], &next[1..n + 1]);
    for k in 0..n {
        dx[k] = c2[k] - c0[k];
        dy[k] = n1[k] - p1[k];
    }
}
dispatch!(fn diff(prev: &[f32], cur: &[f32], next: &[f32], dx: &mut [f32], dy: &mut [f32]) -> () = diff_impl);

/// A checked vote table: `starts` has one range per pixel, ordered, inside `entries`, and every entry's
/// histogram (with its spare bin) lies inside a row of `hlen` values. `scatter_row` relies on this.
struct Votes {
    starts: Vec<u32>,
    entries: Vec<(u32, f32)>,
    nbins: usize,
    hlen: usize,
}

impl Votes {
    fn new(starts: Vec<u32>, entries: Vec<(u32, f32)>, nbins: usize, hlen: usize) -> Option<Self> {
        let ok = !starts.is_empty()
            && entries.iter().all(|&(o, _)| o as usize + nbins < hlen)
            && starts
                .windows(2)
                .all(|w| w[0] <= w[1] && w[1] as usize <= entries.len());
        ok.then_some(Self {
            starts,
            entries,
            nbins,
            hlen,
        })
    }
}

/// CSR vote targets of every region column: which (block column, cell column) histograms pixel x feeds.
fn column_taps(
    spec: &HogSpec,
    width: usize,
    step_x: usize,
    nbx: usize,
) -> (Vec<u32>, Vec<(u32, f32)>) {
    let nbins = spec.params.nbins;
    let ncx = spec.ncells.0;
    let bw = spec.params.block.0;
    let mut starts = Vec::with_capacity(width + 1);
    let mut entries = Vec::new();
    for x in 0..width {
        starts.push(entries.len() as u32);
        // Block columns bx with bx*step <= x < bx*step + bw.
        let hi = (x / step_x).min(nbx.saturating_sub(1));
        let lo = (x + 1).saturating_sub(bw).div_ceil(step_x);
        for bx in lo..=hi {
            let j = x - bx * step_x;
            if j >= bw {
                continue;
            }
            for &(t, c, w) in &spec.taps_x {
                if t == j {
                    entries.push((((bx * ncx + c) * (nbins + 1)) as u32, w));
                }
            }
        }
    }
    starts.push(entries.len() as u32);
    (starts, entries)
}

const ROWS_PER_TASK: usize = 8;

thread_local! {
    static HBUF: std::cell::RefCell<Vec<f32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Computes the block map of `region` of a `width x height` image.
pub(crate) fn block_map(
    spec: &HogSpec,
    src: Src<'_>,
    width: usize,
    height: usize,
    region: Region,
    step: (usize, usize),
) -> Result<BlockMap> {
    let (bw, bh) = spec.params.block;
    if region.w < bw || region.h < bh || width == 0 || height == 0 {
        return Err(HogError::ImageTooSmall {
            what: "feature region",
            width: region.w,
            height: region.h,
            win_width: bw,
            win_height: bh,
        });
    }
    let (data, nch) = match src {
        Src::Gray(d) => (d, 1),
        Src::Rgb(d) => (d, 3),
    };
    if data.len() != width * height * nch {
        return Err(HogError::InvalidParam {
            field: "image buffer",
            reason: format!("{} values for {width}x{height}x{nch}", data.len()),
        });
    }
    let nbx = (region.w - bw) / step.0 + 1;
    let nby = (region.h - bh) / step.1 + 1;
    let nbins = spec.params.nbins;
    let hlen = nbx * spec.ncells.0 * (nbins + 1); // one spare bin per cell, see scatter_row
    let xm: Vec<usize> = (0..region.w + 2)
        .map(|k| reflect101(region.x0 - 1 + k as isize, width))
        .collect();
    let phases = Phases::new(spec, step.0);
    let (starts, entries) = column_taps(spec, region.w, step.0, nbx);
    let votes = Votes::new(starts, entries, nbins, hlen).ok_or(HogError::InvalidParam {
        field: "block geometry",
        reason: "vote table out of range".into(),
    })?;
    let inner = inner_run(&xm);
    let rows = (nby - 1) * step.1 + bh; // only rows some block uses
    let row_stride = width * nch;
    let img_row = |y: isize| {
        let r = reflect101(y, height);
        &data[r * row_stride..(r + 1) * row_stride]
    };
    let simd_end = region.w - region.w % 4;
    // The horizontal sums are scratch: reuse this thread's buffer (no page faults per level). Every row is
    // fully rewritten by `scatter_row`, so stale contents never leak.
    let mut hbuf = HBUF.with(|c| std::mem::take(&mut *c.borrow_mut()));
    hbuf.resize(rows * hlen, 0.0);
    hbuf.truncate(rows * hlen);
    // Few, large tasks: each allocates its row scratch once and converts each source row once.
    let rows_per_task = rows
        .div_ceil(4 * rayon::current_num_threads().max(1))
        .max(ROWS_PER_TASK);
    hbuf.par_chunks_mut(hlen * rows_per_task)
        .enumerate()
        .for_each(|(chunk, hs)| {
            let mut s = RowScratch::new(region.w, nch);
            for (i, h) in hs.chunks_mut(hlen).enumerate() {
                let y = region.y0 + (chunk * rows_per_task + i) as isize;
                // Ring slots hold source rows y-1, y, y+1 (slot = row mod 3), each converted once.
                for yy in [y - 1, y, y + 1] {
                    let slot = yy.rem_euclid(3) as usize;
                    if s.ring_y[slot] != yy {
                        lut_row(
                            &spec.lut,
                            img_row(yy),
                            &xm,
                            inner,
                            nch,
                            &mut s.ring[slot * nch..(slot + 1) * nch],
                        );
                        s.ring_y[slot] = yy;
                    }
                }
                let (sp, sc, sn) = (
                    (y - 1).rem_euclid(3) as usize,
                    y.rem_euclid(3) as usize,
                    (y + 1).rem_euclid(3) as usize,
                );
                let rings = (
                    &s.ring[sp * nch..(sp + 1) * nch],
                    &s.ring[sc * nch..(sc + 1) * nch],
                    &s.ring[sn * nch..(sn + 1) * nch],
                );
                grad_bin_row(
                    rings,
                    simd_end,
                    spec.angle_scale,
                    nbins as i32,
                    &mut s.d,
                    &mut s.g0,
                    &mut s.g1,
                    &mut s.q0,
                    &mut s.q1,
                );
                match &phases {
                    Some(ph) => hsum_row(ph, nbx, nbins, &s.g0, &s.g1, &s.q0, h),
                    None => scatter_row(&votes, step.0, &s.g0, &s.g1, &s.q0, h),
                }
            }
        });
    let l = spec.block_len;
    let (ncx, ncy) = spec.ncells;
    let mut out = vec![0f32; nby * nbx * l];
    let thr = spec.params.l2hys_threshold;
    out.par_chunks_mut(nbx * l).enumerate().for_each_init(
        || vec![0f32; hlen * ncy],
        |acc, (by, orow)| {
            for cy in 0..ncy {
                let a = &mut acc[cy * hlen..(cy + 1) * hlen];
                a.fill(0.0);
                for (i, &w) in spec.wy[cy].iter().enumerate() {
                    if w != 0.0 {
                        let r = by * step.1 + i;
                        axpy(a, w, &hbuf[r * hlen..(r + 1) * hlen]);
                    }
                }
            }
            for (bx, block) in orow.chunks_mut(l).enumerate() {
                if !normalise_block_fast(acc, hlen, bx, ncx, ncy, nbins, thr, block) {
                    gather_block(acc, hlen, bx, ncx, ncy, nbins, block);
                    l2hys_block(block, thr);
                }
            }
        },
    );

    HBUF.with(|c| *c.borrow_mut() = hbuf);
    Ok(BlockMap {
        nx: nbx,
        ny: nby,
        step,
        block_len: l,
        data: out,
        origin: (region.x0, region.y0),
        region: (region.w, region.h),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflect101_matches_opencv() {
        let v: Vec<usize> = (-3..8).map(|i| reflect101(i, 5)).collect();
        assert_eq!(v, vec![3, 2, 1, 0, 1, 2, 3, 4, 3, 2, 1]);
        assert_eq!(reflect101(-12, 5), 4);
        assert_eq!(reflect101(3, 1), 0);
    }

    #[test]
    fn binning_of_known_angles() {
        // dx=1, dy=0 -> 0 deg -> a = -0.5 -> bins 8 and 0, half each.
        let (mut g0, mut g1, mut q0, mut q1) =
            (vec![0.0; 2], vec![0.0; 2], vec![0u32; 2], vec![0u32; 2]);
        bin_row(
            &[1.0, 0.0],
            &[0.0, 2.0],
            9.0 / std::f32::consts::PI,
            9,
            &mut g0,
            &mut g1,
            &mut q0,
            &mut q1,
        );
        assert_eq!((q0[0], q1[0]), (8, 0));
        assert!((g0[0] - 0.5).abs() < 1e-6 && (g1[0] - 0.5).abs() < 1e-6);
        // 90 deg -> 4.5 - 0.5 = 4.0 -> all in bin 4.
        assert_eq!(q0[1], 4);
        assert!((g0[1] - 2.0).abs() < 1e-4, "{}", g0[1]);
    }

    #[test]
    fn simd_binning_equals_scalar() {
        // Every kernel this CPU can run (AVX-512, AVX2) against the scalar form, on 192 pixels (whole groups).
        let n = 192;
        let dx: Vec<f32> = (0..n)
            .map(|i| ((i * 37 % 29) as f32 - 14.0) * 0.7)
            .collect();
        let dy: Vec<f32> = (0..n)
            .map(|i| ((i * 11 % 23) as f32 - 11.0) * 0.9)
            .collect();
        type Kernel =
            unsafe fn(&[f32], &[f32], f32, i32, &mut [f32], &mut [f32], &mut [u32], &mut [u32]);
        let mut kernels: Vec<(&str, Kernel)> = Vec::new();
        // what the CPU has, whatever SUNLIT_SIMD caps the dispatch to: this compares the kernels themselves
        #[cfg(target_arch = "x86_64")]
        {
            if sunlit_core::simd::detected() >= sunlit_core::simd::SimdLevel::Avx512 {
                kernels.push(("avx512", bin_row_avx512));
            }
            if sunlit_core::simd::detected() >= sunlit_core::simd::SimdLevel::Avx2 {
                kernels.push(("avx2", bin_row_avx2));
            }
        }
        if kernels.is_empty() {
            sunlit_testdata::skip(
                "this CPU has neither AVX2 nor AVX-512: no vector kernel to compare",
            );
        }
        let run = |k: Option<Kernel>| {
            let (mut g0, mut g1, mut q0, mut q1) =
                (vec![0f32; n], vec![0f32; n], vec![0u32; n], vec![0u32; n]);
            let scale = 9.0 / std::f32::consts::PI;
            match k {
                // SAFETY: only kernels whose CPU features were detected above are run.
                Some(k) => unsafe { k(&dx, &dy, scale, 9, &mut g0, &mut g1, &mut q0, &mut q1) },
                None => bin_row_impl(&dx, &dy, scale, 9, &mut g0, &mut g1, &mut q0, &mut q1),
            }
            (g0, g1, q0, q1)
        };
        let b = run(None);
        for (name, k) in kernels {
            let a = run(Some(k));
            assert_eq!(a.2, b.2, "{name}");
            assert_eq!(a.3, b.3, "{name}");
            let d =
                a.0.iter()
                    .zip(&b.0)
                    .chain(a.1.iter().zip(&b.1))
                    .map(|(x, y)| (x - y).abs())
                    .fold(0f32, f32::max);
            assert!(d < 1e-5, "{name}: {d}");
        }
    }

    #[test]
    fn register_pass_equals_scatter_pass() {
        // Both horizontal passes on the same row, default geometry and a one-cell-column one.
        // Widths: a multiple of 8 (default geometry takes the tent8 kernel) and not (the generic kernel).
        for (block, cell, w) in [
            ((16, 16), (8, 8), 136),
            ((16, 16), (8, 8), 139),
            ((8, 8), (8, 8), 136),
        ] {
            let params = crate::HogParams {
                block,
                cell,
                block_stride: (8, 8),
                window: (64, 128),
                ..crate::HogParams::default()
            };
            let spec = params.validate().unwrap();
            let Some(ph) = Phases::new(&spec, 8) else {
                eprintln!("SKIP: no AVX-512 on this CPU, only the scatter pass runs");
                return;
            };
            let nbins = spec.params.nbins;
            let nbx = (w - block.0) / 8 + 1;
            let hlen = nbx * spec.ncells.0 * (nbins + 1);
            let g0: Vec<f32> = (0..w).map(|i| ((i * 37 % 29) as f32) * 0.3).collect();
            let g1: Vec<f32> = (0..w).map(|i| ((i * 11 % 23) as f32) * 0.2).collect();
            let q0: Vec<u32> = (0..w).map(|i| (i * 7 % nbins) as u32).collect();
            let (starts, entries) = column_taps(&spec, w, 8, nbx);
            let votes = Votes::new(starts, entries, nbins, hlen).unwrap();
            let mut a = vec![0f32; hlen];
            let mut b = vec![f32::NAN; hlen];
            scatter_row(&votes, 8, &g0, &g1, &q0, &mut a);
            hsum_row(&ph, nbx, nbins, &g0, &g1, &q0, &mut b);
            let d = a
                .iter()
                .zip(&b)
                .map(|(x, y)| (x - y).abs())
                .fold(0f32, f32::max);
            assert!(d < 1e-4, "{block:?}: max diff {d}");
            assert!(a.iter().any(|&v| v > 1.0));
        }
    }

    #[test]
    fn l2hys_clips_and_normalises() {
        let mut h = vec![0f32; 36];
        h[0] = 100.0;
        h[1] = 1.0;
        l2hys(&mut h, 0.2);
        // After clipping both are <= 0.2 before renormalising, so h0 becomes ~1/sqrt(1 + r^2).
        assert!(h[0] > 0.9 && h[0] < 1.0, "{}", h[0]);
        let mut z = vec![0f32; 36];
        l2hys(&mut z, 0.2);
        assert!(z.iter().all(|v| *v == 0.0));
    }
}
