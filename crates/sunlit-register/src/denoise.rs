//! Depth clean-up that outdoor ToF needs: range limits, IR saturation / low-amplitude masks, flying pixels at depth
//! edges, and an optional temporal filter.

use sunlit_core::{DepthMm, Image, Ir16};

use crate::error::option;
use crate::Result;

/// Denoising options as a user gives them; validate with [`DenoiseSpec::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenoiseOptions {
    /// Depths below this (mm) are dropped (Kinect v2 measures from about 500 mm).
    pub min_mm: u16,
    /// Depths above this (mm) are dropped (far ToF returns outdoors are mostly sunlight noise).
    pub max_mm: u16,
    /// Drop pixels with too few depth-consistent neighbours (mixed returns at depth edges).
    pub flying_pixels: bool,
    /// A neighbour is consistent when its depth is within this fraction of the pixel's.
    pub flying_tolerance: f64,
    /// Minimum consistent neighbours (of 8) a pixel needs to survive; 3 keeps convex corners.
    pub flying_min_neighbours: u8,
    /// IR at or above this marks the depth as saturated (invalid).
    pub ir_saturated: Option<u16>,
    /// IR below this marks the depth as unreliable (too little of the ToF's own light came back).
    pub ir_min_amplitude: Option<u16>,
}

impl Default for DenoiseOptions {
    fn default() -> Self {
        Self {
            min_mm: 500,
            max_mm: 8000,
            flying_pixels: true,
            flying_tolerance: 0.04,
            flying_min_neighbours: 3,
            ir_saturated: Some(65535),
            ir_min_amplitude: None,
        }
    }
}

/// Validated denoising options.
///
/// ```
/// use sunlit_core::{DepthMm, Image};
/// use sunlit_register::{denoise, DenoiseOptions, DenoiseSpec};
/// let spec = DenoiseSpec::new(DenoiseOptions { min_mm: 600, ..Default::default() }).unwrap();
/// let depth = Image::<DepthMm>::filled(8, 8, 550);
/// let (clean, stats) = denoise(&depth, None, &spec).unwrap();
/// assert_eq!(clean.get(3, 3), Some(0));
/// assert_eq!(stats.out_of_range, 64);
/// assert!(DenoiseSpec::new(DenoiseOptions { min_mm: 9000, max_mm: 100, ..Default::default() }).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DenoiseSpec {
    opts: DenoiseOptions,
}

impl DenoiseSpec {
    /// Validates `opts`: `min_mm < max_mm`, `flying_tolerance` finite in (0, 1), `flying_min_neighbours` at most 8,
    /// `ir_min_amplitude` below `ir_saturated`; otherwise [`crate::RegisterError::InvalidOption`] naming the field.
    pub fn new(opts: DenoiseOptions) -> Result<Self> {
        if opts.min_mm >= opts.max_mm {
            return Err(option(
                "min_mm",
                format!("{} must be below max_mm {}", opts.min_mm, opts.max_mm),
            ));
        }
        if !(opts.flying_tolerance.is_finite()
            && opts.flying_tolerance > 0.0
            && opts.flying_tolerance < 1.0)
        {
            return Err(option(
                "flying_tolerance",
                format!("must be in (0, 1), got {}", opts.flying_tolerance),
            ));
        }
        if opts.flying_min_neighbours > 8 {
            return Err(option(
                "flying_min_neighbours",
                format!("at most 8, got {}", opts.flying_min_neighbours),
            ));
        }
        if let (Some(lo), Some(hi)) = (opts.ir_min_amplitude, opts.ir_saturated) {
            if lo >= hi {
                return Err(option(
                    "ir_min_amplitude",
                    format!("{lo} must be below ir_saturated {hi}"),
                ));
            }
        }
        Ok(Self { opts })
    }
    /// The validated options.
    pub fn options(&self) -> &DenoiseOptions {
        &self.opts
    }
}

/// How many pixels each rule removed (a pixel counts once, for the first rule that removed it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DenoiseStats {
    /// Depths outside `min_mm..=max_mm`.
    pub out_of_range: usize,
    /// Pixels whose IR is at or above `ir_saturated`.
    pub saturated: usize,
    /// Pixels whose IR is below `ir_min_amplitude`.
    pub low_amplitude: usize,
    /// Flying pixels (too few depth-consistent neighbours).
    pub flying: usize,
}

