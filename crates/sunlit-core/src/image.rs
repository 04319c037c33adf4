use crate::{CoreError, Result};

/// A pixel format: what one pixel means, how many channels it has and their storage type.
///
/// Formats are zero-sized markers, so `Image<Ir16>` and `Image<DepthMm>` are different types even
/// though both store `u16`.
pub trait Pixel: Copy + Send + Sync + 'static {
    /// Storage type of one channel.
    type Channel: Copy + Default + PartialEq + Send + Sync + std::fmt::Debug + 'static;
    /// Channels per pixel.
    const CHANNELS: usize;
    /// Human name used in error messages and file metadata.
    const NAME: &'static str;
}

macro_rules! pixel {
    ($(#[$m:meta])* $name:ident, $ch:ty, $n:expr, $label:expr) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub struct $name;
        impl Pixel for $name {
            type Channel = $ch;
            const CHANNELS: usize = $n;
            const NAME: &'static str = $label;
        }
    };
}

pixel!(
    /// 8-bit grey.
    Gray8, u8, 1, "gray8");
pixel!(
    /// 32-bit float grey (intermediate results).
    GrayF32, f32, 1, "grayf32");
pixel!(
    /// 8-bit RGB, channels in R, G, B order.
    Rgb8, u8, 3, "rgb8");
pixel!(
    /// 16-bit infrared amplitude (Kinect v2 IR spans 0..=65535, most content low).
    Ir16, u16, 1, "ir16");
pixel!(
    /// Depth in millimetres along the optical axis; 0 means "no measurement".
    DepthMm, u16, 1, "depth_mm");
pixel!(
    /// Depth in metres along the optical axis; 0 or non-finite means "no measurement".
    DepthM, f32, 1, "depth_m");

/// Fails unless `len` channel values are exactly a `width x height` image of `P` (no overflow).
pub(crate) fn check_len<P: Pixel>(width: usize, height: usize, len: usize) -> Result<()> {
    let expected = width
        .checked_mul(height)
        .and_then(|n| n.checked_mul(P::CHANNELS))
        .ok_or(CoreError::Invalid {
            field: "image size",
            reason: format!("{width}x{height} overflows"),
        })?;
    if len != expected {
        return Err(CoreError::BufferLength {
            width,
            height,
            channels: P::CHANNELS,
            expected,
            actual: len,
        });
    }
    Ok(())
}

/// A dense, row-major image of pixel format `P`.
///
/// Channels are interleaved (`RGBRGB...`); rows are contiguous with no padding.
#[derive(Debug, Clone, PartialEq)]
pub struct Image<P: Pixel> {
    width: usize,
    height: usize,
    data: Vec<P::Channel>,
    _format: std::marker::PhantomData<P>,
}

impl<P: Pixel> Image<P> {
    /// An image filled with the channel default (zero).
    pub fn new(width: usize, height: usize) -> Self {
        Self::filled(width, height, P::Channel::default())
    }

    /// An image whose every channel value is `value`.
    pub fn filled(width: usize, height: usize, value: P::Channel) -> Self {
        Self {
            width,
            height,
            data: vec![value; width * height * P::CHANNELS],
            _format: std::marker::PhantomData,
        }
    }

    /// Wraps a buffer of `width * height * P::CHANNELS` values.
    pub fn from_vec(width: usize, height: usize, data: Vec<P::Channel>) -> Result<Self> {
        check_len::<P>(width, height, data.len())?;
        Ok(Self {
            width,
            height,
            data,
            _format: std::marker::PhantomData,
        })
    }

    /// Builds an image by calling `f(x, y)` for every pixel of a single-channel format.
    pub fn from_fn(
        width: usize,
        height: usize,
        mut f: impl FnMut(usize, usize) -> P::Channel,
    ) -> Self {
        let mut data = Vec::with_capacity(width * height * P::CHANNELS);
        for y in 0..height {
            for x in 0..width {
                let v = f(x, y);
                for _ in 0..P::CHANNELS {
                    data.push(v);
                }
            }
        }
        Self {
            width,
            height,
            data,
            _format: std::marker::PhantomData,
        }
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
    pub fn as_slice(&self) -> &[P::Channel] {
        &self.data
    }
    /// The image borrowed as an [`ImageView`](crate::ImageView).
    pub fn view(&self) -> crate::ImageView<'_, P> {
        crate::ImageView::from(self)
    }
    /// All channel values, row-major, interleaved, for writing in place.
    pub fn as_mut_slice(&mut self) -> &mut [P::Channel] {
        &mut self.data
    }
    /// The channel values (row-major, interleaved), without copying.
    pub fn into_vec(self) -> Vec<P::Channel> {
        self.data
    }
    /// Row `y` (all channels). Panics-free: `None` outside the image.
    pub fn row(&self, y: usize) -> Option<&[P::Channel]> {
        if y >= self.height {
            return None;
        }
        let n = self.width * P::CHANNELS;
        Some(&self.data[y * n..(y + 1) * n])
    }
    /// Mutable row `y`; `None` outside the image.
    pub fn row_mut(&mut self, y: usize) -> Option<&mut [P::Channel]> {
        if y >= self.height {
            return None;
        }
        let n = self.width * P::CHANNELS;
        Some(&mut self.data[y * n..(y + 1) * n])
    }
    /// Iterator over rows.
    pub fn rows(&self) -> impl Iterator<Item = &[P::Channel]> {
        self.data
            .chunks_exact((self.width * P::CHANNELS).max(1))
            .take(self.height)
    }
    /// The channels of pixel (x, y); `None` outside the image.
    pub fn pixel(&self, x: usize, y: usize) -> Option<&[P::Channel]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y * self.width + x) * P::CHANNELS;
        Some(&self.data[i..i + P::CHANNELS])
    }
    /// Fails with [`CoreError::SizeMismatch`] unless the image is `width x height`.
    pub fn check_size(&self, what: &'static str, width: usize, height: usize) -> Result<()> {
        if self.width != width || self.height != height {
            return Err(CoreError::SizeMismatch {
                what,
                expected_width: width,
                expected_height: height,
                actual_width: self.width,
                actual_height: self.height,
            });
        }
        Ok(())
    }
    /// Fails with [`CoreError::Empty`] for an image with no pixels.
    pub fn check_not_empty(&self, what: &'static str) -> Result<()> {
        if self.is_empty() {
            return Err(CoreError::Empty { what });
        }
        Ok(())
    }
    /// Reinterprets the buffer as another format with the same storage (e.g. `Ir16` read as `Gray16` data).
    pub fn cast<Q: Pixel<Channel = P::Channel>>(self) -> Result<Image<Q>> {
        Image::<Q>::from_vec(self.width, self.height, self.data)
    }
}

