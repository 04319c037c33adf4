//! The whole people stage for one frame, in the order the pieces are meant to be used: depth filter on each
//! modality's grid → 3D → lighting weights → fusion (IR + colour, then the people found in depth) → ground
//! positions, boxes and torso histograms → tracker → follow target. `sunlit run` can call [`People::process`] per
//! frame instead of wiring the pieces itself.

use crate::error::{check_image, spec};
use crate::{
    color_box_from_depth, depth_box_from_color, estimate_ground, fuse, fuse_depth, locate,
    ColorHistogram, DepthFilter, DepthFilterSpec, DepthNoise, DepthPerson, FilterOutcome,
    FollowSpec, FollowState, FollowTarget, FusedPerson, FusionSpec, GroundFitSpec, GroundPlane,
    LightingCondition, LightingSpec, LightingStats, Located, ModalityWeights, Observation,
    PeopleError, Track, Tracker, TrackerSpec,
};
use serde::Serialize;
use sunlit_camera::{CameraModel, RgbdCalibration};
use sunlit_core::{BBox, DepthMm, Detection, Image, Modality, Rgb8};

/// Where the ground plane comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GroundSource {
    /// Known mounting (e.g. [`GroundPlane::from_height_tilt`]), in the ToF camera's frame.
    Fixed(GroundPlane),
    /// Fitted to the depth on the first frame and again every `every_frames` frames (the last good fit is kept
    /// when a fit fails).
    Estimate {
        /// How the plane is fitted.
        spec: GroundFitSpec,
        /// Frames between fits (≥ 1).
        every_frames: usize,
    },
}

/// Everything the people stage needs, each part already validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeopleSpec {
    /// The depth filter's rule, applied to IR and colour detections alike.
    pub filter: DepthFilterSpec,
    /// ToF noise model (sets the measurement covariances).
    pub noise: DepthNoise,
    /// Where the ground plane comes from.
    pub ground: GroundSource,
    /// Lighting thresholds and colour weights.
    pub lighting: LightingSpec,
    /// Colour + IR fusion distance.
    pub fusion: FusionSpec,
    /// The tracker's filter and gates.
    pub tracker: TrackerSpec,
    /// The follow target's rules.
    pub follow: FollowSpec,
    /// The grid of the boxes tracks carry (MOT output): the IR/depth grid or the colour detection grid.
    pub box_grid: Modality,
}

impl PeopleSpec {
    /// Sunlit's defaults with the given ground source.
    pub fn with_ground(ground: GroundSource) -> Self {
        Self {
            filter: DepthFilterSpec::default(),
            noise: DepthNoise::default(),
            ground,
            lighting: LightingSpec::default(),
            fusion: FusionSpec::default(),
            tracker: TrackerSpec::default(),
            follow: FollowSpec::default(),
            box_grid: Modality::Ir,
        }
    }
}

/// The colour side of a frame.
#[derive(Debug, Clone, Copy)]
pub struct ColorInput<'a> {
    /// The colour image (any resolution of the calibrated colour camera, e.g. 1920x1080).
    pub image: &'a Image<Rgb8>,
    /// The colour image's lighting, when the caller measured it already (else it is measured on `image`).
    pub lighting: Option<&'a LightingStats>,
    /// Colour detections on the grid of `camera` (e.g. 960x540), with depth registered onto that grid.
    /// Empty when colour detection did not run this frame.
    pub detections: &'a [Detection],
    /// Depth registered onto the colour detection grid (millimetres, depth shift applied); `None` when colour
    /// detection did not run.
    pub registered_depth: Option<&'a Image<DepthMm>>,
    /// The colour camera at the detection grid's resolution (`calib.color` scaled).
    pub camera: &'a CameraModel,
}

