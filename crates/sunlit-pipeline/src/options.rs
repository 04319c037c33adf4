//! The options of a run, with every default Sunlit has, and their validation into a [`RunSpec`].
//!
//! [`RunOptions::default()`] is the one home of the defaults: `sunlit run`'s flags take their default values from
//! it, the ROS 2 node from [`RunOptions::live_node`], the benches and the Python binding from the same place.
//! [`RunOptions::validate`] checks every value once; what comes out ([`RunSpec`]) cannot hold a bad one.

use crate::pipeline::{ColorDetectSize, DepthStageSpec, FullImageSearch, PipelineSpec};
use crate::RunError;
use serde::Serialize;
use std::fmt;
use std::str::FromStr;
use sunlit_depth::{ConfirmSpec, DepthDetectorSpec};
use sunlit_hog::{AroundSpec, DetectorSpec, IrMapping};
use sunlit_people::{
    DepthFilterOptions, DepthFilterSpec, FollowMode, FollowOptions, FollowSpec, GroundFitSpec,
    GroundPlane, GroundSource, LightingOptions, LightingSpec, PeopleSpec, RuleName,
};
use sunlit_register::{DenoiseOptions, DenoiseSpec};

/// Declares an option enum with its command-line names: `FromStr`, `Display`, `as_str`, `ALL`, and `Serialize` as
/// the same name (so output files, `summary.json` and the Python binding's defaults spell it as the flag does).
macro_rules! named_enum {
    ($(#[$m:meta])* $name:ident { $($(#[$vm:meta])* $v:ident = $s:literal),+ $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name { $($(#[$vm])* $v),+ }

        impl Serialize for $name {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(self.as_str())
            }
        }

        impl $name {
            /// Every value, in the order the command line lists them.
            pub const ALL: &'static [$name] = &[$($name::$v),+];
            /// The value's name on the command line and in output files.
            pub fn as_str(self) -> &'static str {
                match self { $($name::$v => $s),+ }
            }
            /// The names of [`Self::ALL`].
            pub fn names() -> Vec<&'static str> {
                Self::ALL.iter().map(|v| v.as_str()).collect()
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }

        impl FromStr for $name {
            type Err = RunError;
            fn from_str(s: &str) -> Result<Self, RunError> {
                Self::ALL
                    .iter()
                    .copied()
                    .find(|v| v.as_str() == s)
                    .ok_or_else(|| RunError::Option {
                        option: stringify!($name),
                        reason: format!("`{s}` is not one of {}", Self::names().join(", ")),
                    })
            }
        }
    };
}

named_enum! {
    /// Which image detectors (full-image HOG) run. The depth detector is [`DepthMode`]'s, beside them.
    ModalityChoice {
        /// HOG on the ToF camera's infrared image only.
        Ir = "ir",
        /// HOG on the colour image only (processed at the colour rate).
        Color = "color",
        /// Both, fused into one person per physical person.
        Both = "both",
        /// No image detector: people found in depth alone (needs [`DepthMode::Auto`]).
        Depth = "depth",
    }
}

impl ModalityChoice {
    /// Whether the IR detector runs (full image; IR also confirms depth candidates whenever it runs).
    pub fn uses_ir(self) -> bool {
        matches!(self, ModalityChoice::Ir | ModalityChoice::Both)
    }
    /// Whether the colour detector runs.
    pub fn uses_color(self) -> bool {
        matches!(self, ModalityChoice::Color | ModalityChoice::Both)
    }
    /// The grid track boxes live on: the depth grid when colour does not run, else the colour grid.
    pub fn track_grid(self) -> TrackGrid {
        if self.uses_color() {
            TrackGrid::Color
        } else {
            TrackGrid::Depth
        }
    }
}

named_enum! {
    /// People detection in the ToF depth image (`sunlit_depth`), orthogonal to the image detectors of
    /// [`ModalityChoice`]: its candidates are confirmed by HOG around each one on the images that run, and fused
    /// with the image detections.
    DepthMode {
        /// On for every frame that has a depth image.
        Auto = "auto",
        /// Off: depth only checks and locates the image detections.
        Off = "off",
    }
}

