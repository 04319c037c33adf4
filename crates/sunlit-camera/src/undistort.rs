//! Undistortion maps: for every pixel of an undistorted target camera, where to sample the distorted source image.

use sunlit_core::{DepthMm, Gray8, Image, Pixel, Rgb8};

use crate::{CameraModel, Intrinsics, Result};

/// A lookup table from target pixels to source (distorted) pixel coordinates, like OpenCV's
/// `initUndistortRectifyMap(K, D, R = I, target, size, CV_32FC1)`: target pixel `(u, v)` → ray
/// `((u - cx') / fx', (v - cy') / fy')` → distorted by the source lens → source pixel.
///
/// ```
/// use sunlit_camera::{CameraModel, Distortion, Intrinsics, UndistortMap};
/// use sunlit_core::{DepthMm, Image};
/// let k = Intrinsics::new(64, 48, 50.0, 50.0, 31.5, 23.5).unwrap();
/// let cam = CameraModel::new(k, Distortion { k1: -0.2, ..Distortion::default() });
/// let map = UndistortMap::new(&cam, &k);
/// // Barrel distortion: the undistorted corner is seen inside the distorted image.
/// let (sx, sy) = map.source(0, 0).unwrap();
/// assert!(sx > 0.5 && sy > 0.5);
/// let depth = Image::<DepthMm>::filled(64, 48, 1500);
/// let out = map.remap_depth(&depth).unwrap();
/// assert_eq!(out.get(32, 24), Some(1500));
/// assert!(map.remap_depth(&Image::<DepthMm>::new(10, 10)).is_err());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct UndistortMap {
    width: usize,
    height: usize,
    source: Intrinsics,
    map_x: Vec<f32>,
    map_y: Vec<f32>,
}

impl UndistortMap {
    /// The map from `target` (an undistorted pinhole camera, e.g. `camera.intrinsics` itself, or a scaled one) to
    /// `camera`'s distorted image.
    pub fn new(camera: &CameraModel, target: &Intrinsics) -> Self {
        let (w, h) = (target.width, target.height);
        let src = &camera.intrinsics;
        let mut map_x = Vec::with_capacity(w * h);
        let mut map_y = Vec::with_capacity(w * h);
        let xs: Vec<f64> = (0..w).map(|u| (u as f64 - target.cx) / target.fx).collect();
        for v in 0..h {
            let y = (v as f64 - target.cy) / target.fy;
            for &x in &xs {
                let (xd, yd) = camera.distortion.distort(x, y);
                map_x.push((src.fx * xd + src.cx) as f32);
                map_y.push((src.fy * yd + src.cy) as f32);
            }
        }
        Self {
            width: w,
            height: h,
            source: *src,
            map_x,
            map_y,
        }
    }

    /// Target size `(width, height)`.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// Source image size `(width, height)` the map expects.
    pub fn source_size(&self) -> (usize, usize) {
        (self.source.width, self.source.height)
    }

    /// Source x coordinate for each target pixel, row-major.
    pub fn map_x(&self) -> &[f32] {
        &self.map_x
    }

    /// Source y coordinate for each target pixel, row-major.
    pub fn map_y(&self) -> &[f32] {
        &self.map_y
    }

