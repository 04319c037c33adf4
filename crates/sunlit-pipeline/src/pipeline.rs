//! The per-frame pipeline: people found in depth and by HOG on IR and/or colour, then the people stage
//! (`sunlit_people::People`: depth filter, 3D, fusion, tracking, follow target). No IO: frames in, [`FrameResult`]s
//! out.
//!
//! Per frame:
//! 1. depth is cleaned (range limits, flying pixels; `sunlit_register::denoise`);
//! 2. colour is brought to the detection size and its lighting measured there, once: the measure decides the
//!    colour weight (a modality the light makes useless is not even run), the adaptive detector's measures and the
//!    people stage's fusion weights;
//! 3. depth people ([`DepthStageSpec`], on by default): `sunlit_depth::DepthDetector` on the frame's depth as the
//!    camera gave it (its own checks tell saturation and flying pixels), starting from the mounting's ground plane
//!    while the depth agrees with it, else from the plane of the previous frame (carried); each candidate scored by HOG only around its body box at its scale, on the IR image and/or the colour
//!    image at the detection size (whichever run and the light allows: `score_around_*`), the scores combined by
//!    `sunlit_depth::confirm` — a candidate no image confirms keeps its depth confidence (darkness, glare, cut by
//!    the frame). A frame the detector cannot use is a [`FrameWarning::Depth`]; the image detectors carry on;
//! 4. IR: 16-bit IR → 8-bit (`sunlit_hog::ir_to_gray8`) → HOG on the depth grid;
//!    colour: HOG at the detection size (with `adaptive_lighting`, `sunlit_light::AdaptiveDetector`), with depth
//!    registered onto that grid;
//! 5. `People::process` judges every image detection by depth, locates, fuses (IR + colour in 3D, then the depth
//!    people by ground position: `sunlit_people::fuse_depth`), tracks and follows.
//!
//! Track boxes live on the depth grid for runs without colour and on the full-resolution colour grid otherwise
//! ([`ModalityChoice::track_grid`]).

use crate::options::{ModalityChoice, TrackGrid};
use crate::RunError;
use serde::Serialize;
use std::borrow::Cow;
use std::fmt;
use sunlit_camera::{CameraModel, RgbdCalibration};
use sunlit_core::{BBox, DepthMm, Detection, Frame, Image, Modality, Rgb8};
use sunlit_depth::{
    confirm, ConfirmSpec, DepthCandidate, DepthDetections, DepthDetector, DepthDetectorSpec,
    DepthStatus, ImageScores,
};
use sunlit_hog::{ir_to_gray8, AroundSpec, Detector, DetectorSpec, IrMapping, Model};
use sunlit_light::{AdaptiveDetector, AdaptiveOptions};
use sunlit_people::{
    ColorInput, DepthPerson, FilterOutcome, FollowState, GroundPlane, GroundSource,
    LightingCondition, LightingSpec, LightingStats, ModalityWeights, People, PeopleFrame,
    PeopleSpec, RejectReason, TrackStatus,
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
    /// People found in depth, confirmed by the images; `None`: off.
    pub depth: Option<DepthStageSpec>,
}

/// The depth detection stage's options, each validated.
#[derive(Debug, Clone, Copy)]
pub struct DepthStageSpec {
    /// The depth people detector.
    pub detector: DepthDetectorSpec,
    /// The HOG score from which an image confirms a candidate.
    pub confirm: ConfirmSpec,
    /// Where HOG looks around a candidate's body box, at how many pyramid levels.
    pub around: AroundSpec,
    /// The scales full-image HOG searches on the frames the depth detector ran on.
    pub full_image: FullImageSearch,
}

/// The scales full-image HOG searches on a frame the depth detector ran on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FullImageSearch {
    /// The whole pyramid.
    All,
    /// Only people farther than the depth detector's range (`max_range_m`): the pyramid levels where a person of
    /// `tallest_m` at that range looks at least as tall as the level's person box, and the rows where someone
    /// standing on the detector's ground plane (give or take 0.3 m) beyond that range can appear. On the Kinect
    /// v2's IR grid (fy 365) no level is far (a 2.1 m person at 8.5 m is 90 px, the smallest person box 96 px),
    /// so IR HOG then runs only around the depth candidates; on the 960x540 colour grid the finest 7 of about 30
    /// levels are, over 272 of its 540 rows for a level camera 1 m up (about a third of the whole pyramid's
    /// work).
    BeyondDepth {
        /// Height of the tallest person to find (m).
        tallest_m: f64,
    },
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
    /// The depth detector could not (fully) use the frame's depth; the image detectors carried on.
    Depth(DepthStatus),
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
            FrameWarning::Depth(status) => f.write_str(status.message()),
        }
    }
}

