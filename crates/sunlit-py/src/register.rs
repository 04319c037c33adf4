//! `sunlit.Registration`, `sunlit.register`, `sunlit.point_cloud`: depth → colour registration and point clouds
//! (`sunlit_register::Registration`).

use crate::arrays::{image2, pixels, rows};
use crate::calib::Calibration;
use crate::errors::value;
use pyo3::prelude::*;
use std::sync::Mutex;
use sunlit_core::{DepthMm, Image, Rgb8};
use sunlit_register::{Occlusion, RegisterOptions, RegisterSpec, Upsample};

/// Depth → colour registration for one rig, built once (per-pixel rays precomputed), applied per frame.
///
/// Registration(calib, *, upsample="bilinear", occlusion="footprint")
///
/// upsample: "none" (one colour pixel per depth pixel: OpenCV's registerDepth), "nearest", "bilinear" (surface
///     patches interpolated, not across depth jumps), "joint-bilateral" (bilinear, then holes filled guided by
///     the colour image; needs color=).
/// occlusion (with upsample="none"): "footprint" (points hidden behind nearer surfaces dropped) or "zbuffer"
///     (a per-pixel z-buffer only: OpenCV's behaviour).
#[pyclass(module = "sunlit", frozen)]
pub struct Registration {
    inner: Mutex<sunlit_register::Registration>,
}

/// Validated registration options from their names.
fn spec(upsample: &str, occlusion: &str) -> PyResult<RegisterSpec> {
    RegisterSpec::new(RegisterOptions {
        upsample: upsample.parse::<Upsample>().map_err(value)?,
        occlusion: occlusion.parse::<Occlusion>().map_err(value)?,
        ..RegisterOptions::default()
    })
    .map_err(value)
}

fn depth_image(depth: &Bound<'_, PyAny>) -> PyResult<Image<DepthMm>> {
    pixels::<u16>(depth, "depth_mm", &[1])?.image::<DepthMm>()
}

fn color_image(color: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Image<Rgb8>>> {
    color
        .map(|c| pixels::<u8>(c, "color", &[3])?.image::<Rgb8>())
        .transpose()
}

impl Registration {
    fn with<T: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut sunlit_register::Registration) -> sunlit_register::Result<T> + Send,
    ) -> PyResult<T> {
        py.detach(|| {
            let mut reg = self
                .inner
                .lock()
                .map_err(|_| value("the registration failed in another thread"))?;
            f(&mut reg).map_err(value)
        })
    }
}

#[pymethods]
impl Registration {
    #[new]
    #[pyo3(signature = (calib, *, upsample = "bilinear", occlusion = "footprint"))]
    fn new(py: Python<'_>, calib: &Calibration, upsample: &str, occlusion: &str) -> PyResult<Self> {
        let spec = spec(upsample, occlusion)?;
        let c = calib.inner;
        let reg = py
            .detach(|| sunlit_register::Registration::new(&c, spec))
            .map_err(value)?;
        Ok(Self {
            inner: Mutex::new(reg),
        })
    }

    /// depth_to_color(depth_mm, color=None) -> numpy.ndarray
    ///
    /// uint16 (H, W) depth in millimetres (0: none) on the colour camera's grid, from uint16 depth of the
    /// calibrated depth size. color: uint8 (H, W, 3) RGB of the calibrated colour size (the guide of
    /// "joint-bilateral"; ignored otherwise).
    #[pyo3(signature = (depth_mm, color = None))]
    fn depth_to_color<'py>(
        &self,
        py: Python<'py>,
        depth_mm: &Bound<'py, PyAny>,
        color: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let depth = depth_image(depth_mm)?;
        let color = color_image(color)?;
        let out = self.with(py, |r| r.depth_to_color(&depth, color.as_ref()))?;
        image2(py, out)
    }

    /// point_cloud(depth_mm, color=None) -> numpy.ndarray
    ///
    /// Every measured depth pixel as a 3D point in the depth camera's frame (metres; x right, y down, z forward;
    /// lens distortion removed): float32 (N, 3). With color (uint8 (H, W, 3) RGB of the colour size) the cloud is
    /// (N, 6): x, y, z, r, g, b (0..255), and holds only the points the colour camera sees.
    #[pyo3(signature = (depth_mm, color = None))]
    fn point_cloud<'py>(
        &self,
        py: Python<'py>,
        depth_mm: &Bound<'py, PyAny>,
        color: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let depth = depth_image(depth_mm)?;
        let color = color_image(color)?;
        let cloud = self.with(py, |r| {
            let on_depth = color
                .as_ref()
                .map(|c| r.color_on_depth(&depth, c))
                .transpose()?;
            r.point_cloud(&depth, on_depth.as_ref())
        })?;
        match &cloud.colors {
            None => rows(py, 3, cloud.points.iter().flatten().copied().collect()),
            Some(rgb) => rows(
                py,
                6,
                cloud
                    .points
                    .iter()
                    .zip(rgb)
                    .flat_map(|(p, c)| [p[0], p[1], p[2], c[0] as f32, c[1] as f32, c[2] as f32])
                    .collect(),
            ),
        }
    }
}

/// register(depth_mm, calib, color=None, upsample="bilinear", *, occlusion="footprint") -> numpy.ndarray
///
/// Registered depth on the colour grid (uint16 mm) in one call: Registration(calib, ...).depth_to_color(...).
/// Build a Registration to register many frames of one rig.
#[pyfunction]
#[pyo3(signature = (depth_mm, calib, color = None, upsample = "bilinear", *, occlusion = "footprint"))]
pub fn register<'py>(
    py: Python<'py>,
    depth_mm: &Bound<'py, PyAny>,
    calib: &Calibration,
    color: Option<&Bound<'py, PyAny>>,
    upsample: &str,
    occlusion: &str,
) -> PyResult<Bound<'py, PyAny>> {
    Registration::new(py, calib, upsample, occlusion)?.depth_to_color(py, depth_mm, color)
}

/// point_cloud(depth_mm, calib, color=None) -> numpy.ndarray
///
/// The point cloud of one depth frame: Registration(calib).point_cloud(depth_mm, color); float32 (N, 3), or
/// (N, 6) x, y, z, r, g, b with color.
#[pyfunction]
#[pyo3(signature = (depth_mm, calib, color = None))]
pub fn point_cloud<'py>(
    py: Python<'py>,
    depth_mm: &Bound<'py, PyAny>,
    calib: &Calibration,
    color: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    Registration::new(py, calib, "bilinear", "footprint")?.point_cloud(py, depth_mm, color)
}
