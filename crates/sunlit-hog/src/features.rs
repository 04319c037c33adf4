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
        if x % self.step.0 != 0
            || y % self.step.1 != 0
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

// OpenCV's core atan polynomial (degrees), in float as OpenCV evaluates it.
const RAD2DEG: f32 = (180.0 / std::f64::consts::PI) as f32;
const P1: f32 = 0.999_787_841_279_480_7_f32 * RAD2DEG;
const P3: f32 = -0.325_808_397_464_097_5_f32 * RAD2DEG;
const P5: f32 = 0.155_578_651_846_328_1_f32 * RAD2DEG;
const P7: f32 = -0.044_326_555_547_921_28_f32 * RAD2DEG;
const DEG2RAD: f32 = (std::f64::consts::PI / 180.0) as f32;

/// Magnitude and two-bin orientation split of one row of gradients, vectorisable (no branches).
#[inline(always)]
fn bin_row_impl(
    dx: &[f32],
    dy: &[f32],
    angle_scale: f32,
    nbins: i32,
    g0: &mut [f32],
    g1: &mut [f32],
    q0: &mut [u8],
    q1: &mut [u8],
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
        q0[k] = h as u8;
        q1[k] = h1 as u8;
    }
}
dispatch!(fn bin_row(dx: &[f32], dy: &[f32], angle_scale: f32, nbins: i32, g0: &mut [f32], g1: &mut [f32], q0: &mut [u8], q1: &mut [u8]) -> () = bin_row_impl);