/// Remembers which warnings a run has had, so a front end can tell each kind once (the [`Summary`] counts
/// them all).
///
/// [`Summary`]: crate::Summary
#[derive(Debug, Clone, Default)]
pub struct WarnOnce {
    seen: std::collections::BTreeSet<FrameWarning>,
}

impl WarnOnce {
    /// The depth detector's warnings of `r` not seen before in this run.
    pub fn new_depth_warnings(&mut self, r: &FrameResult) -> Vec<FrameWarning> {
        r.warnings
            .iter()
            .filter(|w| matches!(w, FrameWarning::Depth(_)))
            .filter(|w| self.seen.insert(**w))
            .copied()
            .collect()
    }
}

fn status_name<S: serde::Serializer>(s: &Option<DepthStatus>, ser: S) -> Result<S::Ok, S::Error> {
    match s {
        Some(s) => ser.serialize_str(s.name()),
        None => ser.serialize_none(),
    }
}

impl Serialize for FrameWarning {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// The detector a detection came from (`modality` in `detections.jsonl`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DetectionModality {
    /// HOG on the IR image (boxes on the depth grid).
    Ir,
    /// HOG on the colour image (boxes on the full-resolution colour grid).
    Color,
    /// The depth people detector (boxes on the depth grid).
    Depth,
}

impl DetectionModality {
    /// The name in output files.
    pub fn as_str(self) -> &'static str {
        match self {
            DetectionModality::Ir => "ir",
            DetectionModality::Color => "color",
            DetectionModality::Depth => "depth",
        }
    }
    /// The image grid its boxes are on (depth detections: the ToF camera's, IR's).
    pub fn grid(self) -> Modality {
        match self {
            DetectionModality::Color => Modality::Color,
            DetectionModality::Ir | DetectionModality::Depth => Modality::Ir,
        }
    }
}

impl fmt::Display for DetectionModality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What the depth detector says of one of its detections, beside the common fields.
#[derive(Debug, Clone, Serialize)]
pub struct DepthRecord {
    /// The depth shape's own confidence, before the images had their say (the record's `score` includes them).
    pub depth_confidence: f64,
    /// The images whose HOG score around the candidate confirmed it (`ir`, `color`); empty: depth alone.
    pub confirmed_by: Vec<&'static str>,
    /// HOG scores around the candidate (`None`: not looked at there, or no window fits).
    pub hog_ir: Option<f64>,
    /// HOG score around the candidate's box on the colour detection grid.
    pub hog_color: Option<f64>,
    /// Horizontal distance from the ToF camera (m).
    pub range_m: f64,
    /// Ground position `[x, z]` on the detector's plane (m).
    pub ground_m: [f64; 2],
    /// The head is cut by the image's top; the legs by its bottom.
    pub head_out: bool,
    /// The legs are cut by the image's bottom.
    pub legs_out: bool,
    /// The depth pixels the candidate covers `[x, y, w, h]` (the record's `box` is the whole body).
    pub visible_box: [f64; 4],
    /// The whole body on the full-resolution colour grid, when the colour camera sees it.
    pub color_box: Option<[f64; 4]>,
}

