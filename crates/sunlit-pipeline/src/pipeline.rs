//! The per-frame pipeline: detection on IR and/or colour, then the people stage (`sunlit_people::People`: depth
//! filter, 3D, fusion, tracking, follow target). No IO: frames in, [`FrameResult`]s out.
//!
//! Per frame:
//! 1. depth is cleaned (range limits, flying pixels; `sunlit_register::denoise`);
//! 2. colour is brought to the detection size and its lighting measured there, once: the measure decides the
//!    colour weight (a modality the light makes useless is not even run), the adaptive detector's measures and the
//!    people stage's fusion weights;
//! 3. IR: 16-bit IR → 8-bit (`sunlit_hog::ir_to_gray8`) → HOG on the depth grid;
//!    colour: HOG at the detection size (with `adaptive_lighting`, `sunlit_light::AdaptiveDetector`), with depth
//!    registered onto that grid;
//! 4. `People::process` judges every detection by depth, locates, fuses, tracks and follows.
//!
//! Track boxes live on the depth grid for IR-only runs and on the full-resolution colour grid otherwise
//! ([`ModalityChoice::track_grid`]).

use crate::options::{ModalityChoice, TrackGrid};
use crate::RunError;
use serde::Serialize;
use std::borrow::Cow;
use std::fmt;
use sunlit_camera::{CameraModel, RgbdCalibration};
use sunlit_core::{DepthMm, Detection, Frame, Image, Modality, Rgb8};
use sunlit_hog::{ir_to_gray8, Detector, DetectorSpec, IrMapping, Model};
use sunlit_light::{AdaptiveDetector, AdaptiveOptions};
use sunlit_people::{
    ColorInput, FilterOutcome, FollowState, LightingCondition, LightingSpec, LightingStats,
    ModalityWeights, People, PeopleFrame, PeopleSpec, RejectReason, TrackStatus,
};
use sunlit_register::{denoise, DenoiseSpec, RegisterSpec, Registration, Upsample};

/// The size colour is detected at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorDetectSize {
    /// Half the colour resolution from 1920 pixels wide (1080p → 960x540, the paper's real-time colour path),
    /// else the full resolution.
    #[default]
    Auto,
    /// This size (width, height).
    Fixed((usize, usize)),
}

impl ColorDetectSize {
    /// The detection size for a colour camera of `color` pixels.
    pub fn resolve(self, color: (usize, usize)) -> (usize, usize) {
        match self {
            ColorDetectSize::Fixed(s) => s,
            ColorDetectSize::Auto if color.0 >= 1920 => (color.0 / 2, color.1 / 2),
            ColorDetectSize::Auto => color,
        }
    }
}

/// Everything the pipeline needs to know, each part validated. Build it with
/// [`RunOptions::validate`](crate::RunOptions::validate) (Sunlit's defaults live there), then change parts.
#[derive(Debug, Clone)]
pub struct PipelineSpec {
    /// Which detectors run; also decides the grid of the track boxes.
    pub modality: ModalityChoice,
    /// The size colour is detected at.
    pub color_detect_size: ColorDetectSize,
    /// 16-bit IR → 8-bit mapping before the IR detector.
    pub ir_mapping: IrMapping,
    /// The IR detector's options.
    pub ir_detector: DetectorSpec,
    /// The colour detector's options.
    pub color_detector: DetectorSpec,
    /// Depth clean-up before anything looks at depth.
    pub denoise: DenoiseSpec,
    /// Depth filter, ground, lighting, fusion, tracker and follow target. Its `box_grid` follows `modality`.
    pub people: PeopleSpec,
    /// Lighting-adaptive colour detection and colour/IR weights from the measured lighting (off: the plain
    /// detector, and colour weighs 1 in every condition).
    pub adaptive_lighting: bool,
}

