//! `sunlit.Detector`: HOG people detection on one image (`sunlit_pipeline::detect::ImageDetector`) and OpenCV-layout
//! HOG descriptors (`sunlit_hog::HogSpec::compute_*`).

use crate::arrays::{pixels, rows, vector};
use crate::errors::{io, run, value};
use crate::json;
use pyo3::prelude::*;
use sunlit_core::{Gray8, Ir16, Rgb8};
use sunlit_hog::{DetectorSpec, Grouping, IrMapping};
use sunlit_light::{AdaptiveOptions, AdaptiveResult, LightingSpec};
use sunlit_pipeline::detect::{ImageDetector, ImageRecord, LightingReport};
use sunlit_pipeline::LightingMode;

/// A HOG people detector (OpenCV's `HOGDescriptor.detectMultiScale`, optionally lighting-adaptive).
///
/// Detector(model="opencv-default", lighting="off", *, hit_threshold=0.0, scale=1.05, win_stride=(8, 8),
///          padding=(0, 0), upscale=1.0, group="opencv", group_threshold=None, max_levels=64)
///
/// model: a built-in name ("opencv-default", "opencv-daimler") or a model file (.json, .yml/.yaml/.xml, .txt).
/// lighting: "off" (the plain detector: OpenCV's results) or "auto" (each image's lighting is measured and
///     acted on: dark frames denoised and tone-mapped, noisy ones smoothed, glare masked, thresholds by condition).
/// The other options are detectMultiScale's; group is "opencv" (groupRectangles), "meanshift", "nms" or
/// "none", group_threshold its parameter (opencv: 2, meanshift: 2, nms IoU 0.5 when None).
#[pyclass(module = "sunlit", frozen)]
pub struct Detector {
    inner: ImageDetector,
    model: String,
    mapping: IrMapping,
}

/// What `Detector.detect` found in one image.
///
/// boxes: (N, 4) float64 person boxes [x, y, w, h] in input pixels; windows: (N, 4) detector windows;
/// scores: (N,) SVM scores; lighting: the image's lighting analysis (dict: exposure, noise, clipped and crushed
/// shares, glare regions, condition, and the adaptive measures that ran in "applied").
#[pyclass(module = "sunlit", frozen)]
pub struct Detections {
    #[pyo3(get)]
    boxes: Py<PyAny>,
    #[pyo3(get)]
    windows: Py<PyAny>,
    #[pyo3(get)]
    scores: Py<PyAny>,
    result: AdaptiveResult,
    /// The image's (width, height).
    size: (usize, usize),
}

#[pymethods]
impl Detections {
    /// The image's lighting analysis, its condition and the adaptive measures that ran.
    #[getter]
    fn lighting<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json::to_py(py, &LightingReport::new(&self.result))
    }

    /// record(image) -> dict
    ///
    /// The line `sunlit detect` writes for this image (image, width, height, lighting, detections), which
    /// `sunlit.eval.score` and `sunlit eval` read as predictions: write one json.dumps(record) per line. image: the
    /// image's path or name (matched to ground truth by its file stem, or by the number it ends in).
    fn record<'py>(&self, py: Python<'py>, image: &str) -> PyResult<Bound<'py, PyAny>> {
        json::to_py(py, &ImageRecord::new(image, self.size, &self.result))
    }

    fn __len__(&self) -> usize {
        self.result.detections.len()
    }

    fn __repr__(&self) -> String {
        format!("<sunlit.Detections: {} people>", self.__len__())
    }
}

fn detections(py: Python<'_>, r: AdaptiveResult, size: (usize, usize)) -> PyResult<Detections> {
    let flat = |f: &dyn Fn(&sunlit_core::Detection) -> [f64; 4]| -> Vec<f64> {
        r.detections.iter().flat_map(f).collect()
    };
    Ok(Detections {
        boxes: rows(py, 4, flat(&|d| d.person.to_array()))?.unbind(),
        windows: rows(py, 4, flat(&|d| d.window.to_array()))?.unbind(),
        scores: vector(py, r.detections.iter().map(|d| d.score).collect()).unbind(),
        result: r,
        size,
    })
}