/// One detection as written to `detections.jsonl`: coordinates on its own modality's grid (colour: full
/// resolution; depth: the depth grid).
#[derive(Debug, Clone, Serialize)]
pub struct DetectionRecord {
    /// The detector it came from.
    pub modality: DetectionModality,
    /// The detector window `[x, y, w, h]` (pixels).
    pub window: [f64; 4],
    /// The person box inside the window `[x, y, w, h]` (pixels).
    #[serde(rename = "box")]
    pub person: [f64; 4],
    /// SVM score (depth: the confidence in 0..=1, the images' confirmation included).
    pub score: f64,
    /// Whether the depth filter kept it (depth detections: always).
    pub kept: bool,
    /// Why the depth filter rejected it.
    pub reject_reason: Option<RejectReason>,
    /// Torso depth (m), where the torso patch had depth (depth: the upper body's).
    pub torso_depth_m: Option<f64>,
    /// Physical height implied by the torso depth (m) (depth: the top of what is seen, above the ground).
    pub height_m: Option<f64>,
    /// The confirmed track it updated.
    pub track_id: Option<u64>,
    /// Depth detections only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub depth: Option<DepthRecord>,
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
    /// What the depth detector could do with the frame (`None`: off, or the frame had no usable depth).
    #[serde(serialize_with = "status_name")]
    pub depth_status: Option<DepthStatus>,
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

/// Wall time of the pipeline's stages in one frame (milliseconds). The depth detector runs on one thread beside
/// depth clean-up, colour resize and lighting on another, so the stages' sum can exceed the frame's time.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct StageTimes {
    /// Depth clean-up.
    pub denoise: f64,
    /// The depth people detector.
    pub depth_detect: f64,
    /// HOG around the depth candidates (IR and colour) and their confirmation.
    pub depth_confirm: f64,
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
        self.depth_detect += o.depth_detect;
        self.depth_confirm += o.depth_confirm;
        self.lighting += o.lighting;
        self.ir_detect += o.ir_detect;
        self.color_resize += o.color_resize;
        self.color_register += o.color_register;
        self.color_detect += o.color_detect;
        self.people += o.people;
    }
    /// The sum of the stages (ms; overlapping stages counted each).
    pub fn total(&self) -> f64 {
        self.denoise
            + self.depth_detect
            + self.depth_confirm
            + self.lighting
            + self.ir_detect
            + self.color_resize
            + self.color_register
            + self.color_detect
            + self.people
    }
    /// Every stage divided by `n`.
    pub fn mean(&self, n: usize) -> StageTimes {
        let k = 1.0 / n.max(1) as f64;
        StageTimes {
            denoise: self.denoise * k,
            depth_detect: self.depth_detect * k,
            depth_confirm: self.depth_confirm * k,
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
    /// The full-image detectors on frames the depth detector ran on (only the levels beyond its range; `None`
    /// inside: no level is).
    far: Option<FarDetectors>,
    registration: Option<Registration>,
    registered: Image<DepthMm>,
    /// `registered` holds the last frame's depth (the colour path registered it).
    registered_fresh: bool,
    /// The last frame's depth after denoising (for outputs beyond the people: registered depth, point clouds).
    last_depth: Option<Image<DepthMm>>,
    /// Stands in for a missing or unusable depth frame: every detection is then rejected for lack of depth and
    /// the tracks coast.
    no_depth: Image<DepthMm>,
    /// The depth detection stage, when on.
    depth_stage: Option<DepthStage>,
    people: People,
}

/// Full-image HOG restricted to people beyond the depth detector's range: the pyramid levels of their size, and
/// the image rows where someone standing on the ground beyond that range can appear (a band around the horizon,
/// from the plane the depth detector used). Detectors are rebuilt when the band moves.
struct FarDetectors {
    ir: Option<FarDetector>,
    color: Option<FarDetector>,
    adaptive: bool,
    lighting: LightingSpec,
    model: Model,
    range_m: f64,
    tallest_m: f64,
}

/// One image's far detector and the band it was built for.
struct FarDetector {
    /// The level-limited spec, without a region.
    spec: DetectorSpec,
    /// The camera of the image it runs on, and the ToF → camera transform.
    camera: CameraModel,
    camera_from_depth: sunlit_camera::RigidTransform,
    /// Rows `[y0, y1)` searched and the detectors for them (`None`: not built yet).
    built: Option<((usize, usize), Detector, Option<AdaptiveDetector>)>,
}

/// How far the ground under a person beyond the depth range may lie below or above the plane (slopes, kerbs, a
/// plane a little off), in metres.
const FAR_GROUND_SLACK_M: f64 = 0.3;

impl FarDetectors {
    /// The far detector of one image for this frame's `plane` (`None`: none runs, no level or no row is far).
    fn for_frame<'a>(
        d: &'a mut Option<FarDetector>,
        plane: Option<&GroundPlane>,
        model: &Model,
        lighting: LightingSpec,
        adaptive: bool,
        (range_m, tallest_m): (f64, f64),
    ) -> Result<Option<(&'a Detector, Option<&'a AdaptiveDetector>)>, RunError> {
        let Some(fd) = d.as_mut() else {
            return Ok(None);
        };
        let rows = match plane {
            Some(g) => far_rows(g, fd, range_m, tallest_m, model),
            None => Some((0, fd.camera.height())),
        };
        let Some(rows) = rows else {
            return Ok(None);
        };
        if fd.built.as_ref().map(|b| b.0) != Some(rows) {
            let spec = fd
                .spec
                .to_builder()
                .roi(Some(sunlit_hog::Roi {
                    x: 0,
                    y: rows.0,
                    w: fd.camera.width(),
                    h: rows.1 - rows.0,
                }))
                .build()?;
            let a = if adaptive {
                Some(AdaptiveDetector::new(
                    model.clone(),
                    spec.clone(),
                    lighting,
                    AdaptiveOptions::default(),
                )?)
            } else {
                None
            };
            fd.built = Some((rows, Detector::new(model.clone(), spec)?, a));
        }
        Ok(fd.built.as_ref().map(|(_, d, a)| (d, a.as_ref())))
    }
}

