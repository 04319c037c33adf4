//! HOG parameters (OpenCV's `HOGDescriptor` fields) and their validated form.
use crate::error::{HogError, Result};

/// HOG descriptor parameters, named as in OpenCV. `Default` equals OpenCV's `HOGDescriptor()`.
///
/// ```
/// let p = sunlit_hog::HogParams::default();
/// let spec = p.validate().unwrap();
/// assert_eq!(spec.descriptor_len(), 3780);
/// ```
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HogParams {
    /// Detection window `(width, height)` in pixels.
    pub window: (usize, usize),
    /// Block size in pixels.
    pub block: (usize, usize),
    /// Step between blocks in pixels.
    pub block_stride: (usize, usize),
    /// Cell size in pixels.
    pub cell: (usize, usize),
    /// Orientation bins per cell.
    pub nbins: usize,
    /// Signed gradients (0..360°) instead of unsigned (0..180°).
    pub signed_gradient: bool,
    /// Square-root gamma correction of the input before differentiation.
    pub gamma_correction: bool,
    /// Gaussian block weighting sigma; `None` = OpenCV's default `(block.w + block.h) / 8`.
    pub win_sigma: Option<f64>,
    /// L2-Hys clipping threshold.
    pub l2hys_threshold: f32,
}

impl Default for HogParams {
    fn default() -> Self {
        Self {
            window: (64, 128),
            block: (16, 16),
            block_stride: (8, 8),
            cell: (8, 8),
            nbins: 9,
            signed_gradient: false,
            gamma_correction: true,
            win_sigma: None,
            l2hys_threshold: 0.2,
        }
    }
}

impl HogParams {
    /// OpenCV's Daimler set-up, `HOGDescriptor((48,96),(16,16),(8,8),(8,8),9)`: that full constructor leaves
    /// gamma correction **off** in OpenCV 4.x (on in 5.x); the 4.x behaviour is what users of the model get.
    pub fn daimler() -> Self {
        Self {
            window: (48, 96),
            gamma_correction: false,
            ..Self::default()
        }
    }

    /// Checks every field once and precomputes the tables the descriptor needs.
    pub fn validate(&self) -> Result<HogSpec> {
        let bad =
            |field: &'static str, reason: String| Err(HogError::InvalidParam { field, reason });
        let pos = |v: (usize, usize)| v.0 > 0 && v.1 > 0 && v.0 <= 4096 && v.1 <= 4096;
        for (field, v) in [
            ("window", self.window),
            ("block", self.block),
            ("block_stride", self.block_stride),
            ("cell", self.cell),
        ] {
            if !pos(v) {
                return bad(field, format!("{v:?} must be positive and at most 4096"));
            }
        }
        if !self.block.0.is_multiple_of(self.cell.0) || !self.block.1.is_multiple_of(self.cell.1) {
            return bad(
                "block",
                format!(
                    "{:?} is not a multiple of the cell size {:?}",
                    self.block, self.cell
                ),
            );
        }
        if self.block.0 > self.window.0 || self.block.1 > self.window.1 {
            return bad(
                "block",
                format!(
                    "{:?} is larger than the window {:?}",
                    self.block, self.window
                ),
            );
        }
        if !(self.window.0 - self.block.0).is_multiple_of(self.block_stride.0)
            || !(self.window.1 - self.block.1).is_multiple_of(self.block_stride.1)
        {
            return bad(
                "block_stride",
                format!(
                    "{:?} does not tile window {:?} with block {:?}",
                    self.block_stride, self.window, self.block
                ),
            );
        }
        if self.nbins == 0 || self.nbins > 255 {
            return bad("nbins", format!("{} must be in 1..=255", self.nbins));
        }
        if !(self.l2hys_threshold.is_finite() && self.l2hys_threshold > 0.0) {
            return bad(
                "l2hys_threshold",
                format!("{} must be finite and positive", self.l2hys_threshold),
            );
        }
        let sigma = match self.win_sigma {
            Some(s) if s.is_finite() && s > 0.0 => s,
            Some(s) if s < 0.0 => (self.block.0 + self.block.1) as f64 / 8.0, // OpenCV: negative = default
            Some(s) => return bad("win_sigma", format!("{s} must be finite and non-zero")),
            None => (self.block.0 + self.block.1) as f64 / 8.0,
        };
        let ncells = (self.block.0 / self.cell.0, self.block.1 / self.cell.1);
        let blocks_per_window = (
            (self.window.0 - self.block.0) / self.block_stride.0 + 1,
            (self.window.1 - self.block.1) / self.block_stride.1 + 1,
        );
        let block_len = self.nbins * ncells.0 * ncells.1;
        // Separable block weights: Gaussian (centred at pixel block/2, as OpenCV) times the tent cell weight.
        let scale = 1.0f32 / (sigma as f32 * sigma as f32 * 2.0);
        #[allow(clippy::needless_range_loop)]
        let axis = |bsize: usize, csize: usize, nc: usize| -> Vec<Vec<f32>> {
            let half = bsize as f32 * 0.5;
            let mut w = vec![vec![0f32; bsize]; nc];
            for t in 0..bsize {
                let d = t as f32 - half;
                let g = (-(d * d) * scale).exp();
                let c = (t as f32 + 0.5) / csize as f32 - 0.5;
                let c0 = c.floor();
                let frac = c - c0;
                let c0 = c0 as i64;
                if c0 >= 0 && (c0 as usize) < nc {
                    w[c0 as usize][t] = g * (1.0 - frac);
                }
                if c0 + 1 >= 0 && ((c0 + 1) as usize) < nc {
                    w[(c0 + 1) as usize][t] = g * frac;
                }
            }
            w
        };
        let wx = axis(self.block.0, self.cell.0, ncells.0);
        let wy = axis(self.block.1, self.cell.1, ncells.1);
        let mut taps_x = Vec::new();
        for (c, col) in wx.iter().enumerate() {
            for (t, &w) in col.iter().enumerate() {
                if w != 0.0 {
                    taps_x.push((t, c, w));
                }
            }
        }
        let pi = std::f32::consts::PI;
        let angle_scale = if self.signed_gradient {
            self.nbins as f32 / (2.0 * pi)
        } else {
            self.nbins as f32 / pi
        };
        let mut lut = [0f32; 256];
        for (i, v) in lut.iter_mut().enumerate() {
            *v = if self.gamma_correction {
                (i as f32).sqrt()
            } else {
                i as f32
            };
        }
        Ok(HogSpec {
            params: self.clone(),
            sigma,
            ncells,
            blocks_per_window,
            block_len,
            taps_x,
            wy,
            angle_scale,
            lut,
        })
    }
}