    /// Source coordinates of target pixel `(x, y)`; `None` outside the target.
    pub fn source(&self, x: usize, y: usize) -> Option<(f32, f32)> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = y * self.width + x;
        Some((self.map_x[i], self.map_y[i]))
    }

    fn check<P: Pixel>(&self, what: &str, img: &Image<P>) -> Result<()> {
        self.source
            .check_image_size(what, img.width(), img.height())
    }

    /// Depth resampled by nearest neighbour (depth must not be blended across edges); 0 where the source pixel
    /// falls outside the image.
    pub fn remap_depth(&self, src: &Image<DepthMm>) -> Result<Image<DepthMm>> {
        self.check("depth to undistort", src)?;
        let (sw, sh) = (src.width(), src.height());
        let data = src.as_slice();
        let out = self
            .map_x
            .iter()
            .zip(&self.map_y)
            .map(|(&x, &y)| {
                // cvRound (half to even, as cv::remap's INTER_NEAREST) by the 1.5 * 2^23 trick; f32::round would be
                // a libm call without SSE4.1.
                const MAGIC: f32 = 12_582_912.0;
                if x > -1.0 && y > -1.0 && x < sw as f32 && y < sh as f32 {
                    let (xi, yi) = (
                        ((x + MAGIC) - MAGIC) as isize,
                        ((y + MAGIC) - MAGIC) as isize,
                    );
                    if xi >= 0 && yi >= 0 && (xi as usize) < sw && (yi as usize) < sh {
                        return data[yi as usize * sw + xi as usize];
                    }
                }
                0
            })
            .collect();
        Ok(Image::from_vec(self.width, self.height, out)
            .unwrap_or_else(|_| Image::new(self.width, self.height)))
    }

    /// 8-bit grey resampled bilinearly (as `cv::remap` with `INTER_LINEAR`, `BORDER_CONSTANT` 0).
    pub fn remap_gray(&self, src: &Image<Gray8>) -> Result<Image<Gray8>> {
        self.check("grey image to undistort", src)?;
        Ok(self.bilinear::<Gray8, 1>(src))
    }

    /// RGB resampled bilinearly per channel (as `cv::remap` with `INTER_LINEAR`, `BORDER_CONSTANT` 0).
    pub fn remap_rgb(&self, src: &Image<Rgb8>) -> Result<Image<Rgb8>> {
        self.check("colour image to undistort", src)?;
        Ok(self.bilinear::<Rgb8, 3>(src))
    }

    fn bilinear<P: Pixel<Channel = u8>, const C: usize>(&self, src: &Image<P>) -> Image<P> {
        let (sw, sh) = (src.width(), src.height());
        let data = src.as_slice();
        let mut out = vec![0u8; self.width * self.height * C];
        if sw == 0 || sh == 0 {
            // Only reachable with hand-built (unvalidated) intrinsics.
            return Image::from_vec(self.width, self.height, out)
                .unwrap_or_else(|_| Image::new(self.width, self.height));
        }
        let (fw, fh) = (sw as f32, sh as f32);
        // Weights in 1/32 pixel steps, integer arithmetic: the same sums as cv::remap (INTER_BITS = 5). Like it, with
        // BORDER_CONSTANT 0 a sample within one pixel outside the image blends with black.
        for (i, (&x, &y)) in self.map_x.iter().zip(&self.map_y).enumerate() {
            if !(x > -1.0 && y > -1.0 && x < fw && y < fh) {
                continue;
            }
            // cvRound(x * 32): round half to even by the 1.5 * 2^23 trick (|x * 32| < 2^22 here).
            const MAGIC: f32 = 12_582_912.0;
            let qx = ((x * 32.0 + MAGIC) - MAGIC) as i32;
            let qy = ((y * 32.0 + MAGIC) - MAGIC) as i32;
            let (x0, y0) = ((qx >> 5) as isize, (qy >> 5) as isize);
            let (ax, ay) = ((qx & 31) as u32, (qy & 31) as u32);
            let w = [
                (32 - ax) * (32 - ay),
                ax * (32 - ay),
                (32 - ax) * ay,
                ax * ay,
            ];
            let stride = sw * C;
            if x0 >= 0 && y0 >= 0 && (x0 as usize) + 1 < sw && (y0 as usize) + 1 < sh {
                // Interior: all four neighbours exist (almost every pixel).
                let i00 = (y0 as usize * sw + x0 as usize) * C;
                let (q0, q1) = (
                    &data[i00..i00 + 2 * C],
                    &data[i00 + stride..i00 + stride + 2 * C],
                );
                let o = &mut out[i * C..i * C + C];
                for c in 0..C {
                    let v = 512
                        + w[0] * q0[c] as u32
                        + w[1] * q0[C + c] as u32
                        + w[2] * q1[c] as u32
                        + w[3] * q1[C + c] as u32;
                    o[c] = (v >> 10) as u8;
                }
                continue;
            }
            let corners = [(x0, y0), (x0 + 1, y0), (x0, y0 + 1), (x0 + 1, y0 + 1)];
            let idx = corners.map(|(cx, cy)| {
                (cx >= 0 && cy >= 0 && (cx as usize) < sw && (cy as usize) < sh)
                    .then(|| (cy as usize * sw + cx as usize) * C)
            });
            for c in 0..C {
                let mut v = 512;
                for (wk, ik) in w.iter().zip(&idx) {
                    if let Some(ik) = ik {
                        v += wk * data[ik + c] as u32;
                    }
                }
                out[i * C + c] = (v >> 10) as u8;
            }
        }
        Image::from_vec(self.width, self.height, out)
            .unwrap_or_else(|_| Image::new(self.width, self.height))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Distortion;

    fn kinect_ir() -> CameraModel {
        // calib_ir.yaml of sensor 001530565347.
        let k = Intrinsics::new(512, 424, 364.967317, 365.517374, 257.188112, 210.766338).unwrap();
        CameraModel::new(
            k,
            Distortion {
                k1: 0.131306,
                k2: -0.565426,
                p1: -8.05206e-4,
                p2: 8.97959e-4,
                k3: 0.745149,
            },
        )
    }

    #[test]
    fn map_points_at_the_distorted_pixel_of_the_same_ray() {
        let cam = kinect_ir();
        let map = UndistortMap::new(&cam, &cam.intrinsics);
        for (u, v) in [(0usize, 0usize), (511, 423), (256, 212), (100, 300)] {
            let (sx, sy) = map.source(u, v).unwrap();
            // The undistorted pixel (u, v) is the ray that the distorted pixel (sx, sy) sees.
            let (x, y) = cam.ray(sx as f64, sy as f64);
            let k = &cam.intrinsics;
            assert!(
                (x * k.fx + k.cx - u as f64).abs() < 1e-3
                    && (y * k.fy + k.cy - v as f64).abs() < 1e-3,
                "{u},{v}: source ({sx}, {sy}), back at ({}, {})",
                x * k.fx + k.cx,
                y * k.fy + k.cy
            );
        }
        assert_eq!(map.source(512, 0), None);
        assert_eq!(map.map_x().len(), 512 * 424);
    }

    #[test]
    fn remaps_with_identity_and_scaled_targets() {
        let k = Intrinsics::new(8, 6, 10.0, 10.0, 3.5, 2.5).unwrap();
        let cam = CameraModel::new(k, Distortion::default());
        let map = UndistortMap::new(&cam, &k);
        let depth = Image::<DepthMm>::from_fn(8, 6, |x, y| (y * 8 + x) as u16 + 1);
        assert_eq!(map.remap_depth(&depth).unwrap(), depth);
        let rgb = Image::<Rgb8>::from_vec(8, 6, (0..144).map(|i| i as u8).collect()).unwrap();
        assert_eq!(map.remap_rgb(&rgb).unwrap(), rgb);
        // Twice the resolution: target pixel (1, 0) is source x = 0.25 → a quarter of the way to the next pixel.
        let gray = Image::<Gray8>::from_fn(8, 6, |x, _| (x * 40) as u8);
        let big = UndistortMap::new(&cam, &k.scaled_to(16, 12).unwrap());
        let out = big.remap_gray(&gray).unwrap();
        assert_eq!(out.size(), (16, 12));
        assert_eq!(out.get(3, 4), Some(50)); // x = 1.25 → 40 + 0.25 * 40
        assert_eq!(out.get(0, 4), Some(0)); // x = -0.25: outside
        let e = big.remap_gray(&Image::<Gray8>::new(16, 12)).unwrap_err();
        assert!(e.to_string().contains("8x6"), "{e}");
    }
}