impl<
        P: Pixel<Channel = C>,
        C: Copy + Default + PartialEq + Send + Sync + std::fmt::Debug + 'static,
    > Image<P>
where
    P: Pixel,
{
    /// Value at (x, y) of a single-channel image (the first channel otherwise); `None` outside.
    pub fn get(&self, x: usize, y: usize) -> Option<C> {
        self.pixel(x, y).map(|p| p[0])
    }
    /// Sets (x, y) of a single-channel image; returns `false` outside the image.
    pub fn set(&mut self, x: usize, y: usize, value: C) -> bool {
        if x >= self.width || y >= self.height {
            return false;
        }
        let i = (y * self.width + x) * P::CHANNELS;
        self.data[i] = value;
        true
    }
}

impl Image<Rgb8> {
    /// Luma (ITU-R BT.601, rounded) as an 8-bit grey image.
    pub fn to_gray(&self) -> Image<Gray8> {
        let data = self
            .data
            .chunks_exact(3)
            .map(|p| {
                ((299 * p[0] as u32 + 587 * p[1] as u32 + 114 * p[2] as u32 + 500) / 1000) as u8
            })
            .collect();
        Image {
            width: self.width,
            height: self.height,
            data,
            _format: std::marker::PhantomData,
        }
    }
}

impl Image<Gray8> {
    /// Grey replicated to three channels.
    pub fn to_rgb(&self) -> Image<Rgb8> {
        let data = self.data.iter().flat_map(|&v| [v, v, v]).collect();
        Image {
            width: self.width,
            height: self.height,
            data,
            _format: std::marker::PhantomData,
        }
    }
}

impl Image<DepthMm> {
    /// Depth in metres; 0 (no measurement) stays 0.
    pub fn to_metres(&self) -> Image<DepthM> {
        let data = self.data.iter().map(|&d| d as f32 / 1000.0).collect();
        Image {
            width: self.width,
            height: self.height,
            data,
            _format: std::marker::PhantomData,
        }
    }
}

impl Image<DepthM> {
    /// Depth in millimetres, rounded; non-finite, non-positive or out-of-range values become 0 (no measurement).
    pub fn to_millimetres(&self) -> Image<DepthMm> {
        let data = self
            .data
            .iter()
            .map(|&z| {
                let mm = (z as f64 * 1000.0).round();
                if z.is_finite() && mm >= 1.0 && mm <= u16::MAX as f64 {
                    mm as u16
                } else {
                    0
                }
            })
            .collect();
        Image {
            width: self.width,
            height: self.height,
            data,
            _format: std::marker::PhantomData,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_vec_checks_length() {
        let err = Image::<Rgb8>::from_vec(2, 2, vec![0; 11]).unwrap_err();
        assert_eq!(
            err,
            CoreError::BufferLength {
                width: 2,
                height: 2,
                channels: 3,
                expected: 12,
                actual: 11
            }
        );
        assert!(Image::<Rgb8>::from_vec(2, 2, vec![0; 12]).is_ok());
    }

    #[test]
    fn overflowing_size_is_an_error() {
        assert!(Image::<Gray8>::from_vec(usize::MAX, 2, vec![]).is_err());
    }

    #[test]
    fn access_outside_is_none() {
        let mut img = Image::<DepthMm>::new(3, 2);
        assert!(img.set(2, 1, 7));
        assert!(!img.set(3, 0, 7));
        assert_eq!(img.get(2, 1), Some(7));
        assert_eq!(img.get(0, 2), None);
        assert_eq!(img.row(1), Some(&[0, 0, 7][..]));
        assert_eq!(img.row(2), None);
    }

    #[test]
    fn depth_unit_round_trip() {
        let mm = Image::<DepthMm>::from_vec(3, 1, vec![0, 1234, 65535]).unwrap();
        let m = mm.to_metres();
        assert_eq!(m.as_slice()[1], 1.234);
        assert_eq!(m.to_millimetres(), mm);
        let bad = Image::<DepthM>::from_vec(3, 1, vec![f32::NAN, -1.0, 100.0]).unwrap();
        assert_eq!(bad.to_millimetres().as_slice(), &[0, 0, 0]);
    }

    #[test]
    fn gray_conversion() {
        let rgb = Image::<Rgb8>::from_vec(2, 1, vec![255, 255, 255, 255, 0, 0]).unwrap();
        assert_eq!(rgb.to_gray().as_slice(), &[255, 76]);
        assert_eq!(
            rgb.to_gray().to_rgb().as_slice(),
            &[255, 255, 255, 76, 76, 76]
        );
    }

    #[test]
    fn check_size_names_what() {
        let img = Image::<Ir16>::new(4, 3);
        let e = img.check_size("ir", 512, 424).unwrap_err();
        assert!(e.to_string().contains("ir: size 4x3"), "{e}");
    }
}