/// Validated HOG parameters with precomputed tables. Build with [`HogParams::validate`].
#[derive(Debug, Clone, PartialEq)]
pub struct HogSpec {
    pub(crate) params: HogParams,
    pub(crate) sigma: f64,
    pub(crate) ncells: (usize, usize),
    pub(crate) blocks_per_window: (usize, usize),
    pub(crate) block_len: usize,
    /// Non-zero horizontal taps: (pixel offset in block, cell column, weight).
    pub(crate) taps_x: Vec<(usize, usize, f32)>,
    /// Vertical weights per cell row, one per pixel row of the block.
    pub(crate) wy: Vec<Vec<f32>>,
    pub(crate) angle_scale: f32,
    pub(crate) lut: [f32; 256],
}

impl HogSpec {
    /// The parameters this spec was built from.
    pub fn params(&self) -> &HogParams {
        &self.params
    }
    /// Window `(width, height)`.
    pub fn window(&self) -> (usize, usize) {
        self.params.window
    }
    /// Gaussian sigma actually used.
    pub fn win_sigma(&self) -> f64 {
        self.sigma
    }
    /// Values per block (`nbins * cells per block`).
    pub fn block_len(&self) -> usize {
        self.block_len
    }
    /// Blocks per window `(x, y)`.
    pub fn blocks_per_window(&self) -> (usize, usize) {
        self.blocks_per_window
    }
    /// Descriptor length of one window.
    pub fn descriptor_len(&self) -> usize {
        self.block_len * self.blocks_per_window.0 * self.blocks_per_window.1
    }
}

pub(crate) fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

pub(crate) fn gcd_pair(a: (usize, usize), b: (usize, usize)) -> (usize, usize) {
    (gcd(a.0, b.0), gcd(a.1, b.1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_match_opencv() {
        let s = HogParams::default().validate().unwrap();
        assert_eq!(s.descriptor_len(), 3780);
        assert_eq!(s.win_sigma(), 4.0);
        assert_eq!(s.blocks_per_window(), (7, 15));
        assert_eq!(
            HogParams::daimler().validate().unwrap().descriptor_len(),
            1980
        );
        // 16-px block, 8-px cells: 4 + 8 + 8 + 4 non-zero taps.
        assert_eq!(s.taps_x.len(), 24);
        assert!((s.lut[4] - 2.0).abs() < 1e-7);
    }

    #[test]
    fn bad_params_are_named() {
        let p = HogParams {
            block: (12, 16),
            ..HogParams::default()
        };
        let e = p.validate().unwrap_err();
        assert!(
            matches!(e, HogError::InvalidParam { field: "block", .. }),
            "{e}"
        );
        let p = HogParams {
            l2hys_threshold: f32::NAN,
            ..HogParams::default()
        };
        assert!(matches!(
            p.validate(),
            Err(HogError::InvalidParam {
                field: "l2hys_threshold",
                ..
            })
        ));
        let p = HogParams {
            nbins: 0,
            ..HogParams::default()
        };
        assert!(matches!(
            p.validate(),
            Err(HogError::InvalidParam { field: "nbins", .. })
        ));
        let p = HogParams {
            window: (60, 128),
            ..HogParams::default()
        };
        assert!(matches!(
            p.validate(),
            Err(HogError::InvalidParam {
                field: "block_stride",
                ..
            })
        ));
    }
}
