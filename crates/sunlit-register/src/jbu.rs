//! Joint-bilateral hole filling guided by the colour image.
//!
//! Runs after patch rasterisation, so only the holes (depth edges, parallax shadows, dropouts) need work. Each hole
//! pixel weighs the registered depths in its window by distance and by colour similarity to itself, then takes the
//! depth of the best-weighted sample and averages only the samples on that surface (within `max_jump`): mixing the
//! two sides of an edge would create depths that exist nowhere (flying pixels).

use rayon::prelude::*;
use sunlit_core::{DepthMm, Image, Rgb8};

use crate::spec::RegisterSpec;
use crate::Result;

const BLOCK: usize = 8;
/// The best sample must be within two range sigmas of the pixel's colour.
const MIN_COLOR_WEIGHT: f32 = 0.135;

/// Fills holes of `depth` (colour resolution) in place, guided by `guide` (same size).
pub(crate) fn fill_holes(
    depth: &mut Image<DepthMm>,
    guide: &Image<Rgb8>,
    spec: &RegisterSpec,
) -> Result<()> {
    guide.check_size("joint-bilateral guide", depth.width(), depth.height())?;
    let (w, h) = depth.size();
    let o = spec.options();
    let r = o.jbu_radius as isize;
    let side = 2 * r as usize + 1;
    let ws: Vec<f32> = (0..side * side)
        .map(|i| {
            let dx = (i % side) as f64 - r as f64;
            let dy = (i / side) as f64 - r as f64;
            (-(dx * dx + dy * dy) / (2.0 * o.jbu_sigma_space * o.jbu_sigma_space)).exp() as f32
        })
        .collect();
    let wr: Vec<f32> = (0..=765)
        .map(|d| {
            let s = d as f64 / o.jbu_sigma_color;
            (-0.5 * s * s).exp() as f32
        })
        .collect();
    let jump = o.max_jump as f32;
    let src = depth.as_slice().to_vec();
    // Blocks holding any depth: windows that touch none are skipped at once (large empty areas).
    let (bw, bh) = (w.div_ceil(BLOCK), h.div_ceil(BLOCK));
    let mut occ = vec![false; bw * bh];
    for (y, row) in src.chunks_exact(w).enumerate() {
        let o = &mut occ[(y / BLOCK) * bw..(y / BLOCK + 1) * bw];
        for (flag, chunk) in o.iter_mut().zip(row.chunks(BLOCK)) {
            *flag |= chunk.iter().fold(0u16, |m, &z| m | z) != 0;
        }
    }
    let g = guide.as_slice();
    depth
        .as_mut_slice()
        .par_chunks_mut(w)
        .enumerate()
        .for_each(|(y, row)| {
            let mut cand: Vec<(u16, f32)> = Vec::with_capacity(side * side);
            let ylo = (y as isize - r).max(0) as usize;
            let yhi = ((y as isize + r) as usize).min(h - 1);
            for (x, out) in row.iter_mut().enumerate() {
                if src[y * w + x] != 0 {
                    continue;
                }
                let xlo = (x as isize - r).max(0) as usize;
                let xhi = ((x as isize + r) as usize).min(w - 1);
                let any = (ylo / BLOCK..=yhi / BLOCK)
                    .any(|by| (xlo / BLOCK..=xhi / BLOCK).any(|bx| occ[by * bw + bx]));
                if !any {
                    continue;
                }
                let p = 3 * (y * w + x);
                let (pr, pg, pb) = (g[p] as i32, g[p + 1] as i32, g[p + 2] as i32);
                cand.clear();
                let mut best = (0u16, 0.0f32, 0.0f32);
                for qy in ylo..=yhi {
                    let wrow = ((qy as isize - y as isize + r) as usize) * side;
                    for qx in xlo..=xhi {
                        let z = src[qy * w + qx];
                        if z == 0 {
                            continue;
                        }
                        let q = 3 * (qy * w + qx);
                        let d = (g[q] as i32 - pr).abs()
                            + (g[q + 1] as i32 - pg).abs()
                            + (g[q + 2] as i32 - pb).abs();
                        let wc = wr[d as usize];
                        let wt = ws[wrow + (qx as isize - x as isize + r) as usize] * wc;
                        if wt > best.1 {
                            best = (z, wt, wc);
                        }
                        cand.push((z, wt));
                    }
                }
                // No sample looks like this pixel (e.g. a parallax shadow wider than the window): leave the
                // hole rather than paste a neighbouring object's depth into it.
                if best.2 < MIN_COLOR_WEIGHT {
                    continue;
                }
                let zb = best.0 as f32;
                let (mut s, mut sw) = (0.0f32, 0.0f32);
                for &(z, wt) in &cand {
                    if (z as f32 - zb).abs() <= jump * zb {
                        s += z as f32 * wt;
                        sw += wt;
                    }
                }
                *out = (s / sw + 0.5) as u16;
            }
        });
    Ok(())
}
