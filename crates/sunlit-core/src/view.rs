//! Borrowed images: pixels that live elsewhere (an [`Image`], a NumPy array, a camera buffer), read in place.

use crate::image::{check_len, Image, Pixel};
use crate::Result;

/// A dense, row-major image of pixel format `P` whose pixels are borrowed, not owned: what an [`Image`] is, without
/// the copy. Entry points that only read pixels (detection, HOG descriptors, lighting analysis) take one, so a
/// buffer from outside Rust is used where it lies.
///
/// ```
/// use sunlit_core::{Gray8, Image, ImageView};
/// let pixels = [10u8, 20, 30, 40, 50, 60];
/// let v = ImageView::<Gray8>::new(3, 2, &pixels).unwrap();
/// assert_eq!((v.size(), v.as_slice()[4]), ((3, 2), 50));
/// assert_eq!(v.to_image(), Image::<Gray8>::from_vec(3, 2, pixels.to_vec()).unwrap());
/// assert!(ImageView::<Gray8>::new(4, 2, &pixels).is_err()); // 6 values are not 4x2
/// ```
#[derive(Debug, PartialEq)]
pub struct ImageView<'a, P: Pixel> {
    width: usize,
    height: usize,
    data: &'a [P::Channel],
}

impl<P: Pixel> Clone for ImageView<'_, P> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<P: Pixel> Copy for ImageView<'_, P> {}

impl<'a, P: Pixel> ImageView<'a, P> {
    /// Views `data` (`width * height * P::CHANNELS` values, row-major, channels interleaved, no row padding).
    pub fn new(width: usize, height: usize, data: &'a [P::Channel]) -> Result<Self> {
        check_len::<P>(width, height, data.len())?;
        Ok(Self {
            width,
            height,
            data,
        })
    }
    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }
    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }
    /// `(width, height)`.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }
    /// Number of pixels (not channel values).
    pub fn len(&self) -> usize {
        self.width * self.height
    }
    /// True when the image has no pixels.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// All channel values, row-major, interleaved.
    pub fn as_slice(&self) -> &'a [P::Channel] {
        self.data
    }
    /// An owned copy.
    pub fn to_image(&self) -> Image<P> {
        Image::from_vec(self.width, self.height, self.data.to_vec())
            .unwrap_or_else(|_| Image::new(self.width, self.height))
    }
}

impl<'a, P: Pixel> From<&'a Image<P>> for ImageView<'a, P> {
    fn from(img: &'a Image<P>) -> Self {
        Self {
            width: img.width(),
            height: img.height(),
            data: img.as_slice(),
        }
    }
}
