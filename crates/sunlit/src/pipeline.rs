//! The per-frame pipeline behind `sunlit run`: detection on IR and/or colour, the depth filter, 3D people,
//! fusion, tracking and the follow target. No file IO here: frames in, records out.
//!
//! Per frame:
//! 1. depth is cleaned (range limits, flying pixels; `sunlit_register::denoise`);
//! 2. the colour image's lighting is measured (`LightingStats`) and turned into modality weights;
//! 3. IR: 16-bit IR → 8-bit (`sunlit_hog::ir_to_gray8`) → HOG → depth filter on the depth grid;
//!    colour: downscaled to the detection size → HOG → depth registered onto that grid → depth filter;
//! 4. kept detections are located in 3D and on the ground, fused across modalities (a person seen by both
//!    counts once), then tracked (Kalman + Hungarian) and the follow target is updated.
//!
//! Track boxes live on the depth grid for `--modality ir` and on the full-resolution colour grid otherwise.

use serde::Serialize;
use sunlit_camera::{CameraModel, RgbdCalibration};
use sunlit_core::{DepthMm, Detection, Frame, Image, Modality, Rgb8};
use sunlit_hog::{ir_to_gray8, Detector, DetectorSpec, IrMapping, Model};
use sunlit_people::{
    color_box_from_depth, fuse, locate, DepthFilter, DepthFilterSpec, DepthNoise, FilterOutcome,
    FollowSpec, FollowState, FollowTarget, FusionSpec, GroundPlane, LightingCondition,
    LightingSpec, LightingStats, Located, ModalityWeights, Observation, Tracker, TrackerSpec,
};
use sunlit_register::{denoise, DenoiseSpec, RegisterSpec, Registration, Upsample};

/// Which detectors run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum ModalityChoice {
    Ir,
    Color,
    Both,
}

/// Everything the pipeline needs to know, validated once.
#[derive(Debug, Clone)]
pub struct PipelineSpec {
    pub modality: ModalityChoice,
    /// Colour is detected at this size (the paper's colour path at 960x540 keeps it real-time).
    pub color_detect_size: (usize, usize),
    pub ir_mapping: IrMapping,
    pub ir_detector: DetectorSpec,
    pub color_detector: DetectorSpec,
    pub depth_filter: DepthFilterSpec,
    pub denoise: DenoiseSpec,
    pub tracker: TrackerSpec,
    pub follow: FollowSpec,
    pub lighting: LightingSpec,
    pub fusion: FusionSpec,
    /// Camera height and tilt (radians, positive = looking down) of the ToF camera above the ground.
    pub ground: GroundPlane,
    pub noise: DepthNoise,
    /// Apply the lighting weights (off = colour and IR always weigh 1).
    pub adaptive_lighting: bool,
}