/// Cleans a depth frame. `ir` (same grid) is needed only for the IR masks; without it they are not applied.
pub fn denoise(
    depth: &Image<DepthMm>,
    ir: Option<&Image<Ir16>>,
    spec: &DenoiseSpec,
) -> Result<(Image<DepthMm>, DenoiseStats)> {
    let o = &spec.opts;
    let (w, h) = depth.size();
    if let Some(ir) = ir {
        ir.check_size("IR image for the depth masks", w, h)?;
    }
    let mut stats = DenoiseStats::default();
    let mut out = depth.clone();
    for (i, z) in out.as_mut_slice().iter_mut().enumerate() {
        if *z == 0 {
            continue;
        }
        if *z < o.min_mm || *z > o.max_mm {
            *z = 0;
            stats.out_of_range += 1;
            continue;
        }
        if let Some(ir) = ir {
            let a = ir.as_slice()[i];
            if o.ir_saturated.is_some_and(|s| a >= s) {
                *z = 0;
                stats.saturated += 1;
            } else if o.ir_min_amplitude.is_some_and(|m| a < m) {
                *z = 0;
                stats.low_amplitude += 1;
            }
        }
    }
    if o.flying_pixels && w > 0 && h > 0 {
        let src = out.as_slice().to_vec();
        let tol = o.flying_tolerance as f32;
        let dst = out.as_mut_slice();
        let min_n = o.flying_min_neighbours;
        let consistent = |q: u16, zf: f32| q != 0 && (q as f32 - zf).abs() <= tol * zf;
        for y in 0..h {
            let interior_row = y > 0 && y + 1 < h;
            for x in 0..w {
                let i = y * w + x;
                let z = src[i];
                if z == 0 {
                    continue;
                }
                let zf = z as f32;
                let mut n = 0u8;
                if interior_row && x > 0 && x + 1 < w {
                    // Interior: no bounds checks, and stop counting once the pixel has enough support (the
                    // usual case on smooth surfaces).
                    for j in [
                        i - w - 1,
                        i - w,
                        i - w + 1,
                        i - 1,
                        i + 1,
                        i + w - 1,
                        i + w,
                        i + w + 1,
                    ] {
                        n += consistent(src[j], zf) as u8;
                        if n >= min_n {
                            break;
                        }
                    }
                } else {
                    for (dx, dy) in [
                        (-1, -1),
                        (0, -1),
                        (1, -1),
                        (-1, 0),
                        (1, 0),
                        (-1, 1),
                        (0, 1),
                        (1, 1),
                    ] {
                        let (nx, ny) = (x as isize + dx, y as isize + dy);
                        if nx < 0 || ny < 0 || nx >= w as isize || ny >= h as isize {
                            continue;
                        }
                        n += consistent(src[ny as usize * w + nx as usize], zf) as u8;
                    }
                }
                if n < min_n {
                    dst[i] = 0;
                    stats.flying += 1;
                }
            }
        }
    }
    Ok((out, stats))
}

/// Per-pixel exponential smoothing over frames that restarts where the scene moved.
///
/// A pixel whose new depth is more than `tolerance` (fraction) away from its running value restarts from the new
/// value, so moving people are not smeared; a pixel without a measurement outputs 0 and forgets its history
/// (no depth is invented).
///
/// ```
/// use sunlit_core::{DepthMm, Image};
/// use sunlit_register::TemporalFilter;
/// let mut f = TemporalFilter::new(2, 1, 0.5, 0.05).unwrap();
/// f.update(&Image::<DepthMm>::from_vec(2, 1, vec![1000, 2000]).unwrap()).unwrap();
/// let out = f.update(&Image::<DepthMm>::from_vec(2, 1, vec![1010, 3000]).unwrap()).unwrap();
/// assert_eq!(out.as_slice(), &[1005, 3000]);
/// ```
#[derive(Debug, Clone)]
pub struct TemporalFilter {
    width: usize,
    height: usize,
    alpha: f32,
    tolerance: f32,
    state: Vec<f32>,
}

impl TemporalFilter {
    /// `alpha` in (0, 1]: weight of the new frame; `tolerance` in (0, 1): relative change treated as motion.
    pub fn new(width: usize, height: usize, alpha: f64, tolerance: f64) -> Result<Self> {
        if !(alpha.is_finite() && alpha > 0.0 && alpha <= 1.0) {
            return Err(option("alpha", format!("must be in (0, 1], got {alpha}")));
        }
        if !(tolerance.is_finite() && tolerance > 0.0 && tolerance < 1.0) {
            return Err(option(
                "tolerance",
                format!("must be in (0, 1), got {tolerance}"),
            ));
        }
        let n = width
            .checked_mul(height)
            .ok_or_else(|| option("size", "overflows"))?;
        Ok(Self {
            width,
            height,
            alpha: alpha as f32,
            tolerance: tolerance as f32,
            state: vec![0.0; n],
        })
    }

    /// Forgets all history.
    pub fn reset(&mut self) {
        self.state.fill(0.0);
    }

