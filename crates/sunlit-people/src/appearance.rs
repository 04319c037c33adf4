//! The appearance cue: a colour histogram of the torso (the shirt), compared by Bhattacharyya distance.
//!
//! Bins: 12 hues × 2 saturations for coloured pixels (S ≥ 0.25, V ≥ 0.15), plus 4 brightness bins for greys and
//! near-blacks, so black, grey and white clothes are told apart too. 28 bins, normalised to sum 1.

use serde::{Deserialize, Serialize};
use sunlit_core::{BBox, Image, Rgb8};

/// Number of bins of a [`ColorHistogram`].
pub const HISTOGRAM_BINS: usize = 28;
const HUES: usize = 12;

/// A normalised colour histogram (sums to 1).
///
/// ```
/// use sunlit_people::ColorHistogram;
/// let red = ColorHistogram::from_pixels(&[[200, 20, 20]; 10]).unwrap();
/// let blue = ColorHistogram::from_pixels(&[[20, 20, 200]; 10]).unwrap();
/// assert_eq!(red.bhattacharyya(&red), 0.0);
/// assert_eq!(red.bhattacharyya(&blue), 1.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ColorHistogram {
    bins: [f64; HISTOGRAM_BINS],
}

fn bin_of(p: [u8; 3]) -> usize {
    let (r, g, b) = (
        p[0] as f64 / 255.0,
        p[1] as f64 / 255.0,
        p[2] as f64 / 255.0,
    );
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let c = max - min;
    let s = if max > 0.0 { c / max } else { 0.0 };
    if s < 0.25 || max < 0.15 {
        return HUES * 2 + ((max * 4.0) as usize).min(3);
    }
    let h = if max == r {
        ((g - b) / c).rem_euclid(6.0)
    } else if max == g {
        (b - r) / c + 2.0
    } else {
        (r - g) / c + 4.0
    }; // 0..6
    let hb = ((h / 6.0 * HUES as f64) as usize).min(HUES - 1);
    let sb = usize::from(s >= 0.6);
    hb * 2 + sb
}

impl ColorHistogram {
    /// Histogram of a set of RGB pixels; `None` when empty.
    pub fn from_pixels(pixels: &[[u8; 3]]) -> Option<Self> {
        Self::from_iter(pixels.iter().copied())
    }

    fn from_iter(it: impl Iterator<Item = [u8; 3]>) -> Option<Self> {
        let mut bins = [0.0; HISTOGRAM_BINS];
        let mut n = 0usize;
        for p in it {
            bins[bin_of(p)] += 1.0;
            n += 1;
        }
        if n == 0 {
            return None;
        }
        bins.iter_mut().for_each(|b| *b /= n as f64);
        Some(Self { bins })
    }

    /// From raw bin weights (any non-negative finite values, not all zero); normalised.
    pub fn from_bins(raw: [f64; HISTOGRAM_BINS]) -> Option<Self> {
        if raw.iter().any(|v| !v.is_finite() || *v < 0.0) {
            return None;
        }
        let s: f64 = raw.iter().sum();
        if s.is_nan() || s <= 0.0 {
            return None;
        }
        Some(Self {
            bins: raw.map(|v| v / s),
        })
    }

    /// Histogram of the torso of a person box on `image`: the middle half of its width, from 20% to 50% of its
    /// height (the shirt, below the head and above the belt). At most ~1,000 pixels are sampled. `None` when the
    /// region is outside the image.
    pub fn from_torso(image: &Image<Rgb8>, person: &BBox) -> Option<Self> {
        let region = BBox::new(
            person.x + 0.25 * person.w,
            person.y + 0.2 * person.h,
            0.5 * person.w,
            0.3 * person.h,
        );
        Self::from_region(image, &region)
    }