/// The rows of `fd`'s image where a person standing beyond `range_m` can be seen whole by one of its windows: the
/// head and foot points of people at `range_m` and far away (every bearing), the ground taken up to
/// [`FAR_GROUND_SLACK_M`] off the plane, widened by the windows' margins above and below the person box, rounded
/// out to the window stride. `None` when no window fits in them.
fn far_rows(
    g: &GroundPlane,
    fd: &FarDetector,
    range_m: f64,
    tallest_m: f64,
    model: &Model,
) -> Option<(usize, usize)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for d in [range_m, 1000.0] {
        for k in 0..=24 {
            let bearing = (k as f64 / 12.0 - 1.0) * 1.4; // ±80°
            let at = [d * bearing.sin(), d * bearing.cos()];
            for h in [-FAR_GROUND_SLACK_M, tallest_m + FAR_GROUND_SLACK_M] {
                let p = fd.camera_from_depth.apply(g.from_ground(at, h));
                if p[2] <= 0.05 {
                    continue;
                }
                if let Some(q) = fd.camera.project(p) {
                    if q[0] >= 0.0 && q[0] < fd.camera.width() as f64 {
                        lo = lo.min(q[1]);
                        hi = hi.max(q[1]);
                    }
                }
            }
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    // the largest far level's window margins around its person box
    let s = fd.spec.scale().powi(fd.spec.max_levels() as i32 - 1) / fd.spec.upscale();
    let pb = model.person_box();
    let (_, win_h) = model.window();
    let above = pb.y * s;
    let below = (win_h as f64 - pb.y - pb.h) * s;
    let step = fd.spec.win_stride().1 as f64;
    let h = fd.camera.height() as f64;
    let y0 = (((lo - above) / step).floor() * step).clamp(0.0, h);
    let y1 = (((hi + below) / step).ceil() * step).clamp(0.0, h);
    ((y1 - y0) >= win_h as f64 / fd.spec.upscale()).then_some((y0 as usize, y1 as usize))
}

/// Pyramid levels whose person box is no taller than a `tallest_m` person at `range_m` on a grid of focal
/// length `fy` (0: none).
fn far_levels(spec: &DetectorSpec, model: &Model, fy: f64, tallest_m: f64, range_m: f64) -> usize {
    let far_px = fy * tallest_m / range_m;
    let pb = model.person_box().h / spec.upscale();
    let mut n = 0;
    let mut h = pb;
    while h <= far_px && n < spec.max_levels() {
        n += 1;
        h *= spec.scale();
        if spec.scale() <= 1.0 {
            break;
        }
    }
    n
}

/// The depth detector with what it carries from frame to frame.
///
/// Each frame starts from the mounting's plane while the depth agrees with it (the detector checks and refits
/// it), so a frame's people depend on that frame alone: a node restarted mid-stream, or one that drops frames,
/// finds what an offline run finds. Once the depth contradicts the mounting (the detector replaced it), or when
/// none is known, the plane the detector used on the previous frame is carried instead, so the ground is
/// estimated once and then only refitted.
struct DepthStage {
    detector: DepthDetector,
    confirm: ConfirmSpec,
    around: AroundSpec,
    /// The mounting's plane (`None`: estimated from the depth).
    mounting: Option<GroundPlane>,
    /// The depth contradicted the mounting's plane.
    mounting_rejected: bool,
    /// The plane the detector used last.
    ground: Option<GroundPlane>,
}

impl DepthStage {
    /// The plane to start this frame from.
    fn start(&self) -> Option<&GroundPlane> {
        match (&self.mounting, self.mounting_rejected) {
            (Some(m), false) => Some(m),
            _ => self.ground.as_ref().or(self.mounting.as_ref()),
        }
    }
}

/// What a frame's preparation gives the detectors.
struct Prepared<'a> {
    /// Depth after clean-up.
    depth: Option<Image<DepthMm>>,
    /// Colour at the detection size.
    small: Option<Cow<'a, Image<Rgb8>>>,
    lighting: Option<LightingStats>,
    /// IR mapped to 8 bits, when IR runs and the frame has depth of its size.
    ir8: Option<Image<sunlit_core::Gray8>>,
    /// Clean-up, resize and lighting (ms).
    times: (f64, f64, f64),
}

