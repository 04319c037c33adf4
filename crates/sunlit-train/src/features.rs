//! What training needs from a HOG implementation, as a small trait so the trainer does not depend on how the
//! descriptor is computed (the `sunlit-hog` adapter lives in [`crate::hog`]; tests use a toy extractor).

use crate::svm::LinearSvm;
use crate::{Result, TrainError};
use sunlit_core::{BBox, Image, Rgb8};

/// One scored window of a multi-scale scan.
#[derive(Debug, Clone, PartialEq)]
pub struct Hit {
    /// The window in input-image pixels.
    pub window: BBox,
    /// Its score (`w·x + bias`).
    pub score: f64,
    /// Its descriptor, when the scan was asked to keep it.
    pub descriptor: Option<Vec<f32>>,
}

/// Result of scanning one image at all pyramid scales.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scan {
    /// Windows scoring at least the threshold, highest score first.
    pub hits: Vec<Hit>,
    /// Windows scored in total (for false positives per window).
    pub windows: usize,
}

/// Window descriptors and multi-scale scoring.
pub trait WindowFeatures: Sync {
    /// Detector window `(width, height)`.
    fn window(&self) -> (usize, usize);
    /// Descriptor length.
    fn dim(&self) -> usize;
    /// Descriptors of the windows whose top-left corners are `origins` in `image` (pixels around a window are the
    /// image's own, as when the detector scans). Origins must lie on the extractor's grid (multiples of 8 for HOG).
    fn descriptors(&self, image: &Image<Rgb8>, origins: &[(usize, usize)])
        -> Result<Vec<Vec<f32>>>;
    /// Scores every window of the image pyramid with `model`; keeps those scoring `>= threshold` (the
    /// `keep_descriptors` best of them with their descriptors).
    fn scan(
        &self,
        image: &Image<Rgb8>,
        model: &LinearSvm,
        threshold: f64,
        keep_descriptors: usize,
    ) -> Result<Scan>;
    /// Full detection (multi-scale, grouped) with the same settings for every model: windows found.
    fn detect(&self, image: &Image<Rgb8>, model: &LinearSvm) -> Result<Vec<(BBox, f64)>>;
}

/// Bilinear resize with half-pixel centres (as OpenCV's `INTER_LINEAR` on upscaling), rounding to 8 bits.
pub fn resize_rgb(img: &Image<Rgb8>, width: usize, height: usize) -> Result<Image<Rgb8>> {
    let (w, h) = img.size();
    if w == 0 || h == 0 || width == 0 || height == 0 {
        return Err(TrainError::Invalid {
            field: "resize",
            reason: format!("cannot resize {w}x{h} to {width}x{height}"),
        });
    }
    let src = img.as_slice();
    let taps = |dst: usize, src_n: usize| -> Vec<(usize, usize, f32)> {
        let s = src_n as f64 / dst as f64;
        (0..dst)
            .map(|i| {
                let f = ((i as f64 + 0.5) * s - 0.5).max(0.0);
                let i0 = (f.floor() as usize).min(src_n - 1);
                let i1 = (i0 + 1).min(src_n - 1);
                (i0, i1, (f - i0 as f64).clamp(0.0, 1.0) as f32)
            })
            .collect()
    };
    let tx = taps(width, w);
    let ty = taps(height, h);
    let mut out = vec![0u8; width * height * 3];
    for (y, &(y0, y1, fy)) in ty.iter().enumerate() {
        for (x, &(x0, x1, fx)) in tx.iter().enumerate() {
            for c in 0..3 {
                let p = |xx: usize, yy: usize| src[(yy * w + xx) * 3 + c] as f32;
                let top = p(x0, y0) * (1.0 - fx) + p(x1, y0) * fx;
                let bot = p(x0, y1) * (1.0 - fx) + p(x1, y1) * fx;
                out[(y * width + x) * 3 + c] =
                    (top * (1.0 - fy) + bot * fy).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
    Ok(Image::from_vec(width, height, out)?)
}

/// Pyramid scales as OpenCV's `detectMultiScale` builds them: `step^k` while the rounded level still holds the window.
pub fn pyramid_scales(image: (usize, usize), window: (usize, usize), step: f64) -> Vec<f64> {
    let mut scales = Vec::new();
    let mut s = 1.0f64;
    while scales.len() < 64 {
        let (lw, lh) = (
            (image.0 as f64 / s).round() as usize,
            (image.1 as f64 / s).round() as usize,
        );
        if lw < window.0 || lh < window.1 {
            break;
        }
        scales.push(s);
        if step <= 1.0 {
            break;
        }
        s *= step;
    }
    scales
}

/// Cuts `w x h` pixels at `(x, y)` out of `img`.
pub fn crop_rgb(img: &Image<Rgb8>, x: usize, y: usize, w: usize, h: usize) -> Result<Image<Rgb8>> {
    if x + w > img.width() || y + h > img.height() {
        return Err(TrainError::Invalid {
            field: "crop",
            reason: format!(
                "{w}x{h} at ({x}, {y}) leaves the {}x{} image",
                img.width(),
                img.height()
            ),
        });
    }
    let mut out = Vec::with_capacity(w * h * 3);
    for row in img.rows().skip(y).take(h) {
        out.extend_from_slice(&row[x * 3..(x + w) * 3]);
    }
    Ok(Image::from_vec(w, h, out)?)
}

/// The image mirrored left–right.
pub fn mirror_rgb(img: &Image<Rgb8>) -> Image<Rgb8> {
    let w = img.width();
    let mut out = Vec::with_capacity(img.as_slice().len());
    for row in img.rows() {
        for x in (0..w).rev() {
            out.extend_from_slice(&row[x * 3..x * 3 + 3]);
        }
    }
    Image::from_vec(w, img.height(), out).unwrap_or_else(|_| img.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pyramid_matches_opencv_level_counts() {
        // Counts measured from OpenCV (peer notes): 640x480 → 28 levels, 1920x1080 → 44, 512x424 → 25.
        assert_eq!(pyramid_scales((640, 480), (64, 128), 1.05).len(), 28);
        assert_eq!(pyramid_scales((1920, 1080), (64, 128), 1.05).len(), 44);
        assert_eq!(pyramid_scales((512, 424), (64, 128), 1.05).len(), 25);
        assert!(pyramid_scales((63, 500), (64, 128), 1.05).is_empty());
    }

    #[test]
    fn resize_crop_mirror() {
        let img = Image::<Rgb8>::from_vec(2, 1, vec![0, 0, 0, 200, 100, 50]).unwrap();
        let up = resize_rgb(&img, 4, 1).unwrap();
        assert_eq!(
            up.as_slice(),
            &[0, 0, 0, 50, 25, 13, 150, 75, 38, 200, 100, 50]
        );
        assert_eq!(
            resize_rgb(&up, 2, 1).unwrap().as_slice(),
            &[25, 13, 7, 175, 88, 44]
        );
        assert!(resize_rgb(&img, 0, 1).is_err());
        assert_eq!(mirror_rgb(&img).as_slice(), &[200, 100, 50, 0, 0, 0]);
        assert_eq!(
            crop_rgb(&up, 1, 0, 2, 1).unwrap().as_slice(),
            &[50, 25, 13, 150, 75, 38]
        );
        assert!(crop_rgb(&up, 3, 0, 2, 1).is_err());
    }
}