/// One frame for [`People::process`].
#[derive(Debug, Clone, Copy)]
pub struct PeopleFrame<'a> {
    /// Capture time, nanoseconds; must not go backwards from frame to frame.
    pub timestamp_ns: u64,
    /// ToF depth (millimetres, depth shift applied) on the calibration's depth grid.
    pub depth: &'a Image<DepthMm>,
    /// IR detections (on the depth grid); empty when IR detection did not run.
    pub ir_detections: &'a [Detection],
    /// The colour side of the frame; `None` without a colour image.
    pub color: Option<ColorInput<'a>>,
    /// People a depth detector found and located (fused with the image detections); empty when none ran.
    pub depth_people: &'a [DepthPerson],
}

/// A fused person with everything the outputs need.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PersonOut {
    /// The fused person (sources, torso point, confidence).
    pub fused: FusedPerson,
    /// Box on the IR/depth grid (detected by IR, else the depth person's body box, else mapped from colour).
    pub ir_box: Option<BBox>,
    /// Box on the colour detection grid (detected by colour, else the depth person's body box, else mapped from IR).
    pub color_box: Option<BBox>,
    /// Ground position `[x, z]` when a ground plane is known.
    pub ground_m: Option<[f64; 2]>,
}

/// What one frame produced.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PeopleResult {
    /// The frame's capture time, nanoseconds.
    pub timestamp_ns: u64,
    /// Per IR detection, in input order.
    pub ir_outcomes: Vec<FilterOutcome>,
    /// Per colour detection, in input order.
    pub color_outcomes: Vec<FilterOutcome>,
    /// The colour image's lighting; `None` without a colour image (or one that cannot be measured).
    pub lighting: Option<LightingStats>,
    /// The lighting condition it was classified as.
    pub condition: Option<LightingCondition>,
    /// The weights fusion gave colour and IR (colour 0 without a measured colour image).
    pub weights: ModalityWeights,
    /// The fused people of this frame.
    pub people: Vec<PersonOut>,
    /// The ground plane used this frame.
    pub ground: Option<GroundPlane>,
    /// Confirmed tracks (coasting ones have `updated == false`).
    pub tracks: Vec<Track>,
    /// The follow target after this frame.
    pub follow: FollowState,
}

/// The people stage: state carried from frame to frame (ground fit, tracker, follow target).
#[derive(Debug, Clone)]
pub struct People {
    spec: PeopleSpec,
    calib: RgbdCalibration,
    filter: DepthFilter,
    tracker: Tracker,
    follow: FollowTarget,
    ground: Option<GroundPlane>,
    frames: usize,
    /// The colour detection grid's camera, for colour-grid boxes in frames without a colour image.
    color_camera: Option<CameraModel>,
}

impl People {
    /// A people stage for the rig `calib`; fails with [`PeopleError::InvalidSpec`] when the ground is estimated
    /// every 0 frames.
    pub fn new(spec: PeopleSpec, calib: RgbdCalibration) -> Result<Self, PeopleError> {
        if let GroundSource::Estimate {
            every_frames: 0, ..
        } = spec.ground
        {
            return Err(spec_err());
        }
        let ground = match spec.ground {
            GroundSource::Fixed(g) => Some(g),
            GroundSource::Estimate { .. } => None,
        };
        Ok(Self {
            filter: DepthFilter::new(spec.filter),
            tracker: Tracker::new(spec.tracker),
            follow: FollowTarget::new(spec.follow),
            spec,
            calib,
            ground,
            frames: 0,
            color_camera: None,
        })
    }

    /// The camera of the colour detection grid. With it, people seen only by IR get a colour-grid box (and
    /// tracks on the colour grid keep updating) in frames that have no colour image, as when colour runs at half
    /// the ToF rate.
    pub fn with_color_camera(mut self, camera: CameraModel) -> Self {
        self.color_camera = Some(camera);
        self
    }