/// One depth candidate after the images had their say.
struct Confirmed {
    candidate: DepthCandidate,
    /// On the colour detection grid.
    color_box: Option<BBox>,
    scores: ImageScores,
    result: sunlit_depth::Confirmed,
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
        let registration = if spec.modality.uses_color() {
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
        let far = match spec.depth {
            Some(DepthStageSpec {
                full_image: FullImageSearch::BeyondDepth { tallest_m },
                detector,
                ..
            }) => {
                let range_m = detector.options().max_range_m;
                let limited = |d: &DetectorSpec,
                               camera: CameraModel,
                               camera_from_depth: sunlit_camera::RigidTransform|
                 -> Result<Option<FarDetector>, RunError> {
                    match far_levels(d, &model, camera.intrinsics.fy, tallest_m, range_m) {
                        0 => Ok(None),
                        n => Ok(Some(FarDetector {
                            spec: d.to_builder().max_levels(n).build()?,
                            camera,
                            camera_from_depth,
                            built: None,
                        })),
                    }
                };
                Some(FarDetectors {
                    ir: limited(
                        &spec.ir_detector,
                        calib.depth,
                        sunlit_camera::RigidTransform::identity(),
                    )?,
                    color: limited(
                        &spec.color_detector,
                        color_detect_cam,
                        calib.color_from_depth,
                    )?,
                    adaptive: spec.adaptive_lighting,
                    lighting: spec.people.lighting,
                    model: model.clone(),
                    range_m,
                    tallest_m,
                })
            }
            _ => None,
        };
        let depth_stage = match spec.depth {
            Some(d) => Some(DepthStage {
                detector: DepthDetector::new(d.detector, &calib.depth)?,
                confirm: d.confirm,
                around: d.around,
                mounting: match spec.people.ground {
                    GroundSource::Fixed(g) => Some(g),
                    GroundSource::Estimate { .. } => None,
                },
                mounting_rejected: false,
                ground: None,
            }),
            None => None,
        };
        Ok(Self {
            color_adaptive,
            far,
            depth_stage,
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

        let raw_depth = match &frame.depth_mm {
            Some(d) if d.size() == (dk.width, dk.height) => Some(d),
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

        // The depth detector (one thread) beside the rest of the frame's preparation (another): depth clean-up,
        // colour at the detection size and its lighting, IR mapped to 8 bits.
        let detect_size = self.color_detect_size();
        let stage = self.depth_stage.as_ref();
        let (spec, ir_frame) = (&self.spec, &frame.ir);
        let (detected, prepared) = rayon::join(
            || -> Option<(Result<DepthDetections, sunlit_depth::DepthError>, f64)> {
                let (s, d) = (stage?, raw_depth?);
                let t = std::time::Instant::now();
                Some((s.detector.detect(d, s.start()), ms(t)))
            },
            || -> Result<Prepared<'_>, RunError> {
                let t = std::time::Instant::now();
                let depth = match raw_depth {
                    Some(d) => {
                        let ir = ir_frame.as_ref().filter(|ir| ir.size() == d.size());
                        Some(denoise(d, ir, &spec.denoise)?.0)
                    }
                    None => None,
                };
                let t_denoise = ms(t);
                // Lighting first, measured once on the image the colour detector sees: a colour image the light
                // has ruined is not worth detecting on.
                let t = std::time::Instant::now();
                let small = color.map(|c| downscale_rgb_cow(c, detect_size));
                let t_resize = ms(t);
                let t = std::time::Instant::now();
                let lighting = match &small {
                    Some(s) => Some(LightingStats::measure(s)?),
                    None => None,
                };
                let t_lighting = ms(t);
                // IR as HOG sees it, when IR runs and can be checked by depth
                let ir8 = match (want_ir, ir_frame, &depth) {
                    (true, Some(ir), Some(d)) if ir.size() == d.size() => {
                        Some(ir_to_gray8(ir, &spec.ir_mapping))
                    }
                    _ => None,
                };
                Ok(Prepared {
                    depth,
                    small,
                    lighting,
                    ir8,
                    times: (t_denoise, t_resize, t_lighting),
                })
            },
        );
        let Prepared {
            depth,
            small,
            lighting: lighting_stats,
            ir8,
            times,
        } = prepared?;
        (tm.denoise, tm.color_resize, tm.lighting) = times;
        if want_ir {
            match (&frame.ir, &depth) {
                (Some(ir), Some(d)) if ir.size() == d.size() => {}
                (Some(_), Some(_)) => warnings.push(FrameWarning::IrDepthSize),
                (None, _) => warnings.push(FrameWarning::NoIr),
                (Some(_), None) => warnings.push(FrameWarning::IrWithoutDepth),
            }
        }
        let weights = match &lighting_stats {
            Some(stats) => {
                let l = &self.spec.people.lighting;
                l.weights(l.classify(stats))
            }
            None => ModalityWeights {
                color: 0.0,
                ir: 1.0,
            },
        };
        let color_weight = weights.color;

        let mut depth_status = None;
        let mut confirmed = Vec::new();
        if let (Some(stage), Some((out, t_detect))) = (self.depth_stage.as_mut(), detected) {
            let out = out?;
            tm.depth_detect = t_detect;
            let from_mounting = stage.mounting.is_some() && !stage.mounting_rejected;
            if out.status != DepthStatus::Ok {
                warnings.push(FrameWarning::Depth(out.status));
            }
            depth_status = Some(out.status);
            if from_mounting && out.status == DepthStatus::GroundReplaced {
                stage.mounting_rejected = true;
            }
            stage.ground = out.ground.or(stage.ground);
            let t = std::time::Instant::now();
            let color_look = small.as_deref().filter(|_| color_weight > 0.0);
            let ir_look = ir8.as_ref().filter(|_| weights.ir > 0.0);
            for c in out.candidates {
                let color_box =
                    c.project_body(&self.color_detect_cam, &self.calib.color_from_depth);
                let best = |r: Result<sunlit_hog::AroundScores, _>| {
                    r.ok().and_then(|a| a.best).map(|h| h.score)
                };
                let scores = ImageScores {
                    color: match (color_look, &color_box) {
                        (Some(img), Some(b)) => {
                            best(self.color_detector.score_around_rgb(img, b, &stage.around))
                        }
                        _ => None,
                    },
                    ir: match ir_look {
                        Some(img) => best(self.ir_detector.score_around_gray(
                            img,
                            &c.body_box,
                            &stage.around,
                        )),
                        None => None,
                    },
                };
                let result = confirm(c.confidence, &scores, weights, &stage.confirm);
                confirmed.push(Confirmed {
                    candidate: c,
                    color_box,
                    scores,
                    result,
                });
            }
            tm.depth_confirm = ms(t);
        }
        let depth_people: Vec<DepthPerson> = match self.depth_stage.as_ref().and_then(|s| s.ground)
        {
            Some(plane) => {
                let noise = self
                    .depth_stage
                    .as_ref()
                    .map(|s| s.detector.spec().options().noise)
                    .unwrap_or_default();
                confirmed
                    .iter()
                    .map(|k| DepthPerson {
                        person: k.candidate.person3d(&plane, &noise),
                        depth_box: k.candidate.body_box,
                        color_box: k.color_box,
                        confidence: k.result.confidence,
                        confirmed_by_color: k.result.by_color,
                        confirmed_by_ir: k.result.by_ir,
                    })
                    .collect()
            }
            None => Vec::new(),
        };

        let color_scale = self.color_scale();
        // Full-image HOG: on a frame the depth detector ran on, only for people beyond its range (when so set).
        let plane = self.depth_stage.as_ref().and_then(|s| s.ground);
        let far = self
            .far
            .as_mut()
            .filter(|_| depth_status.is_some_and(DepthStatus::ran));
        let (ir_far, color_far) = match far {
            Some(f) => {
                let (m, l, a, r) = (&f.model, f.lighting, f.adaptive, (f.range_m, f.tallest_m));
                (
                    Some(FarDetectors::for_frame(
                        &mut f.ir,
                        plane.as_ref(),
                        m,
                        l,
                        a,
                        r,
                    )?),
                    Some(FarDetectors::for_frame(
                        &mut f.color,
                        plane.as_ref(),
                        m,
                        l,
                        a,
                        r,
                    )?),
                )
            }
            None => (None, None),
        };
        let mut ir_dets = Vec::new();
        let ir_full = match ir_far {
            Some(f) => f.map(|(d, _)| d),
            None => Some(&self.ir_detector),
        };
        if let (Some(img), Some(det)) = (&ir8, ir_full) {
            let t = std::time::Instant::now();
            ir_dets = det.detect_gray(img)?;
            tm.ir_detect = ms(t);
        }

        let mut color_dets = Vec::new();
        let mut registered = None;
        self.registered_fresh = false;
        let (color_full, color_full_adaptive) = match color_far {
            Some(Some((d, a))) => (Some(d), a),
            Some(None) => (None, None),
            None => (Some(&self.color_detector), self.color_adaptive.as_ref()),
        };
        if let (Some(small), Some(stats), Some(d), Some(reg), Some(plain)) = (
            &small,
            &lighting_stats,
            &depth,
            self.registration.as_mut(),
            color_full,
        ) {
            if color_weight > 0.0 {
                let t = std::time::Instant::now();
                color_dets = match color_full_adaptive {
                    Some(a) => a.detect_rgb_measured(small, stats.clone())?.detections,
                    None => plain.detect_rgb(small)?,
                };
                tm.color_detect = ms(t);
                // depth on the colour grid is what judges colour detections: only when there are some
                if !color_dets.is_empty() {
                    let t = std::time::Instant::now();
                    reg.depth_to_color_into(d, None, &mut self.registered)?;
                    self.registered_fresh = true;
                    tm.color_register = ms(t);
                    registered = Some(&self.registered);
                }
            }
        }

        let t = std::time::Instant::now();
        let r = self.people.process(&PeopleFrame {
            timestamp_ns: frame.timestamp_ns,
            depth: depth.as_ref().unwrap_or(&self.no_depth),
            ir_detections: &ir_dets,
            depth_people: &depth_people,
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
            .map(|(d, o)| record(DetectionModality::Ir, d, o, 1.0))
            .chain(
                color_dets
                    .iter()
                    .zip(&r.color_outcomes)
                    .map(|(d, o)| record(DetectionModality::Color, d, o, color_scale)),
            )
            .collect();
        let first_depth = records.len();
        if !depth_people.is_empty() {
            records.extend(confirmed.iter().map(|k| depth_record(k, color_scale)));
        }
        // Which detection each updated track took: its box is the fused person's box on the track grid, and the
        // person's sources are the k-th kept detection of each modality (kept detections are located in order;
        // every depth detection is a depth person, in order).
        let kept_of = |m: DetectionModality| -> Vec<usize> {
            records
                .iter()
                .enumerate()
                .filter(|(_, d)| d.modality == m && d.kept)
                .map(|(i, _)| i)
                .collect()
        };
        let (kept_ir, kept_color) = (
            kept_of(DetectionModality::Ir),
            kept_of(DetectionModality::Color),
        );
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
                let depth_ri = p
                    .fused
                    .depth
                    .map(|i| first_depth + i)
                    .filter(|&i| i < records.len());
                for ri in p
                    .fused
                    .ir
                    .and_then(|i| kept_ir.get(i).copied())
                    .into_iter()
                    .chain(p.fused.color.and_then(|i| kept_color.get(i).copied()))
                    .chain(depth_ri)
                {
                    records[ri].track_id = Some(t.id);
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
            depth_status,
            detections: records,
            tracks: track_records,
            follow: r.follow,
            warnings,
            timings_ms: tm,
        })
    }
}

/// A depth candidate as a detection record: its body box on the depth grid; the colour box at full resolution.
fn depth_record(k: &Confirmed, color_scale: f64) -> DetectionRecord {
    let c = &k.candidate;
    let mut by = Vec::new();
    if k.result.by_ir {
        by.push("ir");
    }
    if k.result.by_color {
        by.push("color");
    }
    DetectionRecord {
        modality: DetectionModality::Depth,
        window: c.body_box.to_array(),
        person: c.body_box.to_array(),
        score: k.result.confidence,
        kept: true,
        reject_reason: None,
        torso_depth_m: Some(c.camera_m[2]),
        height_m: Some(c.top_m),
        track_id: None,
        depth: Some(DepthRecord {
            depth_confidence: c.confidence,
            confirmed_by: by,
            hog_ir: k.scores.ir,
            hog_color: k.scores.color,
            range_m: c.range_m,
            ground_m: c.ground_m,
            head_out: c.head_out,
            legs_out: c.legs_out,
            visible_box: c.visible_box.to_array(),
            color_box: k.color_box.map(|b| b.scaled(color_scale).to_array()),
        }),
    }
}

fn record(
    modality: DetectionModality,
    det: &Detection,
    out: &FilterOutcome,
    scale: f64,
) -> DetectionRecord {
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
        depth: None,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn far_levels_and_rows_follow_the_optics() {
        let calib = crate::demo::calibration(1920, 1080);
        let model = Model::builtin("opencv-default").unwrap();
        let spec = DetectorSpec::default();
        // Kinect v2 IR (fy 365): a 2.1 m person at 8.5 m is 90 px, below the 96 px person box of level 0
        assert_eq!(far_levels(&spec, &model, 365.0, 2.1, 8.5), 0);
        // 960x540 colour (fy 530): 131 px, person boxes 96 * 1.05^k up to k = 6
        assert_eq!(far_levels(&spec, &model, 530.0, 2.1, 8.5), 7);
        assert_eq!(far_levels(&spec, &model, 530.0, 2.1, 4.0), 22);
        let cam = CameraModel::new(
            calib.color.intrinsics.scaled_to(960, 540).unwrap(),
            calib.color.distortion,
        );
        let fd = FarDetector {
            spec: spec.to_builder().max_levels(7).build().unwrap(),
            camera: cam,
            camera_from_depth: calib.color_from_depth,
            built: None,
        };
        let level = GroundPlane::from_height_tilt(1.0, 0.0).unwrap();
        let (y0, y1) = far_rows(&level, &fd, 8.5, 2.1, &model).unwrap();
        // a 1.75 m person 9 m ahead, feet to head, lies inside; the top and the bottom of the image do not
        let row = |p: [f64; 3]| cam.project(calib.color_from_depth.apply(p)).unwrap()[1];
        let (head, feet) = (row([0.0, -0.75, 9.0]), row([0.0, 1.0, 9.0]));
        assert!(
            y0 as f64 <= head - 16.0 && feet + 16.0 <= y1 as f64,
            "{y0}..{y1}: {head}..{feet}"
        );
        assert!(y0 > 100 && y1 < 440 && y1 - y0 >= 128, "{y0}..{y1}");
        // looking down 30°, the horizon (and the band) moves up out of most of the image
        let down = GroundPlane::from_height_tilt(1.0, 30f64.to_radians()).unwrap();
        if let Some((a, b)) = far_rows(&down, &fd, 8.5, 2.1, &model) {
            assert!(b < y1 && a <= y0, "{a}..{b}");
        }
    }
}