    /// Histogram of the pixels of `region` (clipped to the image), subsampled to at most ~1,000 pixels.
    pub fn from_region(image: &Image<Rgb8>, region: &BBox) -> Option<Self> {
        if !region.is_valid() {
            return None;
        }
        let r = region.clip(image.width() as f64, image.height() as f64)?;
        let (x0, y0) = (r.x.floor() as usize, r.y.floor() as usize);
        let (x1, y1) = (
            (r.right().ceil() as usize).min(image.width()),
            (r.bottom().ceil() as usize).min(image.height()),
        );
        let area = (x1.saturating_sub(x0)) * (y1.saturating_sub(y0));
        let step = ((area as f64 / 1000.0).sqrt().ceil() as usize).max(1);
        let data = image.as_slice();
        let w = image.width();
        let it = (y0..y1).step_by(step).flat_map(move |y| {
            (x0..x1).step_by(step).map(move |x| {
                let i = (y * w + x) * 3;
                [data[i], data[i + 1], data[i + 2]]
            })
        });
        Self::from_iter(it)
    }

    /// The normalised bin weights (they sum to 1).
    pub fn bins(&self) -> &[f64; HISTOGRAM_BINS] {
        &self.bins
    }

    /// Bhattacharyya distance `sqrt(1 − Σ sqrt(p q))`, 0 = identical, 1 = disjoint (OpenCV's HISTCMP_BHATTACHARYYA
    /// for normalised histograms).
    pub fn bhattacharyya(&self, other: &ColorHistogram) -> f64 {
        let bc: f64 = self
            .bins
            .iter()
            .zip(&other.bins)
            .map(|(p, q)| (p * q).sqrt())
            .sum();
        (1.0 - bc).max(0.0).sqrt()
    }

    /// Moves this histogram towards `other` by `alpha` (0 = keep, 1 = replace).
    pub fn blend(&mut self, other: &ColorHistogram, alpha: f64) {
        let a = alpha.clamp(0.0, 1.0);
        for (s, o) in self.bins.iter_mut().zip(&other.bins) {
            *s = (1.0 - a) * *s + a * o;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_cover_hue_saturation_and_greys() {
        assert_eq!(bin_of([255, 0, 0]), 1);
        assert_eq!(bin_of([255, 140, 140]), 0); // pale red, S ≈ 0.45
        assert_eq!(bin_of([0, 0, 255]), 17); // hue 240° → bin 8, saturated
        assert_eq!(bin_of([0, 0, 0]), 24);
        assert_eq!(bin_of([255, 255, 255]), 27);
        assert_eq!(bin_of([128, 128, 128]), 26);
    }

    #[test]
    fn torso_region_and_blend() {
        // Left half red, right half blue; a box over the left half sees red only.
        let img = Image::<Rgb8>::from_vec(
            100,
            100,
            (0..100 * 100)
                .flat_map(|i| {
                    if i % 100 < 50 {
                        [220, 10, 10]
                    } else {
                        [10, 10, 220]
                    }
                })
                .collect(),
        )
        .unwrap();
        let h = ColorHistogram::from_torso(&img, &BBox::new(0.0, 0.0, 40.0, 100.0)).unwrap();
        assert_eq!(h.bins()[1], 1.0);
        let mixed = ColorHistogram::from_region(&img, &BBox::new(0.0, 0.0, 100.0, 100.0)).unwrap();
        assert!((mixed.bins()[1] - 0.5).abs() < 0.05 && (mixed.bins()[17] - 0.5).abs() < 0.05);
        assert!(ColorHistogram::from_torso(&img, &BBox::new(500.0, 0.0, 10.0, 10.0)).is_none());
        let mut a = h;
        a.blend(&mixed, 1.0);
        assert_eq!(a, mixed);
        let d = h.bhattacharyya(&mixed);
        assert!((d - (1.0 - 0.5f64.sqrt()).sqrt()).abs() < 0.05, "{d}");
        assert!(ColorHistogram::from_bins([0.0; HISTOGRAM_BINS]).is_none());
    }
}
