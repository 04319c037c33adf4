//! Public descriptor entry points on [`HogSpec`].
use sunlit_core::{Gray8, Image, ImageView, Rgb8};

use crate::error::{HogError, Result};
use crate::features::{block_map, BlockMap, Region, Src};
use crate::params::HogSpec;

impl HogSpec {
    fn check_step(&self, step: (usize, usize)) -> Result<()> {
        let bs = self.params.block_stride;
        if step.0 == 0
            || step.1 == 0
            || !bs.0.is_multiple_of(step.0)
            || !bs.1.is_multiple_of(step.1)
        {
            return Err(HogError::InvalidParam {
                field: "grid step",
                reason: format!("{step:?} must divide the block stride {bs:?}"),
            });
        }
        Ok(())
    }

    fn map(
        &self,
        src: Src<'_>,
        w: usize,
        h: usize,
        padding: (usize, usize),
        step: (usize, usize),
    ) -> Result<BlockMap> {
        self.check_step(step)?;
        if w == 0 || h == 0 {
            return Err(HogError::EmptyImage { what: "HOG input" });
        }
        let region = Region {
            x0: -(padding.0 as isize),
            y0: -(padding.1 as isize),
            w: w + 2 * padding.0,
            h: h + 2 * padding.1,
        };
        let (ww, wh) = self.window();
        if region.w < ww || region.h < wh {
            return Err(HogError::ImageTooSmall {
                what: "HOG input",
                width: w,
                height: h,
                win_width: ww,
                win_height: wh,
            });
        }
        block_map(self, src, w, h, region, step)
    }

    /// Block histograms of a grey image padded by `padding` pixels (reflect-101) on each side, on a grid of
    /// `step` pixels (must divide the block stride).
    ///
    /// ```
    /// use sunlit_core::{Image, Gray8};
    /// let spec = sunlit_hog::HogParams::default().validate().unwrap();
    /// let img = Image::<Gray8>::from_fn(64, 128, |x, y| ((x * 7 + y * 3) % 256) as u8);
    /// let map = spec.block_map_gray(&img, (0, 0), (8, 8)).unwrap();
    /// assert_eq!(map.grid(), (7, 15));
    /// let mut d = vec![0.0; spec.descriptor_len()];
    /// map.window_descriptor(&spec, 0, 0, &mut d).unwrap();
    /// ```
    pub fn block_map_gray(
        &self,
        img: &Image<Gray8>,
        padding: (usize, usize),
        step: (usize, usize),
    ) -> Result<BlockMap> {
        self.map(
            Src::Gray(img.as_slice()),
            img.width(),
            img.height(),
            padding,
            step,
        )
    }

    /// As [`HogSpec::block_map_gray`] for colour: per pixel the channel with the largest gradient wins (as OpenCV).
    pub fn block_map_rgb(
        &self,
        img: &Image<Rgb8>,
        padding: (usize, usize),
        step: (usize, usize),
    ) -> Result<BlockMap> {
        self.map(
            Src::Rgb(img.as_slice()),
            img.width(),
            img.height(),
            padding,
            step,
        )
    }

    fn compute_all(&self, map: &BlockMap) -> Result<Vec<f32>> {
        let (ww, wh) = self.window();
        let stride = self.params.cell;
        let nx = (map.region.0 - ww) / stride.0 + 1;
        let ny = (map.region.1 - wh) / stride.1 + 1;
        let n = self.descriptor_len();
        let mut out = vec![0f32; nx * ny * n];
        for (i, d) in out.chunks_mut(n).enumerate() {
            map.window_descriptor(self, (i % nx) * stride.0, (i / nx) * stride.1, d)?;
        }
        Ok(out)
    }

    /// OpenCV's `HOGDescriptor::compute(img)` with its defaults (window stride = cell size, no padding):
    /// the descriptors of all windows, row-major, concatenated.
    pub fn compute_gray(&self, img: &Image<Gray8>) -> Result<Vec<f32>> {
        self.compute_gray_view(img.view())
    }

    /// As [`HogSpec::compute_gray`] for colour input.
    pub fn compute_rgb(&self, img: &Image<Rgb8>) -> Result<Vec<f32>> {
        self.compute_rgb_view(img.view())
    }

    /// [`HogSpec::compute_gray`] on borrowed pixels (read in place, not copied).
    pub fn compute_gray_view(&self, img: ImageView<'_, Gray8>) -> Result<Vec<f32>> {
        self.compute_src(Src::Gray(img.as_slice()), img.size())
    }

    /// [`HogSpec::compute_rgb`] on borrowed pixels (read in place, not copied).
    pub fn compute_rgb_view(&self, img: ImageView<'_, Rgb8>) -> Result<Vec<f32>> {
        self.compute_src(Src::Rgb(img.as_slice()), img.size())
    }

    fn compute_src(&self, src: Src<'_>, (w, h): (usize, usize)) -> Result<Vec<f32>> {
        let step = crate::params::gcd_pair(self.params.cell, self.params.block_stride);
        self.compute_all(&self.map(src, w, h, (0, 0), step)?)
    }
}

/// OpenCV's `resize(..., INTER_LINEAR_EXACT)` for grey images (bit-exact; what the detector's pyramid uses).
///
/// ```
/// use sunlit_core::{Image, Gray8};
/// let img = Image::<Gray8>::from_fn(4, 2, |x, _| (x * 10) as u8);
/// assert_eq!(sunlit_hog::resize_linear_exact_gray(&img, 2, 1).as_slice(), &[5, 25]);
/// ```
pub fn resize_linear_exact_gray(img: &Image<Gray8>, width: usize, height: usize) -> Image<Gray8> {
    let d = crate::resize::resize_u8(img.as_slice(), img.width(), img.height(), 1, width, height);
    Image::from_vec(width, height, d).unwrap_or_else(|_| Image::new(width, height))
}

/// As [`resize_linear_exact_gray`] for colour.
pub fn resize_linear_exact_rgb(img: &Image<Rgb8>, width: usize, height: usize) -> Image<Rgb8> {
    let d = crate::resize::resize_u8(img.as_slice(), img.width(), img.height(), 3, width, height);
    Image::from_vec(width, height, d).unwrap_or_else(|_| Image::new(width, height))
}
