//! 16-bit infrared to 8-bit grey for HOG.
//!
//! Rule (documented, configurable): pick a range `[lo, hi]` of raw IR values, either robust percentiles of
//! the frame's histogram (default p1 .. p99.5, zeros ignored: Kinect v2 reports 0 for invalid pixels) or
//! fixed values; map `v` to `round(255 * clamp((v - lo) / (hi - lo), 0, 1) ^ gamma)`. Default gamma 0.5
//! lifts the dark majority of Kinect v2 IR (which spans 0..65535 with most content low). A constant or
//! all-zero frame has `hi <= lo` and maps to 0 everywhere: never NaN, never a panic.
use sunlit_core::{Gray8, Image, ImageView, Ir16};

use crate::error::{HogError, Result};

/// Where the 8-bit range comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IrRange {
    /// Percentiles (0..=100) of the frame's non-ignored pixels.
    Percentile {
        /// Percentile mapped to 0.
        low: f64,
        /// Percentile mapped to 255 (> `low`).
        high: f64,
    },
    /// Fixed raw values.
    Fixed {
        /// Raw IR value mapped to 0.
        low: u16,
        /// Raw IR value mapped to 255 (> `low`).
        high: u16,
    },
}

/// A validated IR → 8-bit mapping. `Default`: percentiles 1 .. 99.5, gamma 0.5, zeros ignored.
///
/// ```
/// use sunlit_core::{Image, Ir16};
/// use sunlit_hog::{ir_to_gray8, IrMapping};
/// let ir = Image::<Ir16>::from_fn(100, 1, |x, _| (x * 100) as u16);
/// let g = ir_to_gray8(&ir, &IrMapping::default());
/// assert_eq!(g.get(0, 0), Some(0));
/// assert_eq!(g.get(99, 0), Some(255));
/// assert!(IrMapping::new(sunlit_hog::IrRange::Percentile { low: 50.0, high: 10.0 }, 1.0, true).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrMapping {
    range: IrRange,
    gamma: f64,
    ignore_zero: bool,
}

impl Default for IrMapping {
    fn default() -> Self {
        Self {
            range: IrRange::Percentile {
                low: 1.0,
                high: 99.5,
            },
            gamma: 0.5,
            ignore_zero: true,
        }
    }
}

impl IrMapping {
    /// Checks the range (percentiles in 0..=100 with low < high; fixed low < high) and gamma (in (0, 10]).
    pub fn new(range: IrRange, gamma: f64, ignore_zero: bool) -> Result<Self> {
        let bad =
            |field: &'static str, reason: String| Err(HogError::InvalidParam { field, reason });
        match range {
            IrRange::Percentile { low, high }
                if !(low.is_finite()
                    && high.is_finite()
                    && 0.0 <= low
                    && low < high
                    && high <= 100.0) =>
            {
                return bad(
                    "ir percentiles",
                    format!("{low}..{high} must satisfy 0 <= low < high <= 100"),
                )
            }
            IrRange::Fixed { low, high } if low >= high => {
                return bad("ir range", format!("{low}..{high} must satisfy low < high"))
            }
            _ => {}
        }
        if !(gamma.is_finite() && gamma > 0.0 && gamma <= 10.0) {
            return bad("ir gamma", format!("{gamma} must be in (0, 10]"));
        }
        Ok(Self {
            range,
            gamma,
            ignore_zero,
        })
    }
    /// Where the 8-bit range comes from.
    pub fn range(&self) -> IrRange {
        self.range
    }
    /// Exponent applied to the normalised value (0..=1) before scaling to 0..=255; < 1 brightens dark pixels.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }
    /// True when pixels of 0 (no return) are left out of the percentiles.
    pub fn ignore_zero(&self) -> bool {
        self.ignore_zero
    }

    /// The raw `[lo, hi]` this mapping uses for `ir`.
    pub fn bounds(&self, ir: &Image<Ir16>) -> (u16, u16) {
        self.bounds_of(ir.as_slice())
    }