/// Per pixel of a colour row keep the (dx, dy) of the channel with the largest squared magnitude, with
/// OpenCV's tie rules: its SIMD path (columns below `simd_end`) lets B win ties, its scalar tail lets R win.
/// `d` holds dx then dy for channels R, G, B (6 slices).
#[inline(always)]
fn select_rgb_impl(d: &mut [Vec<f32>; 6], simd_end: usize) {
    let [rx, ry, gx, gy, bx, by] = d;
    let n = rx
        .len()
        .min(ry.len())
        .min(gx.len())
        .min(gy.len())
        .min(bx.len())
        .min(by.len());
    for k in 0..n {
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
dispatch!(fn select_rgb(d: &mut [Vec<f32>; 6], simd_end: usize) -> () = select_rgb_impl);

/// Horizontal pass: for every block column, the tap-weighted orientation histogram of each cell column.
#[inline(always)]
fn scatter_row_impl(
    spec: &HogSpec,
    step_x: usize,
    nbx: usize,
    g0: &[f32],
    g1: &[f32],
    q0: &[u8],
    q1: &[u8],
    h: &mut [f32],
) {
    let nbins = spec.params.nbins;
    let stride = spec.ncells.0 * nbins;
    h.fill(0.0);
    for bx in 0..nbx {
        let base = bx * step_x;
        let Some(hb) = h.get_mut(bx * stride..(bx + 1) * stride) else {
            return;
        };
        for &(t, c, w) in &spec.taps_x {
            let p = base + t;
            let (Some(&a0), Some(&a1), Some(&b0), Some(&b1)) =
                (g0.get(p), g1.get(p), q0.get(p), q1.get(p))
            else {
                continue;
            };
            let o = c * nbins;
            if let Some(v) = hb.get_mut(o + b0 as usize) {
                *v += a0 * w;
            }
            if let Some(v) = hb.get_mut(o + b1 as usize) {
                *v += a1 * w;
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

/// Per-row scratch for the gradient stage.
struct RowScratch {
    d: [Vec<f32>; 6],
    g0: Vec<f32>,
    g1: Vec<f32>,
    q0: Vec<u8>,
    q1: Vec<u8>,
}

impl RowScratch {
    fn new(w: usize) -> Self {
        Self {
            d: std::array::from_fn(|_| vec![0f32; w]),
            g0: vec![0f32; w],
            g1: vec![0f32; w],
            q0: vec![0u8; w],
            q1: vec![0u8; w],
        }
    }
}

/// Central differences of LUT values for one region row of one channel.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn diff_row(
    lut: &[f32; 256],
    prev: &[u8],
    cur: &[u8],
    next: &[u8],
    xm: &[usize],
    ch: usize,
    nch: usize,
    dx: &mut [f32],
    dy: &mut [f32],
) {
    let w = dx.len();
    for k in 0..w {
        let (l, c, r) = (xm[k] * nch + ch, xm[k + 1] * nch + ch, xm[k + 2] * nch + ch);
        dx[k] = lut[cur[r] as usize] - lut[cur[l] as usize];
        dy[k] = lut[next[c] as usize] - lut[prev[c] as usize];
    }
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
    let hlen = nbx * spec.ncells.0 * nbins;
    let xm: Vec<usize> = (0..region.w + 2)
        .map(|k| reflect101(region.x0 - 1 + k as isize, width))
        .collect();
    let rows = nby * step.1 - step.1 + bh; // only rows some block uses
    let row_stride = width * nch;
    let img_row = |y: isize| {
        let r = reflect101(y, height);
        &data[r * row_stride..(r + 1) * row_stride]
    };
    let simd_end = region.w - region.w % 4;
    let mut hbuf = vec![0f32; rows * hlen];
    hbuf.par_chunks_mut(hlen * 8)
        .enumerate()
        .for_each(|(chunk, hs)| {
            let mut s = RowScratch::new(region.w);
            for (i, h) in hs.chunks_mut(hlen).enumerate() {
                let y = region.y0 + (chunk * 8 + i) as isize;
                let (prev, cur, next) = (img_row(y - 1), img_row(y), img_row(y + 1));
                let [d0, d1, d2, d3, d4, d5] = &mut s.d;
                if nch == 1 {
                    diff_row(&spec.lut, prev, cur, next, &xm, 0, 1, d0, d1);
                } else {
                    diff_row(&spec.lut, prev, cur, next, &xm, 0, 3, d0, d1);
                    diff_row(&spec.lut, prev, cur, next, &xm, 1, 3, d2, d3);
                    diff_row(&spec.lut, prev, cur, next, &xm, 2, 3, d4, d5);
                    select_rgb(&mut s.d, simd_end);
                }
                bin_row(
                    &s.d[0],
                    &s.d[1],
                    spec.angle_scale,
                    nbins as i32,
                    &mut s.g0,
                    &mut s.g1,
                    &mut s.q0,
                    &mut s.q1,
                );
                scatter(spec, step.0, nbx, &s.g0, &s.g1, &s.q0, &s.q1, h);
            }
        });
    let l = spec.block_len;
    let (ncx, ncy) = spec.ncells;
    let mut out = vec![0f32; nby * nbx * l];
    let thr = spec.params.l2hys_threshold;
    out.par_chunks_mut(nbx * l)
        .enumerate()
        .for_each(|(by, orow)| {
            let mut acc = vec![0f32; hlen * ncy];
            for cy in 0..ncy {
                let a = &mut acc[cy * hlen..(cy + 1) * hlen];
                for (i, &w) in spec.wy[cy].iter().enumerate() {
                    if w != 0.0 {
                        let r = by * step.1 + i;
                        axpy(a, w, &hbuf[r * hlen..(r + 1) * hlen]);
                    }
                }
            }
            for (bx, block) in orow.chunks_mut(l).enumerate() {
                for cx in 0..ncx {
                    for cy in 0..ncy {
                        let src = cy * hlen + (bx * ncx + cx) * nbins;
                        let dst = (cx * ncy + cy) * nbins;
                        block[dst..dst + nbins].copy_from_slice(&acc[src..src + nbins]);
                    }
                }
                l2hys(block, thr);
            }
        });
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

#[allow(clippy::too_many_arguments)]
fn scatter(
    spec: &HogSpec,
    step_x: usize,
    nbx: usize,
    g0: &[f32],
    g1: &[f32],
    q0: &[u8],
    q1: &[u8],
    h: &mut [f32],
) {
    scatter_row_impl(spec, step_x, nbx, g0, g1, q0, q1, h)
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
        let (mut g0, mut g1, mut q0, mut q1) = (vec![0.0; 2], vec![0.0; 2], vec![0; 2], vec![0; 2]);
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