/// A stream of a frame that was missing or unusable (the frame still ran on the rest).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FrameWarning {
    /// The frame has no depth image.
    NoDepth,
    /// The depth image is not the calibrated size: the frame is treated as having no depth.
    DepthSize {
        /// The image's size.
        got: (usize, usize),
        /// The calibration's size.
        calibrated: (usize, usize),
    },
    /// A run with colour got a frame without a colour image.
    NoColor,
    /// The colour image is not the calibrated size: colour is skipped.
    ColorSize {
        /// The image's size.
        got: (usize, usize),
        /// The calibration's size.
        calibrated: (usize, usize),
    },
    /// A run with IR got a frame without an IR image.
    NoIr,
    /// IR and depth images differ in size: IR is skipped.
    IrDepthSize,
    /// IR without depth: its detections cannot be checked, IR is skipped.
    IrWithoutDepth,
}

impl fmt::Display for FrameWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            FrameWarning::NoDepth => write!(f, "no depth frame"),
            FrameWarning::DepthSize { got, calibrated } => write!(
                f,
                "depth is {}x{}, calibration says {}x{}: frame has no depth",
                got.0, got.1, calibrated.0, calibrated.1
            ),
            FrameWarning::NoColor => write!(f, "no colour frame"),
            FrameWarning::ColorSize { got, calibrated } => write!(
                f,
                "colour is {}x{}, calibration says {}x{}: colour skipped",
                got.0, got.1, calibrated.0, calibrated.1
            ),
            FrameWarning::NoIr => write!(f, "no IR frame"),
            FrameWarning::IrDepthSize => write!(f, "IR and depth sizes differ: IR skipped"),
            FrameWarning::IrWithoutDepth => {
                write!(
                    f,
                    "IR without depth: IR detections cannot be checked, skipped"
                )
            }
        }
    }
}

impl Serialize for FrameWarning {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// One detection as written to `detections.jsonl`: coordinates on its own modality's grid (colour: full resolution).
#[derive(Debug, Clone, Serialize)]
pub struct DetectionRecord {
    /// The image it was found in.
    pub modality: Modality,
    /// The detector window `[x, y, w, h]` (pixels).
    pub window: [f64; 4],
    /// The person box inside the window `[x, y, w, h]` (pixels).
    #[serde(rename = "box")]
    pub person: [f64; 4],
    /// SVM score.
    pub score: f64,
    /// Whether the depth filter kept it.
    pub kept: bool,
    /// Why the depth filter rejected it.
    pub reject_reason: Option<RejectReason>,
    /// Torso depth (m), where the torso patch had depth.
    pub torso_depth_m: Option<f64>,
    /// Physical height implied by the torso depth (m).
    pub height_m: Option<f64>,
    /// The confirmed track it updated.
    pub track_id: Option<u64>,
}

/// One confirmed track in a frame.
#[derive(Debug, Clone, Serialize)]
pub struct TrackRecord {
    /// Track id (stable over the run).
    pub id: u64,
    /// Box `[x, y, w, h]` on the run's track grid ([`ModalityChoice::track_grid`]; colour: full resolution).
    pub bbox: [f64; 4],
    /// Track score.
    pub score: f64,
    /// Torso point in the ToF camera's frame (metres), when known.
    pub camera_m: Option<[f64; 3]>,
    /// Ground position `[x, z]` (m).
    pub ground_m: [f64; 2],
    /// Ground velocity `[vx, vz]` (m/s).
    pub velocity_mps: [f64; 2],
}

/// The lighting measure of a frame.
#[derive(Debug, Clone, Serialize)]
pub struct LightingRecord {
    /// The measured statistics.
    pub stats: LightingStats,
    /// The condition they were classified as.
    pub condition: LightingCondition,
    /// The colour and IR weights of that condition.
    pub weights: ModalityWeights,
}

/// Everything the pipeline says about one frame.
#[derive(Debug, Clone, Serialize)]
pub struct FrameResult {
    /// 1-based frame number (MOTChallenge convention).
    pub frame: usize,
    /// Capture time of the ToF frame (ns).
    pub timestamp_ns: u64,
    /// Which detectors the run uses.
    pub modality: ModalityChoice,
    /// The colour image's lighting; present exactly when the frame had a usable colour image.
    pub lighting: Option<LightingRecord>,
    /// Every detection, kept or rejected.
    pub detections: Vec<DetectionRecord>,
    /// Confirmed tracks updated this frame.
    pub tracks: Vec<TrackRecord>,
    /// The follow target.
    pub follow: FollowState,
    /// Streams that were expected but missing or unusable in this frame (the frame still ran on the rest).
    pub warnings: Vec<FrameWarning>,
    /// Wall time of each stage (ms).
    pub timings_ms: StageTimes,
}

/// Wall time of the pipeline's stages in one frame (milliseconds).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct StageTimes {
    /// Depth clean-up.
    pub denoise: f64,
    /// The colour image's lighting measure.
    pub lighting: f64,
    /// IR mapping and detection.
    pub ir_detect: f64,
    /// Colour to the detection size.
    pub color_resize: f64,
    /// Depth registered onto the colour detection grid.
    pub color_register: f64,
    /// Colour detection.
    pub color_detect: f64,
    /// Depth filter, 3D, fusion, tracking and follow target.
    pub people: f64,
}