named_enum! {
    /// The scales full-image HOG (IR, colour) searches while the depth detector runs.
    HogSearch {
        /// On frames the depth detector ran on, only the pyramid levels of people farther than its range (people
        /// nearer are found in depth and scored by HOG around them); the whole pyramid on the others.
        BeyondDepth = "beyond-depth",
        /// The whole pyramid on every frame (slower; finds mid-range people the depth detector misses).
        All = "all",
    }
}

named_enum! {
    /// Lighting adaptation of the colour path.
    LightingMode {
        /// The plain detector; colour and IR always weigh 1.
        Off = "off",
        /// Colour/IR weights from the measured lighting, and lighting-adaptive colour detection.
        Auto = "auto",
    }
}

named_enum! {
    /// The depth filter's rule.
    DepthRule {
        /// Sunlit's: median torso depth, height band, minimum share of valid pixels, maximum range.
        Band = "band",
        /// The paper's: mean torso depth, ±10 % of a set height.
        Paper = "paper",
        /// No size judgement: every detection with torso depth is kept (one without cannot be located).
        Off = "off",
    }
}

named_enum! {
    /// The image grid that track boxes (`tracks.txt`) are given on.
    TrackGrid {
        /// The ToF camera's depth/IR grid.
        Depth = "depth",
        /// The colour camera's full-resolution grid.
        Color = "color",
    }
}

/// Everything a run can be told, with Sunlit's defaults ([`Default`]). Validate with [`RunOptions::validate`].
///
/// ```
/// use sunlit_pipeline::{ModalityChoice, RunOptions};
/// let spec = RunOptions { modality: ModalityChoice::Ir, ..RunOptions::default() }.validate().unwrap();
/// assert_eq!(spec.tolerance_ns, 30_000_000);
/// assert!(RunOptions { tolerance_ms: -1.0, ..RunOptions::default() }.validate().is_err());
/// ```
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunOptions {
    /// Which image detectors run.
    pub modality: ModalityChoice,
    /// People detection in depth (on whenever a frame has depth, by default).
    pub depth_detect: DepthMode,
    /// The scales full-image HOG searches while depth detection runs.
    pub hog_search: HogSearch,
    /// Detector model: a built-in name (`opencv-default`, `opencv-daimler`) or a model file.
    pub model: String,
    /// Size colour is detected at; `None`: half the colour resolution from 1920 pixels wide, else full.
    pub color_detect_size: Option<(usize, usize)>,
    /// Other streams are paired to each ToF frame within this many milliseconds.
    pub tolerance_ms: f64,
    /// Height of the ToF camera above the ground (m).
    pub camera_height_m: f64,
    /// Downward tilt of the ToF camera (degrees).
    pub camera_tilt_deg: f64,
    /// Fit the ground plane to the depth (every 30 frames) instead of the height and tilt above.
    pub estimate_ground: bool,
    /// The depth filter's rule.
    pub depth_rule: DepthRule,
    /// Smallest plausible person (m), band rule.
    pub min_height_m: f64,
    /// Tallest plausible person (m), band rule.
    pub max_height_m: f64,
    /// SVM hit threshold of the detectors.
    pub hit_threshold: f64,
    /// Lighting adaptation of the colour path.
    pub lighting: LightingMode,
    /// Follow this track id instead of the nearest person.
    pub follow_id: Option<u64>,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            modality: ModalityChoice::Both,
            depth_detect: DepthMode::Auto,
            hog_search: HogSearch::BeyondDepth,
            model: "opencv-default".into(),
            color_detect_size: None,
            tolerance_ms: 30.0,
            camera_height_m: 1.0,
            camera_tilt_deg: 0.0,
            estimate_ground: false,
            depth_rule: DepthRule::Band,
            min_height_m: 1.0,
            max_height_m: 2.1,
            hit_threshold: 0.0,
            lighting: LightingMode::Auto,
            follow_id: None,
        }
    }
}

