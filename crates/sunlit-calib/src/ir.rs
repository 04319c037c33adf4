use sunlit_core::{Gray8, Image, Ir16};

/// Maps 16-bit IR to 8 bits by stretching the `lo..hi` percentiles (e.g. 1 and 99) of the non-zero pixels to 0..255,
/// so a board lit by the ToF emitter has the contrast the detectors expect. An image with no spread maps to 0.
///
/// ```
/// use sunlit_core::{Image, Ir16};
/// let ir = Image::<Ir16>::from_fn(4, 1, |x, _| [0u16, 100, 200, 400][x]);
/// let g = sunlit_calib::ir_to_gray8(&ir, 0.0, 100.0);
/// assert_eq!(g.as_slice(), &[0, 0, 85, 255]);
/// ```
pub fn ir_to_gray8(ir: &Image<Ir16>, lo_pct: f64, hi_pct: f64) -> Image<Gray8> {
    let mut hist = vec![0u32; 65536];
    let mut n = 0u64;
    for &v in ir.as_slice() {
        if v > 0 {
            hist[v as usize] += 1;
            n += 1;
        }
    }
    let pct = |p: f64| -> f64 {
        let target = ((p.clamp(0.0, 100.0) / 100.0) * n as f64).ceil().max(1.0) as u64;
        let mut acc = 0u64;
        for (v, &c) in hist.iter().enumerate() {
            acc += c as u64;
            if acc >= target {
                return v as f64;
            }
        }
        65535.0
    };
    let (lo, hi) = if n == 0 {
        (0.0, 0.0)
    } else {
        (pct(lo_pct), pct(hi_pct))
    };
    let span = hi - lo;
    Image::from_fn(ir.width(), ir.height(), |x, y| {
        let v = ir.pixel(x, y).map_or(0, |p| p[0]) as f64;
        if span <= 0.0 {
            0
        } else {
            ((v - lo) / span * 255.0).round().clamp(0.0, 255.0) as u8
        }
    })
}
