//! `sunlit.open_recording`: frames of a recording folder or a ROS bag as NumPy arrays, paired as `sunlit run` pairs
//! them (`sunlit_pipeline::Source::recording`).

use crate::arrays::{image2, image3};
use crate::calib::Calibration;
use crate::errors::{io, run, value};
use pyo3::exceptions::PyRuntimeWarning;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Mutex;
use sunlit_io::stream::FrameStream;
use sunlit_pipeline::{ModalityChoice, RunOptions, Source};

/// One frame of a recording: the ToF frame's index (0-based) and capture time, and the images paired with it
/// (None where the stream has none): depth uint16 (H, W) mm, ir uint16 (H, W), color uint8 (H, W, 3) RGB.
#[pyclass(module = "sunlit", frozen)]
pub struct Frame {
    #[pyo3(get)]
    pub index: usize,
    #[pyo3(get)]
    pub timestamp_ns: u64,
    #[pyo3(get)]
    depth: Option<Py<PyAny>>,
    #[pyo3(get)]
    ir: Option<Py<PyAny>>,
    #[pyo3(get)]
    color: Option<Py<PyAny>>,
}

impl Frame {
    fn new(py: Python<'_>, f: sunlit_core::Frame) -> PyResult<Self> {
        Ok(Self {
            index: f.index,
            timestamp_ns: f.timestamp_ns,
            depth: f
                .depth_mm
                .map(|d| image2(py, d))
                .transpose()?
                .map(Bound::unbind),
            ir: f.ir.map(|d| image2(py, d)).transpose()?.map(Bound::unbind),
            color: f
                .color
                .map(|c| image3(py, c))
                .transpose()?
                .map(Bound::unbind),
        })
    }

    /// Depth, IR and colour.
    pub fn images<'py>(&self, py: Python<'py>) -> [Option<Bound<'py, PyAny>>; 3] {
        [&self.depth, &self.ir, &self.color].map(|a| a.as_ref().map(|a| a.bind(py).clone()))
    }
}

#[pymethods]
impl Frame {
    fn __repr__(&self) -> String {
        let has = |a: &Option<Py<PyAny>>, n: &'static str| a.as_ref().map(|_| n);
        let streams: Vec<&str> = [
            has(&self.depth, "depth"),
            has(&self.ir, "ir"),
            has(&self.color, "color"),
        ]
        .into_iter()
        .flatten()
        .collect();
        format!(
            "<sunlit.Frame {} at {} ns: {}>",
            self.index,
            self.timestamp_ns,
            streams.join(", ")
        )
    }
}

/// The frames of a recording, in capture order; iterate it (once) for Frame objects. A frame that cannot be
/// decoded is skipped with a RuntimeWarning naming the file (as `sunlit run` skips it), and listed in `skipped`.
#[pyclass(module = "sunlit", frozen)]
pub struct Recording {
    stream: Mutex<Box<dyn FrameStream>>,
    #[pyo3(get)]
    calibration: Option<Py<Calibration>>,
    frames: usize,
    #[pyo3(get)]
    path: String,
    /// Problems listing the recording (bad names, damaged bag records).
    #[pyo3(get)]
    warnings: Vec<String>,
    skipped: Mutex<Vec<String>>,
}

#[pymethods]
impl Recording {
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    fn __next__(&self, py: Python<'_>) -> PyResult<Option<Frame>> {
        loop {
            let next = py.detach(|| {
                let mut s = self
                    .stream
                    .lock()
                    .map_err(|_| value("the recording failed in another thread"))?;
                Ok::<_, PyErr>(s.next_frame())
            })?;
            match next {
                Ok(Some(f)) => return Frame::new(py, f).map(Some),
                Ok(None) => return Ok(None),
                Err(e) if e.ends_stream() => return Err(io(e)),
                Err(e) => {
                    let message = e.to_string();
                    PyErr::warn(
                        py,
                        py.get_type::<PyRuntimeWarning>().as_any(),
                        &std::ffi::CString::new(format!("frame skipped: {message}"))
                            .map_err(value)?,
                        1,
                    )?;
                    if let Ok(mut s) = self.skipped.lock() {
                        s.push(message);
                    }
                }
            }
        }
    }

    /// Frames the recording holds (paired to its ToF frames).
    fn __len__(&self) -> usize {
        self.frames
    }

    /// Frames skipped so far because they could not be decoded, with why.
    #[getter]
    fn skipped(&self) -> Vec<String> {
        self.skipped.lock().map(|s| s.clone()).unwrap_or_default()
    }

    fn __repr__(&self) -> String {
        format!("<sunlit.Recording {}: {} frames>", self.path, self.frames)
    }
}

/// open_recording(path, *, calib=None, modality="both", tolerance_ms=30.0) -> Recording
///
/// A recording folder (color/, depth/, ir/ named by timestamp_ns, or frames.csv) or a ROS bag (.mcap ROS 2,
/// .bag ROS 1), its streams paired to the ToF frames within tolerance_ms, exactly as `sunlit run` with the same
/// options reads it (a colour-only run, modality="color", leaves out ToF frames without colour). Its calibration
/// is calib (a path), else the bag's CameraInfo + TF, else the folder's calibration file.
#[pyfunction]
#[pyo3(signature = (
    path, *, calib = None, modality = RunOptions::default().modality.as_str(),
    tolerance_ms = RunOptions::default().tolerance_ms
))]
pub fn open_recording(
    py: Python<'_>,
    path: PathBuf,
    calib: Option<PathBuf>,
    modality: &str,
    tolerance_ms: f64,
) -> PyResult<Recording> {
    let spec = RunOptions {
        modality: modality.parse::<ModalityChoice>().map_err(run)?,
        tolerance_ms,
        ..RunOptions::default()
    }
    .validate()
    .map_err(run)?;
    let source = py
        .detach(|| Source::recording(&path, &Default::default(), calib.as_deref(), &spec))
        .map_err(run)?;
    let calibration = source
        .calibration
        .map(|inner| Py::new(py, Calibration { inner }))
        .transpose()?;
    Ok(Recording {
        frames: source.frames.unwrap_or(0),
        path: source.stream.name().to_string(),
        stream: Mutex::new(source.stream),
        calibration,
        warnings: source.listing_warnings,
        skipped: Mutex::new(Vec::new()),
    })
}
