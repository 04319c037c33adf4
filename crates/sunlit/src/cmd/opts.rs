//! Flags shared by several commands. Their defaults come from `sunlit_pipeline::RunOptions::default()`, the one
//! home of Sunlit's defaults; parsers for the library's option enums.

use clap::builder::{PossibleValuesParser, TypedValueParser};
use std::str::FromStr;
use sunlit_pipeline::{DepthMode, DepthRule, HogSearch, LightingMode, ModalityChoice, RunOptions};

fn defaults() -> RunOptions {
    RunOptions::default()
}

/// A parser for one of the library's named option enums: its names are the possible values `--help` lists.
pub fn named<T>(names: Vec<&'static str>) -> impl TypedValueParser<Value = T>
where
    T: FromStr + Clone + Send + Sync + 'static,
    T::Err: std::error::Error + Send + Sync + 'static,
{
    PossibleValuesParser::new(names).try_map(|s| s.parse::<T>())
}

/// `WIDTHxHEIGHT`.
pub fn parse_size(s: &str) -> Result<(usize, usize), String> {
    let (w, h) = s
        .split_once('x')
        .ok_or_else(|| format!("size `{s}` is not WIDTHxHEIGHT"))?;
    let num = |v: &str, what: &str| {
        v.trim()
            .parse::<usize>()
            .map_err(|e| format!("{what} in `{s}`: {e}"))
    };
    let (w, h) = (num(w, "width")?, num(h, "height")?);
    if w < 64 || h < 64 {
        return Err(format!("size `{s}` is too small (at least 64x64)"));
    }
    Ok((w, h))
}

/// Bag topics (default: iai_kinect2's names, see `sunlit_io::bag`).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct TopicArgs {
    /// Depth image topic of a bag (sensor_msgs/Image or CompressedImage).
    #[arg(long)]
    pub depth_topic: Option<String>,
    /// IR image topic of a bag.
    #[arg(long)]
    pub ir_topic: Option<String>,
    /// Colour image topic of a bag.
    #[arg(long)]
    pub color_topic: Option<String>,
}

impl TopicArgs {
    /// The topics as the bag reader takes them.
    pub fn bag_topics(&self) -> sunlit_io::bag::BagTopics {
        sunlit_io::bag::BagTopics {
            depth: self.depth_topic.clone(),
            ir: self.ir_topic.clone(),
            color: self.color_topic.clone(),
        }
    }
}

/// `--tolerance-ms`: how streams are paired to the ToF frames.
#[derive(clap::Args, Debug, Clone)]
pub struct ToleranceArg {
    /// Streams are paired to the ToF frames within this many milliseconds.
    #[arg(long, default_value_t = defaults().tolerance_ms)]
    pub tolerance_ms: f64,
}

/// The pipeline's options (all but `--modality`, whose default differs between `run` and `node run`).
#[derive(clap::Args, Debug, Clone)]
pub struct PipelineArgs {
    /// People found in depth, beside the image detectors of --modality: auto (every frame with depth; each
    /// candidate confirmed by HOG around it on the images that run, fused with their detections) or off.
    #[arg(long, default_value_t = defaults().depth_detect, value_parser = named::<DepthMode>(DepthMode::names()))]
    pub depth_detect: DepthMode,
    /// Scales of full-image HOG (IR, colour) on frames the depth detector ran on: beyond-depth (only people
    /// farther than its range; nearer people are found in depth and scored by HOG around them) or all (the whole
    /// pyramid: slower, finds mid-range people depth misses).
    #[arg(long, default_value_t = defaults().hog_search, value_parser = named::<HogSearch>(HogSearch::names()))]
    pub hog_search: HogSearch,
    /// Detector model: a built-in name or a file.
    #[arg(long, default_value_t = defaults().model)]
    pub model: String,
    /// Colour detection size, WIDTHxHEIGHT (default: half the colour resolution when it is 1920x1080 or larger).
    #[arg(long, value_parser = parse_size)]
    pub color_detect_size: Option<(usize, usize)>,
    #[command(flatten)]
    pub tolerance: ToleranceArg,
    /// Height of the ToF camera above the ground (m).
    #[arg(long, default_value_t = defaults().camera_height_m)]
    pub camera_height: f64,
    /// Downward tilt of the ToF camera (degrees).
    #[arg(long, default_value_t = defaults().camera_tilt_deg)]
    pub camera_tilt_deg: f64,
    /// Fit the ground plane to the depth (every 30 frames) instead of using --camera-height / --camera-tilt-deg.
    #[arg(long)]
    pub estimate_ground: bool,
    /// Depth filter rule: band (Sunlit's: median torso depth, height band, valid share, range), paper (mean torso
    /// depth, ±10% of 1.75 m), off (no size judgement).
    #[arg(long, default_value_t = defaults().depth_rule, value_parser = named::<DepthRule>(DepthRule::names()))]
    pub depth_rule: DepthRule,
    /// Smallest plausible person (m), band rule.
    #[arg(long, default_value_t = defaults().min_height_m)]
    pub min_height: f64,
    /// Tallest plausible person (m), band rule.
    #[arg(long, default_value_t = defaults().max_height_m)]
    pub max_height: f64,
    /// SVM hit threshold of the detectors.
    #[arg(long, default_value_t = defaults().hit_threshold)]
    pub hit_threshold: f64,
    /// Lighting adaptation: colour/IR weights from the measured lighting, and lighting-adaptive colour detection
    /// (see `sunlit detect --lighting`).
    #[arg(long, default_value_t = defaults().lighting, value_parser = named::<LightingMode>(LightingMode::names()))]
    pub lighting: LightingMode,
    /// Follow this track id instead of the nearest person.
    #[arg(long)]
    pub follow_id: Option<u64>,
}

impl PipelineArgs {
    /// The run options these flags and `modality` say.
    pub fn options(&self, modality: ModalityChoice) -> RunOptions {
        RunOptions {
            modality,
            depth_detect: self.depth_detect,
            hog_search: self.hog_search,
            model: self.model.clone(),
            color_detect_size: self.color_detect_size,
            tolerance_ms: self.tolerance.tolerance_ms,
            camera_height_m: self.camera_height,
            camera_tilt_deg: self.camera_tilt_deg,
            estimate_ground: self.estimate_ground,
            depth_rule: self.depth_rule,
            min_height_m: self.min_height,
            max_height_m: self.max_height,
            hit_threshold: self.hit_threshold,
            lighting: self.lighting,
            follow_id: self.follow_id,
        }
    }
}

/// `--modality` of `sunlit run` (default both): the image detectors (`depth`: none, the depth detector alone).
pub fn modality_parser() -> impl TypedValueParser<Value = ModalityChoice> {
    named::<ModalityChoice>(ModalityChoice::names())
}