#[pymethods]
impl Detector {
    #[new]
    #[pyo3(signature = (
        model = "opencv-default", lighting = "off", *, hit_threshold = 0.0, scale = 1.05,
        win_stride = (8, 8), padding = (0, 0), upscale = 1.0, group = "opencv", group_threshold = None,
        max_levels = 64
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        model: &str,
        lighting: &str,
        hit_threshold: f64,
        scale: f64,
        win_stride: (usize, usize),
        padding: (usize, usize),
        upscale: f64,
        group: &str,
        group_threshold: Option<f64>,
        max_levels: usize,
    ) -> PyResult<Self> {
        let mode: LightingMode = lighting.parse().map_err(run)?;
        let spec = DetectorSpec::builder()
            .scale(scale)
            .max_levels(max_levels)
            .win_stride(win_stride.0, win_stride.1)
            .padding(padding.0, padding.1)
            .hit_threshold(hit_threshold)
            .upscale(upscale)
            .grouping(Grouping::named(group, group_threshold).map_err(value)?)
            .build()
            .map_err(value)?;
        let name = model.to_owned();
        let m = py
            .detach(|| sunlit_io::model::load_model(&name))
            .map_err(io)?;
        let inner = ImageDetector::new(
            m,
            spec,
            mode,
            AdaptiveOptions::default(),
            LightingSpec::default(),
        )
        .map_err(run)?;
        Ok(Self {
            inner,
            model: name,
            mapping: IrMapping::default(),
        })
    }

    /// detect(image, *, ir=False) -> Detections
    ///
    /// People in one image: uint8 (H, W, 3) RGB or (H, W) grey, or with ir=True a uint16 (H, W) infrared image
    /// (mapped to 8 bits by percentile stretch and gamma, as `sunlit detect --ir`). The array must be
    /// C-contiguous; it is read in place (not copied) while the GIL is released.
    #[pyo3(signature = (image, *, ir = false))]
    fn detect(&self, py: Python<'_>, image: &Bound<'_, PyAny>, ir: bool) -> PyResult<Detections> {
        let (r, size) = if ir {
            let p = pixels::<u16>(image, "image", &[1])?;
            let v = p.view::<Ir16>()?;
            (py.detach(|| self.inner.detect_ir(v, &self.mapping)), p.size)
        } else {
            let p = pixels::<u8>(image, "image", &[1, 3])?;
            let r = if p.channels == 3 {
                let v = p.view::<Rgb8>()?;
                py.detach(|| self.inner.detect_rgb(v))
            } else {
                let v = p.view::<Gray8>()?;
                py.detach(|| self.inner.detect_gray(v))
            };
            (r, p.size)
        };
        detections(py, r.map_err(run)?, size)
    }

    /// compute(image) -> numpy.ndarray
    ///
    /// HOG descriptors of every window of a uint8 (H, W, 3) RGB or (H, W) grey image, as OpenCV's
    /// `HOGDescriptor.compute(image)` with its defaults (window stride = cell size, no padding): float32,
    /// shape (windows, descriptor length), windows row-major; `.ravel()` is OpenCV's output.
    fn compute<'py>(
        &self,
        py: Python<'py>,
        image: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let spec = self.inner.detector().model().spec();
        let p = pixels::<u8>(image, "image", &[1, 3])?;
        let d = if p.channels == 3 {
            let v = p.view::<Rgb8>()?;
            py.detach(|| spec.compute_rgb_view(v))
        } else {
            let v = p.view::<Gray8>()?;
            py.detach(|| spec.compute_gray_view(v))
        }
        .map_err(value)?;
        rows(py, spec.descriptor_len(), d)
    }

    /// The model's name or file.
    #[getter]
    fn model(&self) -> &str {
        &self.model
    }

    /// "off" or "auto".
    #[getter]
    fn lighting(&self) -> &'static str {
        self.inner.lighting_mode().as_str()
    }

    /// The detector window (width, height) in pixels.
    #[getter]
    fn window(&self) -> (usize, usize) {
        self.inner.detector().model().window()
    }

    /// Length of one window's descriptor.
    #[getter]
    fn descriptor_len(&self) -> usize {
        self.inner.detector().model().spec().descriptor_len()
    }

    fn __repr__(&self) -> String {
        format!(
            "sunlit.Detector(model={:?}, lighting={:?})",
            self.model,
            self.lighting()
        )
    }
}