    /// Adds a frame and returns the filtered one.
    pub fn update(&mut self, depth: &Image<DepthMm>) -> Result<Image<DepthMm>> {
        depth.check_size("temporal filter frame", self.width, self.height)?;
        let mut out = Image::<DepthMm>::new(self.width, self.height);
        for ((s, &z), o) in self
            .state
            .iter_mut()
            .zip(depth.as_slice())
            .zip(out.as_mut_slice())
        {
            if z == 0 {
                *s = 0.0;
                continue;
            }
            let zf = z as f32;
            if *s == 0.0 || (zf - *s).abs() > self.tolerance * *s {
                *s = zf;
            } else {
                *s += self.alpha * (zf - *s);
            }
            *o = (*s + 0.5) as u16;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The flying-pixel rule written the plain way: count all 8 neighbours with bounds checks.
    fn naive_flying(d: &Image<DepthMm>, tol: f32, min_n: u8) -> Vec<u16> {
        let (w, h) = d.size();
        let src = d.as_slice();
        let mut out = src.to_vec();
        for y in 0..h as isize {
            for x in 0..w as isize {
                let z = src[(y * w as isize + x) as usize];
                if z == 0 {
                    continue;
                }
                let mut n = 0;
                for dy in -1..=1isize {
                    for dx in -1..=1isize {
                        let (nx, ny) = (x + dx, y + dy);
                        if (dx, dy) == (0, 0)
                            || nx < 0
                            || ny < 0
                            || nx >= w as isize
                            || ny >= h as isize
                        {
                            continue;
                        }
                        let q = src[(ny * w as isize + nx) as usize];
                        if q != 0 && (q as f32 - z as f32).abs() <= tol * z as f32 {
                            n += 1;
                        }
                    }
                }
                if n < min_n {
                    out[(y * w as isize + x) as usize] = 0;
                }
            }
        }
        out
    }

    #[test]
    fn fast_flying_pixel_path_equals_the_plain_rule() {
        // Piecewise surfaces with holes and random spikes, including the borders.
        let mut state = 12345u64;
        let mut rnd = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as u32
        };
        for min_n in [1u8, 3, 5, 8] {
            let d = Image::<DepthMm>::from_fn(37, 23, |x, y| {
                let base = if x < 15 {
                    1500
                } else if y < 10 {
                    2600
                } else {
                    4000
                };
                match rnd() % 10 {
                    0 => 0,
                    1 => 1000 + (rnd() % 5000) as u16,
                    _ => base + (rnd() % 40) as u16,
                }
            });
            let opts = DenoiseOptions {
                min_mm: 1,
                max_mm: 60000,
                flying_min_neighbours: min_n,
                ..Default::default()
            };
            let (fast, _) = denoise(&d, None, &DenoiseSpec::new(opts).unwrap()).unwrap();
            assert_eq!(
                fast.as_slice(),
                naive_flying(&d, opts.flying_tolerance as f32, min_n).as_slice(),
                "min {min_n}"
            );
        }
    }

    #[test]
    fn flying_pixel_between_surfaces_is_removed_edges_kept() {
        // Left half at 1000 mm, right half at 3000 mm, one mixed pixel at 2000 mm on the boundary.
        let mut d = Image::<DepthMm>::from_fn(10, 10, |x, _| if x < 5 { 1000 } else { 3000 });
        d.set(5, 5, 2000);
        let spec = DenoiseSpec::default();
        let (c, s) = denoise(&d, None, &spec).unwrap();
        assert_eq!(c.get(5, 5), Some(0));
        assert_eq!(s.flying, 1);
        assert_eq!(c.get(4, 5), Some(1000), "surface edge pixels stay");
        assert_eq!(
            c.get(0, 0),
            Some(1000),
            "image corners have 3 consistent neighbours"
        );
    }

    #[test]
    fn ir_masks() {
        let d = Image::<DepthMm>::filled(3, 1, 1500);
        let ir = Image::<Ir16>::from_vec(3, 1, vec![65535, 10, 500]).unwrap();
        let spec = DenoiseSpec::new(DenoiseOptions {
            flying_pixels: false,
            ir_min_amplitude: Some(50),
            ..Default::default()
        })
        .unwrap();
        let (c, s) = denoise(&d, Some(&ir), &spec).unwrap();
        assert_eq!(c.as_slice(), &[0, 0, 1500]);
        assert_eq!((s.saturated, s.low_amplitude), (1, 1));
        let wrong = Image::<Ir16>::new(2, 1);
        assert!(denoise(&d, Some(&wrong), &spec).is_err());
    }

    #[test]
    fn temporal_filter_smooths_noise_and_follows_motion() {
        let mut f = TemporalFilter::new(1, 1, 0.2, 0.05).unwrap();
        let mut last = 0;
        for i in 0..50 {
            let z = if i % 2 == 0 { 1990 } else { 2010 };
            last = f
                .update(&Image::<DepthMm>::filled(1, 1, z))
                .unwrap()
                .as_slice()[0];
        }
        assert!((1995..=2005).contains(&last), "{last}");
        let moved = f.update(&Image::<DepthMm>::filled(1, 1, 1200)).unwrap();
        assert_eq!(moved.as_slice(), &[1200]);
        assert!(f.update(&Image::<DepthMm>::new(2, 1)).is_err());
        assert!(TemporalFilter::new(1, 1, 0.0, 0.1).is_err());
    }
}
