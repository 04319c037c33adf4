//! `sunlit.Pipeline`: Sunlit's per-frame pipeline (`sunlit_pipeline::Pipeline`) with `RunOptions`' defaults, and
//! `sunlit.run_defaults()`.

use crate::arrays::pixels;
use crate::calib::Calibration;
use crate::errors::{io, run, value};
use crate::json;
use crate::recording::Frame;
use pyo3::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use sunlit_core::{DepthMm, Ir16, Rgb8};
use sunlit_pipeline::{DepthMode, DepthRule, HogSearch, LightingMode, ModalityChoice, RunOptions};

fn defaults() -> RunOptions {
    RunOptions::default()
}

/// Sunlit's pipeline for one rig: depth clean-up, people found in depth (depth_detect="auto") and confirmed by
/// HOG around them, HOG on IR and/or colour (lighting-adaptive with lighting="auto"), the depth filter, 3D people,
/// fusion, the tracker and the follow target.
///
/// Pipeline(calib, *, modality="both", depth_detect="auto", hog_search="beyond-depth", model="opencv-default",
///          color_detect_size=None, tolerance_ms=30.0,
///          camera_height_m=1.0, camera_tilt_deg=0.0, estimate_ground=False, depth_rule="band",
///          min_height_m=1.0, max_height_m=2.1, hit_threshold=0.0, lighting="auto", follow_id=None)
///
/// The options and their defaults are `sunlit run`'s (sunlit.run_defaults() lists them). State (tracks, follow
/// target) carries from one process() call to the next: feed frames in capture order.
#[pyclass(module = "sunlit", frozen)]
pub struct Pipeline {
    inner: Mutex<sunlit_pipeline::Pipeline>,
    processed: AtomicUsize,
}

#[pymethods]
impl Pipeline {
    #[new]
    #[pyo3(signature = (
        calib, *, modality = defaults().modality.as_str(),
        depth_detect = defaults().depth_detect.as_str(), hog_search = defaults().hog_search.as_str(),
        model = defaults().model,
        color_detect_size = defaults().color_detect_size, tolerance_ms = defaults().tolerance_ms,
        camera_height_m = defaults().camera_height_m, camera_tilt_deg = defaults().camera_tilt_deg,
        estimate_ground = defaults().estimate_ground, depth_rule = defaults().depth_rule.as_str(),
        min_height_m = defaults().min_height_m, max_height_m = defaults().max_height_m,
        hit_threshold = defaults().hit_threshold, lighting = defaults().lighting.as_str(),
        follow_id = defaults().follow_id
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        calib: &Calibration,
        modality: &str,
        depth_detect: &str,
        hog_search: &str,
        model: String,
        color_detect_size: Option<(usize, usize)>,
        tolerance_ms: f64,
        camera_height_m: f64,
        camera_tilt_deg: f64,
        estimate_ground: bool,
        depth_rule: &str,
        min_height_m: f64,
        max_height_m: f64,
        hit_threshold: f64,
        lighting: &str,
        follow_id: Option<u64>,
    ) -> PyResult<Self> {
        let options = RunOptions {
            modality: modality.parse::<ModalityChoice>().map_err(run)?,
            depth_detect: depth_detect.parse::<DepthMode>().map_err(run)?,
            hog_search: hog_search.parse::<HogSearch>().map_err(run)?,
            model,
            color_detect_size,
            tolerance_ms,
            camera_height_m,
            camera_tilt_deg,
            estimate_ground,
            depth_rule: depth_rule.parse::<DepthRule>().map_err(run)?,
            min_height_m,
            max_height_m,
            hit_threshold,
            lighting: lighting.parse::<LightingMode>().map_err(run)?,
            follow_id,
        };
        let spec = options.validate().map_err(run)?;
        let c = calib.inner;
        let p = py.detach(|| -> PyResult<_> {
            let model = sunlit_io::model::load_model(&spec.model).map_err(io)?;
            sunlit_pipeline::Pipeline::new(c, model, spec.pipeline).map_err(run)
        })?;
        Ok(Self {
            inner: Mutex::new(p),
            processed: AtomicUsize::new(0),
        })
    }

    /// process(depth=None, ir=None, color=None, *, timestamp_ns, index=None) -> dict
    ///
    /// One frame: depth uint16 (H, W) mm and ir uint16 (H, W) of the calibrated depth size, color uint8
    /// (H, W, 3) RGB of the calibrated colour size, each optional. index: the frame's 0-based position
    /// (default: frames processed so far). Returns what `sunlit run` writes per frame to detections.jsonl:
    /// "frame" (1-based), "timestamp_ns", "detections" (window, box, score, kept, reject_reason,
    /// torso_depth_m, height_m, track_id), "tracks" (id, bbox on the track grid, score, camera_m: the torso point
    /// in the ToF camera in metres, ground_m, velocity_mps), "follow" (status, track_id, position_m, ...),
    /// "lighting", "warnings" (missing or mis-sized streams) and "timings_ms".
    #[pyo3(signature = (depth = None, ir = None, color = None, *, timestamp_ns, index = None))]
    fn process<'py>(
        &self,
        py: Python<'py>,
        depth: Option<&Bound<'py, PyAny>>,
        ir: Option<&Bound<'py, PyAny>>,
        color: Option<&Bound<'py, PyAny>>,
        timestamp_ns: u64,
        index: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let frame = sunlit_core::Frame {
            index: index.unwrap_or_else(|| self.processed.load(Ordering::Relaxed)),
            timestamp_ns,
            depth_mm: depth
                .map(|d| pixels::<u16>(d, "depth", &[1])?.image::<DepthMm>())
                .transpose()?,
            ir: ir
                .map(|d| pixels::<u16>(d, "ir", &[1])?.image::<Ir16>())
                .transpose()?,
            color: color
                .map(|c| pixels::<u8>(c, "color", &[3])?.image::<Rgb8>())
                .transpose()?,
        };
        let r = py.detach(|| {
            let mut p = self
                .inner
                .lock()
                .map_err(|_| value("the pipeline failed in another thread"))?;
            p.process(&frame).map_err(run)
        })?;
        self.processed.fetch_add(1, Ordering::Relaxed);
        json::to_py(py, &r)
    }

    /// process_frame(frame) -> dict
    ///
    /// process() on a frame of a recording (sunlit.open_recording), with its index and timestamp.
    fn process_frame<'py>(&self, py: Python<'py>, frame: &Frame) -> PyResult<Bound<'py, PyAny>> {
        let [depth, ir, color] = frame.images(py);
        self.process(
            py,
            depth.as_ref(),
            ir.as_ref(),
            color.as_ref(),
            frame.timestamp_ns,
            Some(frame.index),
        )
    }

    /// Frames processed so far.
    #[getter]
    fn frames_processed(&self) -> usize {
        self.processed.load(Ordering::Relaxed)
    }

    fn __repr__(&self) -> String {
        format!(
            "<sunlit.Pipeline: {} frames processed>",
            self.frames_processed()
        )
    }
}

/// run_defaults() -> dict
///
/// Every option of a run with Sunlit's default (`sunlit run`'s flags and Pipeline()'s keywords).
#[pyfunction]
pub fn run_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    json::to_py(py, &RunOptions::default())
}