    fn bounds_of(&self, ir: &[u16]) -> (u16, u16) {
        match self.range {
            IrRange::Fixed { low, high } => (low, high),
            IrRange::Percentile { low, high } => {
                let mut hist = vec![0u32; 65536];
                let mut n = 0u64;
                for &v in ir {
                    if v != 0 || !self.ignore_zero {
                        hist[v as usize] += 1;
                        n += 1;
                    }
                }
                if n == 0 {
                    return (0, 0);
                }
                let at = |p: f64| -> u16 {
                    // Smallest value whose cumulative count reaches p% of the pixels.
                    let target = ((p / 100.0) * n as f64).ceil().max(1.0) as u64;
                    let mut c = 0u64;
                    for (v, &h) in hist.iter().enumerate() {
                        c += h as u64;
                        if c >= target {
                            return v as u16;
                        }
                    }
                    u16::MAX
                };
                (at(low), at(high))
            }
        }
    }
}

/// Maps 16-bit IR to 8-bit grey by `mapping` (see the module docs for the rule).
pub fn ir_to_gray8(ir: &Image<Ir16>, mapping: &IrMapping) -> Image<Gray8> {
    ir_to_gray8_view(ir.view(), mapping)
}

/// [`ir_to_gray8`] on borrowed pixels (read in place, not copied).
pub fn ir_to_gray8_view(ir: ImageView<'_, Ir16>, mapping: &IrMapping) -> Image<Gray8> {
    let (lo, hi) = mapping.bounds_of(ir.as_slice());
    let mut out = vec![0u8; ir.len()];
    if hi > lo {
        let span = (hi - lo) as f64;
        let lut: Vec<u8> = (0..=(hi - lo) as usize)
            .map(|d| {
                (255.0 * (d as f64 / span).powf(mapping.gamma))
                    .round()
                    .clamp(0.0, 255.0) as u8
            })
            .collect();
        for (o, &v) in out.iter_mut().zip(ir.as_slice()) {
            *o = if v <= lo {
                0
            } else if v >= hi {
                255
            } else {
                lut[(v - lo) as usize]
            };
        }
    }
    Image::from_vec(ir.width(), ir.height(), out)
        .unwrap_or_else(|_| Image::new(ir.width(), ir.height()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_and_zero_frames_are_black() {
        for v in [0u16, 7, 65535] {
            let ir = Image::<Ir16>::filled(8, 4, v);
            assert!(ir_to_gray8(&ir, &IrMapping::default())
                .as_slice()
                .iter()
                .all(|&g| g == 0));
        }
        assert_eq!(
            ir_to_gray8(&Image::<Ir16>::new(0, 0), &IrMapping::default()).len(),
            0
        );
    }

    #[test]
    fn percentiles_ignore_outliers_and_zeros() {
        // 1000 pixels 100..1099 plus one hot pixel and many zeros.
        let mut v: Vec<u16> = (100..1100).collect();
        v.push(60000);
        v.extend(std::iter::repeat_n(0, 500));
        let ir = Image::<Ir16>::from_vec(v.len(), 1, v).unwrap();
        let m = IrMapping::new(
            IrRange::Percentile {
                low: 1.0,
                high: 99.5,
            },
            1.0,
            true,
        )
        .unwrap();
        let (lo, hi) = m.bounds(&ir);
        // 1001 valid pixels: the 11th smallest (ceil 1 %) and the 996th (ceil 99.5 %).
        assert_eq!(lo, 110);
        assert_eq!(hi, 1095);
        let g = ir_to_gray8(&ir, &m);
        assert_eq!(g.get(1000, 0), Some(255)); // the hot pixel saturates instead of setting the scale
        assert_eq!(
            g.get(600, 0),
            Some(((600.0 + 100.0 - 110.0) / 985.0 * 255.0f64).round() as u8)
        );
    }

    #[test]
    fn fixed_range_with_gamma() {
        let ir = Image::<Ir16>::from_vec(3, 1, vec![0, 250, 1000]).unwrap();
        let m = IrMapping::new(IrRange::Fixed { low: 0, high: 1000 }, 0.5, false).unwrap();
        assert_eq!(ir_to_gray8(&ir, &m).as_slice(), &[0, 128, 255]);
        assert!(IrMapping::new(IrRange::Fixed { low: 5, high: 5 }, 1.0, true).is_err());
        assert!(IrMapping::new(IrRange::Fixed { low: 0, high: 5 }, f64::NAN, true).is_err());
    }
}