/// The paper's rule: a person of 1.75 m, ±10 %.
const PAPER_HEIGHT_M: f64 = 1.75;
const PAPER_TOLERANCE: f64 = 0.10;
/// How often an estimated ground plane is fitted again (frames).
const GROUND_REFIT_FRAMES: usize = 30;

impl RunOptions {
    /// The defaults of the ROS 2 node (`sunlit node run`): IR only, the lowest latency per frame.
    pub fn live_node() -> Self {
        Self {
            modality: ModalityChoice::Ir,
            ..Self::default()
        }
    }

    /// Checks every option once.
    pub fn validate(&self) -> Result<RunSpec, RunError> {
        let bad = |option: &'static str, reason: String| RunError::Option { option, reason };
        let tolerance_ns = tolerance_ns(self.tolerance_ms)?;
        if let Some((w, h)) = self.color_detect_size {
            if w < 64 || h < 128 || w > 16_384 || h > 16_384 {
                return Err(bad(
                    "color_detect_size",
                    format!("{w}x{h} must be from 64x128 (one detector window) to 16384x16384"),
                ));
            }
        }
        if self.model.trim().is_empty() {
            return Err(bad("model", "empty model name".into()));
        }
        if self.modality == ModalityChoice::Depth && self.depth_detect == DepthMode::Off {
            return Err(bad(
                "depth_detect",
                "modality `depth` runs the depth detector alone: it cannot be off".into(),
            ));
        }
        let detector = DetectorSpec::builder()
            .hit_threshold(self.hit_threshold)
            .build()?;
        let filter = match self.depth_rule {
            DepthRule::Band => DepthFilterSpec::new(&DepthFilterOptions {
                rule: RuleName::Band,
                min_height_m: self.min_height_m,
                max_height_m: self.max_height_m,
                ..Default::default()
            })?,
            DepthRule::Paper => DepthFilterSpec::paper(PAPER_HEIGHT_M, PAPER_TOLERANCE)?,
            DepthRule::Off => DepthFilterSpec::off(),
        };
        let follow = FollowSpec::new(FollowOptions {
            mode: match self.follow_id {
                Some(id) => FollowMode::Track(id),
                None => FollowMode::Nearest,
            },
            ..Default::default()
        })?;
        let plane =
            GroundPlane::from_height_tilt(self.camera_height_m, self.camera_tilt_deg.to_radians())?;
        let ground = if self.estimate_ground {
            GroundSource::Estimate {
                spec: GroundFitSpec::default(),
                every_frames: GROUND_REFIT_FRAMES,
            }
        } else {
            GroundSource::Fixed(plane)
        };
        let adaptive = self.lighting == LightingMode::Auto;
        let mut people = PeopleSpec {
            filter,
            follow,
            box_grid: match self.modality.track_grid() {
                TrackGrid::Depth => sunlit_core::Modality::Ir,
                TrackGrid::Color => sunlit_core::Modality::Color,
            },
            ..PeopleSpec::with_ground(ground)
        };
        if !adaptive {
            // without adaptation the light does not weigh the modalities: colour counts fully in every condition
            people.lighting = LightingSpec::new(LightingOptions {
                color_weight_dark: 1.0,
                color_weight_glare: 1.0,
                color_weight_overexposed: 1.0,
                ..Default::default()
            })?;
        }
        Ok(RunSpec {
            pipeline: PipelineSpec {
                modality: self.modality,
                color_detect_size: match self.color_detect_size {
                    Some(s) => ColorDetectSize::Fixed(s),
                    None => ColorDetectSize::Auto,
                },
                ir_mapping: IrMapping::default(),
                ir_detector: detector.clone(),
                color_detector: detector,
                denoise: DenoiseSpec::new(DenoiseOptions::default())?,
                people,
                adaptive_lighting: adaptive,
                depth: match self.depth_detect {
                    DepthMode::Auto => Some(DepthStageSpec {
                        detector: DepthDetectorSpec::default(),
                        // a HOG score that would be a detection confirms
                        confirm: ConfirmSpec::new(self.hit_threshold)?,
                        around: AroundSpec::default(),
                        full_image: match self.hog_search {
                            // the tallest person the depth filter accepts sets the largest far scale
                            HogSearch::BeyondDepth => FullImageSearch::BeyondDepth {
                                tallest_m: self.max_height_m,
                            },
                            HogSearch::All => FullImageSearch::All,
                        },
                    }),
                    DepthMode::Off => None,
                },
            },
            tolerance_ns,
            model: self.model.clone(),
        })
    }
}

