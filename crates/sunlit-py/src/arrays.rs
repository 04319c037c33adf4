//! NumPy arrays in and out.
//!
//! In: an array is borrowed where it lies (no copy) after its dtype, shape, layout and alignment are checked; what
//! does not fit is a `ValueError` naming the argument, never a crash. Non-contiguous arrays (slices, transposes,
//! `img[..., ::-1]`) are refused rather than copied behind the caller's back. Out: Sunlit's buffers become NumPy
//! arrays without a copy.

use crate::errors::value;
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{Element, IntoPyArray, PyArrayDyn, PyReadonlyArrayDyn, PyUntypedArray};
use numpy::{PyArrayDescrMethods, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use sunlit_core::{Image, ImageView, Pixel};

/// A checked, borrowed image array: `(height, width)` or `(height, width, channels)`.
pub struct Pixels<'py, T: Element> {
    array: PyReadonlyArrayDyn<'py, T>,
    /// `(width, height)`.
    pub size: (usize, usize),
    pub channels: usize,
}

impl<'py, T: Element> Pixels<'py, T> {
    /// The pixels, row-major, channels interleaved.
    pub fn slice(&self) -> PyResult<&[T]> {
        self.array.as_slice().map_err(value)
    }

    /// The pixels as a Sunlit view of format `P` (read in place).
    pub fn view<P: Pixel<Channel = T>>(&self) -> PyResult<ImageView<'_, P>> {
        ImageView::new(self.size.0, self.size.1, self.slice()?).map_err(value)
    }

    /// The pixels copied into a Sunlit image (for the library calls that own their images).
    pub fn image<P: Pixel<Channel = T>>(&self) -> PyResult<Image<P>> {
        Ok(self.view::<P>()?.to_image())
    }
}

/// Checks `obj` is a C-contiguous, aligned array of `T` whose shape is `(h, w)` or `(h, w, c)` with `c` in
/// `channels` (1 also allows `(h, w)`), and borrows it.
pub fn pixels<'py, T: Element>(
    obj: &Bound<'py, PyAny>,
    what: &str,
    channels: &[usize],
) -> PyResult<Pixels<'py, T>> {
    let py = obj.py();
    let Ok(arr) = obj.cast::<PyUntypedArray>() else {
        return Err(value(format!(
            "{what}: expected a NumPy array, got {}",
            obj.get_type().name()?
        )));
    };
    let want = numpy::dtype::<T>(py);
    let got = arr.dtype();
    if !got.is_equiv_to(&want) {
        return Err(value(format!("{what}: expected dtype {want}, got {got}")));
    }
    let shape = arr.shape();
    let (h, w, c) = match *shape {
        [h, w] if channels.contains(&1) => (h, w, 1),
        [h, w, c] if channels.contains(&c) => (h, w, c),
        _ => {
            let want = channels
                .iter()
                .map(|c| match c {
                    1 => "(height, width)".to_string(),
                    c => format!("(height, width, {c})"),
                })
                .collect::<Vec<_>>()
                .join(" or ");
            return Err(value(format!(
                "{what}: expected shape {want}, got {shape:?}"
            )));
        }
    };
    if !arr.is_c_contiguous() {
        return Err(value(format!(
            "{what}: the array is not C-contiguous (a slice, a transpose or a reversed view); \
             pass numpy.ascontiguousarray({what})"
        )));
    }
    if !arr.is_aligned() {
        return Err(value(format!(
            "{what}: the array's data is not aligned for {want}; pass {what}.copy()"
        )));
    }
    let typed = arr.cast::<PyArrayDyn<T>>()?;
    let array = typed
        .try_readonly()
        .map_err(|e| value(format!("{what}: {e}")))?;
    Ok(Pixels {
        array,
        size: (w, h),
        channels: c,
    })
}

/// `(height, width)` array of a single-channel image, moved (not copied).
pub fn image2<'py, P: Pixel>(py: Python<'py>, img: Image<P>) -> PyResult<Bound<'py, PyAny>>
where
    P::Channel: Element,
{
    let (w, h) = img.size();
    let a = Array2::from_shape_vec((h, w), img.into_vec()).map_err(value)?;
    Ok(a.into_pyarray(py).into_any())
}

/// `(height, width, 3)` array of an RGB image, moved (not copied).
pub fn image3<'py, P: Pixel>(py: Python<'py>, img: Image<P>) -> PyResult<Bound<'py, PyAny>>
where
    P::Channel: Element,
{
    let (w, h) = img.size();
    let a = Array3::from_shape_vec((h, w, P::CHANNELS), img.into_vec()).map_err(value)?;
    Ok(a.into_pyarray(py).into_any())
}

/// `(rows, n)` array from flat row-major values.
pub fn rows<'py, T: Element>(
    py: Python<'py>,
    n: usize,
    flat: Vec<T>,
) -> PyResult<Bound<'py, PyAny>> {
    let r = flat.len() / n.max(1);
    let a = Array2::from_shape_vec((r, n), flat).map_err(value)?;
    Ok(a.into_pyarray(py).into_any())
}

/// A 1-D array.
pub fn vector<'py, T: Element>(py: Python<'py>, v: Vec<T>) -> Bound<'py, PyAny> {
    Array1::from_vec(v).into_pyarray(py).into_any()
}