impl StageTimes {
    /// Adds `other` into `self`.
    pub fn add(&mut self, o: &StageTimes) {
        self.denoise += o.denoise;
        self.lighting += o.lighting;
        self.ir_detect += o.ir_detect;
        self.color_resize += o.color_resize;
        self.color_register += o.color_register;
        self.color_detect += o.color_detect;
        self.people += o.people;
    }
    /// Every stage divided by `n`.
    pub fn mean(&self, n: usize) -> StageTimes {
        let k = 1.0 / n.max(1) as f64;
        StageTimes {
            denoise: self.denoise * k,
            lighting: self.lighting * k,
            ir_detect: self.ir_detect * k,
            color_resize: self.color_resize * k,
            color_register: self.color_register * k,
            color_detect: self.color_detect * k,
            people: self.people * k,
        }
    }
}

fn ms(t: std::time::Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// The pipeline with its state (the people stage carries tracker and follow target).
///
/// ```
/// use sunlit_pipeline::{demo, ModalityChoice, Pipeline, RunOptions};
/// let spec = RunOptions { modality: ModalityChoice::Ir, ..RunOptions::default() }.validate().unwrap();
/// let calib = demo::calibration(960, 540);
/// let model = sunlit_hog::Model::builtin("opencv-default").unwrap();
/// let mut pipeline = Pipeline::new(calib, model, spec.pipeline).unwrap();
/// let frame = demo::render_frame(&calib, 0, 0.0, false).unwrap().frame;
/// let r = pipeline.process(&frame).unwrap();
/// assert_eq!(r.frame, 1);
/// assert!(r.warnings.is_empty());
/// ```
pub struct Pipeline {
    spec: PipelineSpec,
    calib: RgbdCalibration,
    /// Colour camera at the detection size.
    color_detect_cam: CameraModel,
    ir_detector: Detector,
    color_detector: Detector,
    /// The colour detector with lighting adaptation around it (when `adaptive_lighting`).
    color_adaptive: Option<AdaptiveDetector>,
    registration: Option<Registration>,
    registered: Image<DepthMm>,
    /// `registered` holds the last frame's depth (the colour path registered it).
    registered_fresh: bool,
    /// The last frame's depth after denoising (for outputs beyond the people: registered depth, point clouds).
    last_depth: Option<Image<DepthMm>>,
    /// Stands in for a missing or unusable depth frame: every detection is then rejected for lack of depth and
    /// the tracks coast.
    no_depth: Image<DepthMm>,
    people: People,
}

impl Pipeline {
    /// Builds the pipeline for a rig. `model` is used for both modalities.
    pub fn new(
        calib: RgbdCalibration,
        model: Model,
        mut spec: PipelineSpec,
    ) -> Result<Self, RunError> {
        let (dw, dh) = spec
            .color_detect_size
            .resolve((calib.color.width(), calib.color.height()));
        spec.color_detect_size = ColorDetectSize::Fixed((dw, dh));
        let k = calib.color.intrinsics.scaled_to(dw, dh)?;
        let color_detect_cam = CameraModel::new(k, calib.color.distortion);
        let registration = if spec.modality != ModalityChoice::Ir {
            let rig = RgbdCalibration {
                color: color_detect_cam,
                ..calib
            };
            Some(Registration::new(
                &rig,
                RegisterSpec::with_upsample(Upsample::Nearest),
            )?)
        } else {
            None
        };
        spec.people.box_grid = match spec.modality.track_grid() {
            TrackGrid::Depth => Modality::Ir,
            TrackGrid::Color => Modality::Color,
        };
        if !spec.adaptive_lighting {
            spec.people.lighting = LightingSpec::new(sunlit_people::LightingOptions {
                color_weight_dark: 1.0,
                color_weight_glare: 1.0,
                color_weight_overexposed: 1.0,
                ..Default::default()
            })?;
        }
        let color_adaptive = if spec.adaptive_lighting {
            Some(AdaptiveDetector::new(
                model.clone(),
                spec.color_detector.clone(),
                spec.people.lighting,
                AdaptiveOptions::default(),
            )?)
        } else {
            None
        };
        Ok(Self {
            color_adaptive,
            ir_detector: Detector::new(model.clone(), spec.ir_detector.clone())?,
            color_detector: Detector::new(model, spec.color_detector.clone())?,
            registered: Image::new(dw, dh),
            registered_fresh: false,
            last_depth: None,
            no_depth: Image::new(calib.depth.width(), calib.depth.height()),
            registration,
            people: People::new(spec.people, calib)?.with_color_camera(color_detect_cam),
            color_detect_cam,
            calib,
            spec,
        })
    }

    /// The spec it runs with (its colour detection size resolved for the rig).
    pub fn spec(&self) -> &PipelineSpec {
        &self.spec
    }

    /// The colour detection size for this rig.
    pub fn color_detect_size(&self) -> (usize, usize) {
        self.spec
            .color_detect_size
            .resolve((self.calib.color.width(), self.calib.color.height()))
    }

    /// The rig's calibration.
    pub fn calibration(&self) -> &RgbdCalibration {
        &self.calib
    }

    /// The colour camera at the detection size (the grid of [`Pipeline::registered_depth`]).
    pub fn color_detect_camera(&self) -> &CameraModel {
        &self.color_detect_cam
    }

    /// The last processed frame's depth, denoised as the people stage used it; `None` when it had none.
    pub fn depth(&self) -> Option<&Image<DepthMm>> {
        self.last_depth.as_ref()
    }

    /// The last processed frame's depth registered onto the colour camera at the detection size: the colour
    /// path's registration when it ran on this frame, else computed now (IR-only runs, colour weighed 0).
    /// `None` when the frame had no depth.
    pub fn registered_depth(&mut self) -> Result<Option<&Image<DepthMm>>, RunError> {
        let Some(d) = &self.last_depth else {
            return Ok(None);
        };
        if !self.registered_fresh {
            if self.registration.is_none() {
                self.registration = Some(Registration::new(
                    &RgbdCalibration {
                        color: self.color_detect_cam,
                        ..self.calib
                    },
                    RegisterSpec::with_upsample(Upsample::Nearest),
                )?);
            }
            let Some(reg) = self.registration.as_mut() else {
                return Ok(None);
            };
            reg.depth_to_color_into(d, None, &mut self.registered)?;
            self.registered_fresh = true;
        }
        Ok(Some(&self.registered))
    }

    /// Which grid track boxes are on.
    pub fn track_grid(&self) -> TrackGrid {
        self.spec.modality.track_grid()
    }

    /// Full-resolution colour pixels per pixel of the colour detection grid.
    pub fn color_scale(&self) -> f64 {
        self.calib.color.intrinsics.width as f64 / self.color_detect_size().0 as f64
    }

    /// Runs one frame. Missing or wrong-size streams become warnings (that modality is skipped for the frame);
    /// only internal errors are `Err`.
    pub fn process(&mut self, frame: &Frame) -> Result<FrameResult, RunError> {
        let mut warnings = Vec::new();
        let mut tm = StageTimes::default();
        let want_ir = self.spec.modality.uses_ir();
        let want_color = self.spec.modality.uses_color();
        let dk = self.calib.depth.intrinsics;

        let t = std::time::Instant::now();
        let depth = match &frame.depth_mm {
            Some(d) if d.size() == (dk.width, dk.height) => {
                let ir = frame.ir.as_ref().filter(|ir| ir.size() == d.size());
                Some(denoise(d, ir, &self.spec.denoise)?.0)
            }
            Some(d) => {
                warnings.push(FrameWarning::DepthSize {
                    got: d.size(),
                    calibrated: (dk.width, dk.height),
                });
                None
            }
            None => {
                warnings.push(FrameWarning::NoDepth);
                None
            }
        };
        tm.denoise = ms(t);

        let color = match &frame.color {
            Some(c) if want_color => {
                let ck = &self.calib.color.intrinsics;
                if c.size() == (ck.width, ck.height) {
                    Some(c)
                } else {
                    warnings.push(FrameWarning::ColorSize {
                        got: c.size(),
                        calibrated: (ck.width, ck.height),
                    });
                    None
                }
            }
            None if want_color => {
                warnings.push(FrameWarning::NoColor);
                None
            }
            _ => None,
        };

        // Lighting first, measured once on the image the colour detector sees: a colour image the light has
        // ruined is not worth detecting on.
        let t = std::time::Instant::now();
        let small = color.map(|c| downscale_rgb_cow(c, self.color_detect_size()));
        tm.color_resize = ms(t);
        let t = std::time::Instant::now();
        let lighting_stats = match &small {
            Some(s) => Some(LightingStats::measure(s)?),
            None => None,
        };
        let color_weight = match &lighting_stats {
            Some(stats) => {
                self.spec
                    .people
                    .lighting
                    .weights(self.spec.people.lighting.classify(stats))
                    .color
            }
            None => 0.0,
        };
        tm.lighting = ms(t);

        let mut ir_dets = Vec::new();
        if want_ir {
            match (&frame.ir, &depth) {
                (Some(ir), Some(d)) if ir.size() == d.size() => {
                    let t = std::time::Instant::now();
                    ir_dets = self
                        .ir_detector
                        .detect_gray(&ir_to_gray8(ir, &self.spec.ir_mapping))?;
                    tm.ir_detect = ms(t);
                }
                (Some(_), Some(_)) => warnings.push(FrameWarning::IrDepthSize),
                (None, _) => warnings.push(FrameWarning::NoIr),
                (Some(_), None) => warnings.push(FrameWarning::IrWithoutDepth),
            }
        }

        let color_scale = self.color_scale();
        let mut color_dets = Vec::new();
        let mut registered = None;
        self.registered_fresh = false;
        if let (Some(small), Some(stats), Some(d), Some(reg)) =
            (&small, &lighting_stats, &depth, self.registration.as_mut())
        {
            if color_weight > 0.0 {
                let t = std::time::Instant::now();
                reg.depth_to_color_into(d, None, &mut self.registered)?;
                self.registered_fresh = true;
                tm.color_register = ms(t);
                registered = Some(&self.registered);
                let t = std::time::Instant::now();
                color_dets = match &self.color_adaptive {
                    Some(a) => a.detect_rgb_measured(small, stats.clone())?.detections,
                    None => self.color_detector.detect_rgb(small)?,
                };
                tm.color_detect = ms(t);
            }
        }

        let t = std::time::Instant::now();
        let r = self.people.process(&PeopleFrame {
            timestamp_ns: frame.timestamp_ns,
            depth: depth.as_ref().unwrap_or(&self.no_depth),
            ir_detections: &ir_dets,
            color: color.map(|image| ColorInput {
                image,
                lighting: lighting_stats.as_ref(),
                detections: &color_dets,
                registered_depth: registered,
                camera: &self.color_detect_cam,
            }),
        })?;
        let mut records: Vec<DetectionRecord> = ir_dets
            .iter()
            .zip(&r.ir_outcomes)
            .map(|(d, o)| record(Modality::Ir, d, o, 1.0))
            .chain(
                color_dets
                    .iter()
                    .zip(&r.color_outcomes)
                    .map(|(d, o)| record(Modality::Color, d, o, color_scale)),
            )
            .collect();
        // Which detection each updated track took: its box is the fused person's box on the track grid, and the
        // person's sources are the k-th kept detection of each modality (kept detections are located in order).
        let kept_of = |m: Modality| -> Vec<usize> {
            records
                .iter()
                .enumerate()
                .filter(|(_, d)| d.modality == m && d.kept)
                .map(|(i, _)| i)
                .collect()
        };
        let (kept_ir, kept_color) = (kept_of(Modality::Ir), kept_of(Modality::Color));
        let box_grid = self.spec.people.box_grid;
        let mut track_records = Vec::new();
        for t in r
            .tracks
            .iter()
            .filter(|t| t.status == TrackStatus::Confirmed && t.updated)
        {
            let person = r.people.iter().find(|p| {
                let b = if box_grid == Modality::Ir {
                    p.ir_box
                } else {
                    p.color_box
                };
                b == Some(t.bbox)
            });
            if let Some(p) = person {
                for ri in p
                    .fused
                    .ir
                    .and_then(|i| kept_ir.get(i))
                    .into_iter()
                    .chain(p.fused.color.and_then(|i| kept_color.get(i)))
                {
                    records[*ri].track_id = Some(t.id);
                }
            }
            let s = if box_grid == Modality::Color {
                color_scale
            } else {
                1.0
            };
            track_records.push(TrackRecord {
                id: t.id,
                bbox: t.bbox.scaled(s).to_array(),
                score: t.score,
                camera_m: t.camera_m,
                ground_m: t.position_m,
                velocity_mps: t.velocity_mps,
            });
        }
        tm.people = ms(t);
        self.last_depth = depth;
        let lighting = match (r.lighting, r.condition) {
            (Some(stats), Some(condition)) => Some(LightingRecord {
                stats,
                condition,
                weights: r.weights,
            }),
            _ => None,
        };
        Ok(FrameResult {
            frame: frame.index + 1,
            timestamp_ns: frame.timestamp_ns,
            modality: self.spec.modality,
            lighting,
            detections: records,
            tracks: track_records,
            follow: r.follow,
            warnings,
            timings_ms: tm,
        })
    }
}

fn record(modality: Modality, det: &Detection, out: &FilterOutcome, scale: f64) -> DetectionRecord {
    DetectionRecord {
        modality,
        window: det.window.scaled(scale).to_array(),
        person: det.person.scaled(scale).to_array(),
        score: det.score,
        kept: out.kept,
        reject_reason: out.reason,
        torso_depth_m: out.torso_depth_m,
        height_m: out.height_m,
        track_id: None,
    }
}

/// Colour at the detection size: a 2x2 box filter for exact halving (the Kinect v2 case), else OpenCV's
/// bit-exact bilinear resize.
pub fn downscale_rgb(img: &Image<Rgb8>, size: (usize, usize)) -> Image<Rgb8> {
    downscale_rgb_cow(img, size).into_owned()
}

/// [`downscale_rgb`], borrowing the image when it already has the size.
fn downscale_rgb_cow(img: &Image<Rgb8>, size: (usize, usize)) -> Cow<'_, Image<Rgb8>> {
    let (w, h) = img.size();
    let (tw, th) = size;
    if (tw, th) == (w, h) {
        return Cow::Borrowed(img);
    }
    if tw * 2 != w || th * 2 != h {
        return Cow::Owned(sunlit_hog::resize_linear_exact_rgb(img, tw, th));
    }
    let src = img.as_slice();
    let mut out = vec![0u8; tw * th * 3];
    for (y, row) in out.chunks_exact_mut(tw * 3).enumerate() {
        let r0 = &src[(2 * y) * w * 3..(2 * y + 1) * w * 3];
        let r1 = &src[(2 * y + 1) * w * 3..(2 * y + 2) * w * 3];
        for x in 0..tw {
            for c in 0..3 {
                let i = 6 * x + c;
                let s = r0[i] as u16 + r0[i + 3] as u16 + r1[i] as u16 + r1[i + 3] as u16;
                row[3 * x + c] = ((s + 2) / 4) as u8;
            }
        }
    }
    Cow::Owned(Image::from_vec(tw, th, out).unwrap_or_else(|_| Image::new(tw, th)))
}
