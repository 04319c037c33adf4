//! `sunlit.Calibration`: an RGB-D rig (`sunlit_camera::RgbdCalibration`), loaded by `sunlit_io::calib` or built from
//! OpenCV-style matrices.

use crate::arrays::{rows, vector};
use crate::errors::{io, value};
use pyo3::prelude::*;
use std::path::PathBuf;
use sunlit_camera::{CameraModel, Distortion, Intrinsics, RgbdCalibration, RigidTransform};
use sunlit_io::calib::{load_calibration, SizeHint};

/// The calibration of a ToF + colour rig: both cameras (pinhole + Brown–Conrady k1, k2, p1, p2, k3, OpenCV's
/// conventions), the pose of the depth camera in the colour camera (`color_from_depth`, metres) and the depth
/// shift (mm, added to raw depth).
///
/// Load one with Calibration.load(path) or build one with Calibration.from_matrices(...).
#[pyclass(module = "sunlit", frozen)]
#[derive(Clone, Copy)]
pub struct Calibration {
    pub inner: RgbdCalibration,
}

fn k_matrix<'py>(py: Python<'py>, k: &Intrinsics) -> PyResult<Bound<'py, PyAny>> {
    rows(py, 3, vec![k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0])
}

fn camera(
    k: [[f64; 3]; 3],
    size: (usize, usize),
    dist: Option<Vec<f64>>,
    what: &str,
) -> PyResult<CameraModel> {
    if k[0][1] != 0.0 || k[1][0] != 0.0 || k[2] != [0.0, 0.0, 1.0] {
        return Err(value(format!(
            "{what}: K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew), got {k:?}"
        )));
    }
    let intrinsics = Intrinsics::new(size.0, size.1, k[0][0], k[1][1], k[0][2], k[1][2])
        .map_err(|e| value(format!("{what}: {e}")))?;
    let distortion =
        Distortion::from_coeffs(&dist.unwrap_or_default(), &format!("{what} distortion"))
            .map_err(value)?;
    Ok(CameraModel::new(intrinsics, distortion))
}

#[pymethods]
impl Calibration {
    /// load(path, *, color_size=None, depth_size=None) -> Calibration
    ///
    /// Every format Sunlit reads: an iai_kinect2 folder (calib_color.yaml, calib_ir.yaml, calib_pose.yaml),
    /// a Sunlit calibration.toml (file or folder), an Azure Kinect calibration.json (file or folder; needs both
    /// sizes to pick the sensor mode). Sizes are (width, height). OSError when the file cannot be read,
    /// ValueError (naming the file and field) when it does not parse.
    #[staticmethod]
    #[pyo3(signature = (path, *, color_size = None, depth_size = None))]
    fn load(
        py: Python<'_>,
        path: PathBuf,
        color_size: Option<(usize, usize)>,
        depth_size: Option<(usize, usize)>,
    ) -> PyResult<Self> {
        let hint = SizeHint {
            color: color_size,
            depth: depth_size,
        };
        let inner = py.detach(|| load_calibration(&path, hint)).map_err(io)?;
        Ok(Self { inner })
    }

    /// from_matrices(*, k_depth, depth_size, k_color, color_size, rotation, translation, dist_depth=None,
    ///               dist_color=None, depth_shift_mm=0.0) -> Calibration
    ///
    /// K matrices as OpenCV's 3x3 camera matrices, sizes (width, height), distortion as OpenCV's coefficients
    /// (k1, k2, p1, p2[, k3]; higher terms must be 0), and color_from_depth as its rotation (3x3, orthonormal)
    /// and translation (metres): p_color = R p_depth + t.
    #[staticmethod]
    #[pyo3(signature = (
        *, k_depth, depth_size, k_color, color_size, rotation, translation, dist_depth = None,
        dist_color = None, depth_shift_mm = 0.0
    ))]
    #[allow(clippy::too_many_arguments)]
    fn from_matrices(
        k_depth: [[f64; 3]; 3],
        depth_size: (usize, usize),
        k_color: [[f64; 3]; 3],
        color_size: (usize, usize),
        rotation: [[f64; 3]; 3],
        translation: [f64; 3],
        dist_depth: Option<Vec<f64>>,
        dist_color: Option<Vec<f64>>,
        depth_shift_mm: f64,
    ) -> PyResult<Self> {
        if !depth_shift_mm.is_finite() {
            return Err(value(format!(
                "depth_shift_mm: {depth_shift_mm} is not finite"
            )));
        }
        Ok(Self {
            inner: RgbdCalibration {
                depth: camera(k_depth, depth_size, dist_depth, "depth camera")?,
                color: camera(k_color, color_size, dist_color, "colour camera")?,
                color_from_depth: RigidTransform::new(rotation, translation, "color_from_depth")
                    .map_err(value)?,
                depth_shift_mm,
            },
        })
    }

    /// The depth (ToF) camera's 3x3 matrix.
    #[getter]
    fn k_depth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        k_matrix(py, &self.inner.depth.intrinsics)
    }

    /// The colour camera's 3x3 matrix.
    #[getter]
    fn k_color<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        k_matrix(py, &self.inner.color.intrinsics)
    }

    /// The depth camera's distortion (k1, k2, p1, p2, k3).
    #[getter]
    fn dist_depth<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vector(py, self.inner.depth.distortion.coeffs().to_vec())
    }

    /// The colour camera's distortion (k1, k2, p1, p2, k3).
    #[getter]
    fn dist_color<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vector(py, self.inner.color.distortion.coeffs().to_vec())
    }

    /// color_from_depth as a 4x4 matrix [R t; 0 1] (metres), OpenCV's `Rt`.
    #[getter]
    fn color_from_depth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (r, t) = (
            self.inner.color_from_depth.rotation(),
            self.inner.color_from_depth.translation(),
        );
        let mut m = Vec::with_capacity(16);
        for i in 0..3 {
            m.extend_from_slice(&r[i]);
            m.push(t[i]);
        }
        m.extend_from_slice(&[0.0, 0.0, 0.0, 1.0]);
        rows(py, 4, m)
    }

    /// (width, height) of the depth and IR images.
    #[getter]
    fn depth_size(&self) -> (usize, usize) {
        (self.inner.depth.width(), self.inner.depth.height())
    }

    /// (width, height) of the colour images.
    #[getter]
    fn color_size(&self) -> (usize, usize) {
        (self.inner.color.width(), self.inner.color.height())
    }

    /// Added to every raw depth value before use (mm).
    #[getter]
    fn depth_shift_mm(&self) -> f64 {
        self.inner.depth_shift_mm
    }

    fn __repr__(&self) -> String {
        let (d, c) = (self.depth_size(), self.color_size());
        format!(
            "<sunlit.Calibration: depth {}x{}, colour {}x{}>",
            d.0, d.1, c.0, c.1
        )
    }
}