/// Errors that stop the pipeline (bad calibration or configuration); per-frame problems are reported in
/// [`FrameResult::warnings`] instead.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    #[error("detector: {0}")]
    Hog(#[from] sunlit_hog::HogError),
    #[error("registration: {0}")]
    Register(#[from] sunlit_register::RegisterError),
    #[error("people: {0}")]
    People(#[from] sunlit_people::PeopleError),
    #[error("camera: {0}")]
    Camera(#[from] sunlit_camera::CameraError),
    #[error("{0}")]
    Invalid(String),
}

/// One detection as written to `detections.jsonl`: coordinates on its own modality's grid (colour: full resolution).
#[derive(Debug, Clone, Serialize)]
pub struct DetectionRecord {
    pub modality: Modality,
    pub window: [f64; 4],
    #[serde(rename = "box")]
    pub person: [f64; 4],
    pub score: f64,
    pub kept: bool,
    pub reject_reason: Option<&'static str>,
    pub torso_depth_m: Option<f64>,
    pub height_m: Option<f64>,
    pub track_id: Option<u64>,
}

/// One confirmed track in a frame.
#[derive(Debug, Clone, Serialize)]
pub struct TrackRecord {
    pub id: u64,
    pub bbox: [f64; 4],
    pub score: f64,
    /// Torso point in the ToF camera's frame (metres), when known.
    pub camera_m: Option<[f64; 3]>,
    pub ground_m: [f64; 2],
    pub velocity_mps: [f64; 2],
}

/// The lighting measure of a frame.
#[derive(Debug, Clone, Serialize)]
pub struct LightingRecord {
    pub stats: LightingStats,
    pub condition: LightingCondition,
    pub weights: ModalityWeights,
}

/// Everything the pipeline says about one frame.
#[derive(Debug, Clone, Serialize)]
pub struct FrameResult {
    /// 1-based frame number (MOTChallenge convention).
    pub frame: usize,
    pub timestamp_ns: u64,
    pub modality: ModalityChoice,
    pub lighting: Option<LightingRecord>,
    pub detections: Vec<DetectionRecord>,
    pub tracks: Vec<TrackRecord>,
    pub follow: FollowState,
    /// Streams that were expected but missing or unusable in this frame (the frame still ran on the rest).
    pub warnings: Vec<String>,
    /// Wall time of each stage (ms).
    pub timings_ms: StageTimes,
}

/// Wall time of the pipeline's stages in one frame (milliseconds).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct StageTimes {
    pub denoise: f64,
    pub lighting: f64,
    pub ir_detect: f64,
    pub color_resize: f64,
    pub color_register: f64,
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

/// The pipeline with its state (tracker, follow target, temporal buffers).
pub struct Pipeline {
    spec: PipelineSpec,
    calib: RgbdCalibration,
    /// Colour camera at the detection size.
    color_detect_cam: CameraModel,
    ir_detector: Detector,
    color_detector: Detector,
    filter: DepthFilter,
    registration: Option<Registration>,
    registered: Image<DepthMm>,
    tracker: Tracker,
    follow: FollowTarget,
}

impl Pipeline {
    /// Builds the pipeline for a rig. `model` is used for both modalities.
    pub fn new(
        calib: RgbdCalibration,
        model: Model,
        spec: PipelineSpec,
    ) -> Result<Self, PipelineError> {
        let (dw, dh) = spec.color_detect_size;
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
        Ok(Self {
            ir_detector: Detector::new(model.clone(), spec.ir_detector.clone())?,
            color_detector: Detector::new(model, spec.color_detector.clone())?,
            filter: DepthFilter::new(spec.depth_filter),
            registered: Image::new(dw, dh),
            registration,
            tracker: Tracker::new(spec.tracker),
            follow: FollowTarget::new(spec.follow),
            color_detect_cam,
            calib,
            spec,
        })
    }

    pub fn spec(&self) -> &PipelineSpec {
        &self.spec
    }

    /// Which grid track boxes are on.
    pub fn track_grid(&self) -> &'static str {
        if self.spec.modality == ModalityChoice::Ir {
            "depth"
        } else {
            "color"
        }
    }

    /// Runs one frame. Missing or wrong-size streams become warnings (that modality is skipped for the frame);
    /// only internal errors are `Err`.
    pub fn process(&mut self, frame: &Frame) -> Result<FrameResult, PipelineError> {
        let mut warnings = Vec::new();
        let mut tm = StageTimes::default();
        let t_frame = std::time::Instant::now();
        let want_ir = self.spec.modality != ModalityChoice::Color;
        let want_color = self.spec.modality != ModalityChoice::Ir;
        let dk = self.calib.depth.intrinsics;

        // Depth: required by every path (the depth filter); checked against the calibration.
        let t = std::time::Instant::now();
        let depth = match &frame.depth_mm {
            Some(d) if d.size() == (dk.width, dk.height) => {
                let (clean, _) = denoise(
                    d,
                    frame.ir.as_ref().filter(|ir| ir.size() == d.size()),
                    &self.spec.denoise,
                )?;
                Some(clean)
            }
            Some(d) => {
                warnings.push(format!(
                    "depth is {}x{}, calibration says {}x{}: frame has no depth",
                    d.width(),
                    d.height(),
                    dk.width,
                    dk.height
                ));
                None
            }
            None => {
                warnings.push("no depth frame".into());
                None
            }
        };

        let color = match (&frame.color, want_color) {
            (Some(c), true) => {
                let ck = &self.calib.color.intrinsics;
                if c.size() == (ck.width, ck.height) {
                    Some(c)
                } else {
                    warnings.push(format!(
                        "colour is {}x{}, calibration says {}x{}: colour skipped",
                        c.width(),
                        c.height(),
                        ck.width,
                        ck.height
                    ));
                    None
                }
            }
            (None, true) if want_color => {
                warnings.push("no colour frame".into());
                None
            }
            _ => None,
        };

        tm.denoise = ms(t);
        let t = std::time::Instant::now();
        let lighting = match color {
            Some(c) => {
                let stats = LightingStats::measure(c)?;
                let condition = self.spec.lighting.classify(&stats);
                let weights = if self.spec.adaptive_lighting {
                    self.spec.lighting.weights(condition)
                } else {
                    ModalityWeights {
                        color: 1.0,
                        ir: 1.0,
                    }
                };
                Some(LightingRecord {
                    stats,
                    condition,
                    weights,
                })
            }
            None => None,
        };
        let weights = lighting
            .as_ref()
            .map(|l| l.weights)
            .unwrap_or(ModalityWeights {
                color: 1.0,
                ir: 1.0,
            });

        tm.lighting = ms(t);
        let mut records = Vec::new();
        let mut ir_located = Vec::new();
        let mut ir_rec_idx = Vec::new();
        if want_ir && weights.ir > 0.0 {
            match (&frame.ir, &depth) {
                (Some(ir), Some(depth)) if ir.size() == depth.size() => {
                    let t = std::time::Instant::now();
                    let grey = ir_to_gray8(ir, &self.spec.ir_mapping);
                    let dets = self.ir_detector.detect_gray(&grey)?;
                    tm.ir_detect = ms(t);
                    for det in dets {
                        let out = self.filter.apply(&det, depth, &dk)?;
                        if let Some(p) = out
                            .kept
                            .then(|| {
                                locate(
                                    &out,
                                    &self.calib.depth,
                                    Some(&self.spec.ground),
                                    &self.spec.noise,
                                )
                            })
                            .flatten()
                        {
                            ir_located.push(Located {
                                detection: det,
                                person: p,
                            });
                            ir_rec_idx.push(records.len());
                        }
                        records.push(record(Modality::Ir, &det, &out, 1.0));
                    }
                }
                (Some(_), Some(_)) => warnings.push("IR and depth sizes differ: IR skipped".into()),
                (None, _) => warnings.push("no IR frame".into()),
                (Some(_), None) => warnings
                    .push("IR without depth: IR detections cannot be checked, skipped".into()),
            }
        }

        let mut color_located = Vec::new();
        let mut color_rec_idx = Vec::new();
        let color_scale =
            self.calib.color.intrinsics.width as f64 / self.spec.color_detect_size.0 as f64;
        if want_color && weights.color > 0.0 {
            if let (Some(c), Some(depth), Some(reg)) = (color, &depth, self.registration.as_mut()) {
                let t = std::time::Instant::now();
                let small = downscale_rgb(c, self.spec.color_detect_size);
                tm.color_resize = ms(t);
                let t = std::time::Instant::now();
                reg.depth_to_color_into(depth, None, &mut self.registered)?;
                tm.color_register = ms(t);
                let ck = self.color_detect_cam.intrinsics;
                let t = std::time::Instant::now();
                let dets = self.color_detector.detect_rgb(&small)?;
                tm.color_detect = ms(t);
                for det in dets {
                    let out = self.filter.apply(&det, &self.registered, &ck)?;
                    if let Some(p) = out
                        .kept
                        .then(|| locate(&out, &self.color_detect_cam, None, &self.spec.noise))
                        .flatten()
                    {
                        color_located.push(Located {
                            detection: det,
                            person: p,
                        });
                        color_rec_idx.push(records.len());
                    }
                    records.push(record(Modality::Color, &det, &out, color_scale));
                }
            }
        }

        // Fuse, then track on the ground.
        let fused = fuse(
            &ir_located,
            &color_located,
            &self.calib.color_from_depth,
            weights,
            &self.spec.fusion,
        );
        let mut observations = Vec::with_capacity(fused.len());
        let mut obs_records = Vec::with_capacity(fused.len());
        for f in &fused {
            let ground = self.spec.ground.to_ground(f.depth_frame_m);
            // the box for MOT output, on the track grid
            let bbox = match (self.spec.modality, f.ir, f.color) {
                (ModalityChoice::Ir, Some(i), _) => ir_located[i].detection.person,
                (_, _, Some(c)) => color_located[c].detection.person.scaled(color_scale),
                (_, Some(i), None) => {
                    let l = &ir_located[i];
                    color_box_from_depth(
                        &l.detection.person,
                        l.person.camera_m[2],
                        &self.calib,
                        &self.calib.color,
                    )
                    .unwrap_or(l.detection.person)
                }
                _ => continue,
            };
            let appearance = color.and_then(|c| {
                let b = if self.spec.modality == ModalityChoice::Ir {
                    None
                } else {
                    Some(bbox)
                };
                b.and_then(|b| sunlit_people::ColorHistogram::from_torso(c, &b))
            });
            let cov = f.ir.and_then(|i| ir_located[i].person.ground_cov);
            observations.push(Observation {
                ground_cov: cov,
                camera_m: Some(f.depth_frame_m),
                score: f.confidence,
                appearance,
                ..Observation::at(ground, bbox)
            });
            obs_records.push(
                f.ir.map(|i| ir_rec_idx[i])
                    .into_iter()
                    .chain(f.color.map(|c| color_rec_idx[c]))
                    .collect::<Vec<_>>(),
            );
        }
        let tracks = self.tracker.update(frame.timestamp_ns, &observations)?;
        let mut track_records = Vec::new();
        for t in tracks {
            if let Some(o) = t.observation {
                for &ri in obs_records.get(o).map(Vec::as_slice).unwrap_or(&[]) {
                    records[ri].track_id = Some(t.id);
                }
            }
            if t.status == sunlit_people::TrackStatus::Confirmed && t.updated {
                track_records.push(TrackRecord {
                    id: t.id,
                    bbox: t.bbox.to_array(),
                    score: t.score,
                    camera_m: t.camera_m,
                    ground_m: t.position_m,
                    velocity_mps: t.velocity_mps,
                });
            }
        }
        let follow = self.follow.update(frame.timestamp_ns, tracks);
        tm.people = (ms(t_frame)
            - tm.denoise
            - tm.lighting
            - tm.ir_detect
            - tm.color_resize
            - tm.color_register
            - tm.color_detect)
            .max(0.0);
        Ok(FrameResult {
            frame: frame.index + 1,
            timestamp_ns: frame.timestamp_ns,
            modality: self.spec.modality,
            lighting,
            detections: records,
            tracks: track_records,
            follow,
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
        reject_reason: out.reason.map(|r| r.as_str()),
        torso_depth_m: out.torso_depth_m,
        height_m: out.height_m,
        track_id: None,
    }
}

/// Colour at the detection size: a 2x2 box filter for exact halving (the Kinect v2 case), else OpenCV's
/// bit-exact bilinear resize.
pub fn downscale_rgb(img: &Image<Rgb8>, size: (usize, usize)) -> Image<Rgb8> {
    let (w, h) = img.size();
    let (tw, th) = size;
    if (tw, th) == (w, h) {
        return img.clone();
    }
    if tw * 2 != w || th * 2 != h {
        return sunlit_hog::resize_linear_exact_rgb(img, tw, th);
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
    Image::from_vec(tw, th, out).unwrap_or_else(|_| Image::new(tw, th))
}