/// A pairing tolerance in milliseconds, checked (finite, 0 to 1e6 ms), in nanoseconds.
pub fn tolerance_ns(tolerance_ms: f64) -> Result<u64, RunError> {
    if !(tolerance_ms.is_finite() && (0.0..=1e6).contains(&tolerance_ms)) {
        return Err(RunError::Option {
            option: "tolerance_ms",
            reason: format!("{tolerance_ms} is not a number of milliseconds in [0, 1e6]"),
        });
    }
    Ok((tolerance_ms * 1e6).round() as u64)
}

/// Validated [`RunOptions`]: the pipeline's spec and what the run loop needs besides.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// The per-frame pipeline (detectors, depth filter, people stage).
    pub pipeline: PipelineSpec,
    /// Pairing tolerance of other streams to the ToF frames (ns).
    pub tolerance_ns: u64,
    /// The detector model's built-in name or file (loaded when the run starts).
    pub model: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_are_refused() {
        for m in ModalityChoice::ALL {
            assert_eq!(m.as_str().parse::<ModalityChoice>().unwrap(), *m);
        }
        for r in DepthRule::ALL {
            assert_eq!(r.to_string().parse::<DepthRule>().unwrap(), *r);
        }
        for d in DepthMode::ALL {
            assert_eq!(d.as_str().parse::<DepthMode>().unwrap(), *d);
        }
        for h in HogSearch::ALL {
            assert_eq!(h.as_str().parse::<HogSearch>().unwrap(), *h);
        }
        let e = "rgb".parse::<ModalityChoice>().unwrap_err().to_string();
        assert!(e.contains("ir, color, both, depth"), "{e}");
        assert_eq!(
            serde_json::to_string(&TrackGrid::Depth).unwrap(),
            "\"depth\""
        );
    }

    #[test]
    fn defaults_validate_and_bad_values_name_their_option() {
        let s = RunOptions::default().validate().unwrap();
        assert_eq!(s.model, "opencv-default");
        assert!(s.pipeline.adaptive_lighting);
        assert!(
            s.pipeline.depth.is_some(),
            "depth detection is on by default"
        );
        let off = RunOptions {
            depth_detect: DepthMode::Off,
            ..Default::default()
        };
        assert!(off.validate().unwrap().pipeline.depth.is_none());
        let e = RunOptions {
            modality: ModalityChoice::Depth,
            ..off
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("depth_detect"), "{e}");
        // the detections' threshold is the confirmation's
        let t = RunOptions {
            hit_threshold: 0.4,
            ..Default::default()
        };
        let d = t.validate().unwrap().pipeline.depth.unwrap();
        assert_eq!(d.confirm.hog_threshold(), 0.4);
        for (o, name) in [
            (
                RunOptions {
                    tolerance_ms: f64::NAN,
                    ..Default::default()
                },
                "tolerance_ms",
            ),
            (
                RunOptions {
                    color_detect_size: Some((32, 32)),
                    ..Default::default()
                },
                "color_detect_size",
            ),
        ] {
            let e = o.validate().unwrap_err().to_string();
            assert!(e.contains(name), "{e}");
        }
        assert!(RunOptions {
            min_height_m: 2.5,
            ..Default::default()
        }
        .validate()
        .is_err());
        assert!(RunOptions {
            hit_threshold: f64::INFINITY,
            ..Default::default()
        }
        .validate()
        .is_err());
    }

    #[test]
    fn the_node_differs_from_a_run_only_in_its_modality() {
        let n = RunOptions::live_node();
        assert_eq!(n.modality, ModalityChoice::Ir);
        assert_eq!(
            RunOptions {
                modality: ModalityChoice::Both,
                ..n
            },
            RunOptions::default()
        );
    }
}