    /// Runs one frame. Errors for images that do not match the calibration or a timestamp before the previous
    /// frame's; the state is unchanged then.
    pub fn process(&mut self, f: &PeopleFrame) -> Result<PeopleResult, PeopleError> {
        let c = self.calib;
        check_image("depth", f.depth, c.depth.width(), c.depth.height())?;
        if let Some(col) = &f.color {
            if let Some(rd) = col.registered_depth {
                check_image(
                    "registered depth",
                    rd,
                    col.camera.width(),
                    col.camera.height(),
                )?;
            }
        }
        // Ground.
        let mut ground = self.ground;
        if let GroundSource::Estimate {
            spec: gs,
            every_frames,
        } = self.spec.ground
        {
            if ground.is_none() || self.frames.is_multiple_of(every_frames) {
                if let Ok(fit) = estimate_ground(f.depth, &c.depth, &self.spec.noise, &gs) {
                    ground = Some(fit.plane);
                }
            }
        }
        // IR.
        let mut ir_outcomes = Vec::with_capacity(f.ir_detections.len());
        let mut ir_located = Vec::new();
        for d in f.ir_detections {
            let out = self
                .filter
                .apply(d, f.depth, &c.depth.intrinsics)
                .unwrap_or_else(|_| unusable(d));
            if out.kept {
                if let Some(p) = locate(&out, &c.depth, None, &self.spec.noise) {
                    ir_located.push(Located {
                        detection: *d,
                        person: p,
                    });
                }
            }
            ir_outcomes.push(out);
        }
        // Colour: lighting, then detections on their grid.
        let (mut lighting, mut condition) = (None, None);
        let mut weights = ModalityWeights {
            color: 0.0,
            ir: 1.0,
        };
        let mut color_outcomes = Vec::new();
        let mut color_located = Vec::new();
        if let Some(col) = &f.color {
            let measured = match col.lighting {
                Some(s) => Ok(s.clone()),
                None => LightingStats::measure(col.image),
            };
            if let Ok(s) = measured {
                let cond = self.spec.lighting.classify(&s);
                weights = self.spec.lighting.weights(cond);
                lighting = Some(s);
                condition = Some(cond);
            }
            if let Some(rd) = col.registered_depth {
                for d in col.detections {
                    let out = self
                        .filter
                        .apply(d, rd, &col.camera.intrinsics)
                        .unwrap_or_else(|_| unusable(d));
                    if out.kept {
                        if let Some(p) = locate(&out, col.camera, None, &self.spec.noise) {
                            color_located.push(Located {
                                detection: *d,
                                person: p,
                            });
                        }
                    }
                    color_outcomes.push(out);
                }
            }
        }
        let image_people = fuse(
            &ir_located,
            &color_located,
            &c.color_from_depth,
            weights,
            &self.spec.fusion,
        );
        let fused = if f.depth_people.is_empty() {
            image_people
        } else {
            fuse_depth(
                &image_people,
                &ir_located,
                &color_located,
                f.depth_people,
                ground.as_ref(),
                weights,
                &self.spec.fusion,
            )
        };
        // Per person: boxes on both grids, ground position, appearance.
        let depth_from_color = c.color_from_depth.inverse();
        let mut people = Vec::with_capacity(fused.len());
        let mut obs = Vec::with_capacity(fused.len());
        for fp in fused {
            let z_depth = fp.depth_frame_m[2];
            let z_color = c.color_from_depth.apply(fp.depth_frame_m)[2];
            let ir = fp.ir.and_then(|i| ir_located.get(i));
            let co = fp.color.and_then(|i| color_located.get(i));
            let dp = fp.depth.and_then(|i| f.depth_people.get(i));
            let color_cam = f
                .color
                .as_ref()
                .map(|col| col.camera)
                .or(self.color_camera.as_ref());
            let ir_box = match (ir, dp, co, color_cam) {
                (Some(l), _, _, _) => Some(l.detection.person),
                (None, Some(d), _, _) => Some(d.depth_box),
                (None, None, Some(l), Some(cam)) => {
                    depth_box_from_color(&l.detection.person, z_color, &c, cam)
                }
                _ => None,
            };
            let color_box = match (co, dp.and_then(|d| d.color_box), ir, color_cam) {
                (Some(l), _, _, _) => Some(l.detection.person),
                (None, Some(b), _, _) => Some(b),
                (None, None, Some(l), Some(cam)) => {
                    color_box_from_depth(&l.detection.person, z_depth, &c, cam)
                }
                _ => None,
            };
            // Clothes are told apart only in light: a dark frame's histogram is all black (and would fail the
            // tracker's appearance gate against every track), one the weights switch off is useless.
            let appearance = match (f.color.as_ref(), color_box) {
                (Some(col), Some(b))
                    if weights.color > 0.0 && condition != Some(LightingCondition::Dark) =>
                {
                    // The image may be larger than the detection grid (1920x1080 vs 960x540).
                    let s = col.image.width() as f64 / col.camera.width() as f64;
                    ColorHistogram::from_torso(col.image, &b.scaled(s))
                }
                _ => None,
            };
            // Covariance in the depth frame: the depth person's (a cluster of many points), else the IR one, else
            // the colour one rotated over.
            let cov = match (dp, ir, co) {
                (Some(d), _, _) => Some(d.person.camera_cov),
                (None, Some(l), _) => Some(l.person.camera_cov),
                (None, None, Some(l)) => Some(rotate_cov(
                    depth_from_color.rotation(),
                    &l.person.camera_cov,
                )),
                _ => None,
            };
            let ground_m = ground.map(|g| g.to_ground(fp.depth_frame_m));
            let bbox = match self.spec.box_grid {
                Modality::Ir => ir_box,
                Modality::Color => color_box,
            };
            if let (Some(g), Some(gm), Some(b)) = (ground, ground_m, bbox) {
                // An SVM score; a person seen by depth alone gets the score whose logistic is its confidence.
                let score = ir
                    .map(|l| l.detection.score)
                    .or(co.map(|l| l.detection.score))
                    .or(dp.map(|d| logit(d.confidence)))
                    .unwrap_or(0.0);
                obs.push(Observation {
                    ground_m: gm,
                    ground_cov: cov.map(|cv| g.project_cov(&cv)),
                    bbox: b,
                    score,
                    camera_m: Some(fp.depth_frame_m),
                    appearance,
                });
            }
            people.push(PersonOut {
                fused: fp,
                ir_box,
                color_box,
                ground_m,
            });
        }
        let tracks = self.tracker.update(f.timestamp_ns, &obs)?.to_vec();
        let follow = self.follow.update(f.timestamp_ns, &tracks);
        self.ground = ground;
        self.frames += 1;
        Ok(PeopleResult {
            timestamp_ns: f.timestamp_ns,
            ir_outcomes,
            color_outcomes,
            lighting,
            condition,
            weights,
            people,
            ground,
            tracks,
            follow,
        })
    }
}

/// The outcome for a detection whose box is not a finite box (sizes were checked up front): rejected, no depth.
fn unusable(d: &Detection) -> FilterOutcome {
    FilterOutcome {
        kept: false,
        reason: Some(crate::RejectReason::NoDepth),
        torso_depth_m: None,
        height_m: None,
        valid_share: 0.0,
        torso_patch: BBox::default(),
        torso_pixel: [0.0, 0.0],
        person: d.person,
    }
}

/// The score whose logistic is `p` (bounded to ±10).
fn logit(p: f64) -> f64 {
    let p = p.clamp(1e-5, 1.0 - 1e-5);
    (p / (1.0 - p)).ln().clamp(-10.0, 10.0)
}

fn spec_err() -> PeopleError {
    spec("ground every_frames", "must be at least 1")
}

/// `R C Rᵀ`.
fn rotate_cov(r: &[[f64; 3]; 3], c: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut rc = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            rc[i][j] = (0..3).map(|k| r[i][k] * c[k][j]).sum();
        }
    }
    let mut out = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = (0..3).map(|k| rc[i][k] * r[j][k]).sum();
        }
    }
    out
}
