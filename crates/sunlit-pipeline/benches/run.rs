//! Throughput of the per-frame pipeline of `sunlit run` on Kinect v2 frames (depth and IR 512x424, colour 1920x1080
//! detected at 960x540, colour on every frame), rendered from the demo scene across its segments: the whole
//! pipeline with depth + IR + colour (full-image HOG beyond the depth range, and the whole pyramid), today's image
//! path (IR + colour, no depth detection), depth alone, and IR alone with and without depth, in one run. PNG decoding runs on a second thread in `sunlit run` and is not
//! measured here.
//!
//! Before the timings, the mean stage times (`FrameResult::timings_ms`) of each configuration over the same frames
//! are printed to stderr.
//!
//! cargo bench -p sunlit-pipeline --bench run

use divan::Bencher;
use std::fmt;
use sunlit_core::Frame;
use sunlit_hog::Model;
use sunlit_pipeline::{
    demo, DepthMode, HogSearch, ModalityChoice, Pipeline, RunOptions, StageTimes,
};

/// What a configuration runs.
#[derive(Debug, Clone, Copy)]
enum Config {
    /// Sunlit's default: depth detection, HOG on IR and colour (full-image HOG beyond the depth range), fused.
    DepthIrColor,
    /// The same with the whole HOG pyramid on every frame (`--hog-search all`).
    DepthIrColorHogAll,
    /// Today's image path: HOG on IR and colour, depth only filters.
    IrColor,
    /// The depth detector alone (no image detector).
    Depth,
    /// HOG on IR with depth detection (the ROS 2 node's default).
    DepthIr,
    /// HOG on IR alone.
    Ir,
}

const CONFIGS: [Config; 6] = [
    Config::DepthIrColor,
    Config::DepthIrColorHogAll,
    Config::IrColor,
    Config::Depth,
    Config::DepthIr,
    Config::Ir,
];

impl fmt::Display for Config {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Config::DepthIrColor => "depth+ir+color",
            Config::DepthIrColorHogAll => "d+ir+col hog-all",
            Config::IrColor => "ir+color",
            Config::Depth => "depth",
            Config::DepthIr => "depth+ir",
            Config::Ir => "ir",
        })
    }
}

impl Config {
    fn options(self) -> (ModalityChoice, DepthMode, HogSearch) {
        let (b, a) = (HogSearch::BeyondDepth, HogSearch::All);
        match self {
            Config::DepthIrColor => (ModalityChoice::Both, DepthMode::Auto, b),
            Config::DepthIrColorHogAll => (ModalityChoice::Both, DepthMode::Auto, a),
            Config::IrColor => (ModalityChoice::Both, DepthMode::Off, a),
            Config::Depth => (ModalityChoice::Depth, DepthMode::Auto, b),
            Config::DepthIr => (ModalityChoice::Ir, DepthMode::Auto, b),
            Config::Ir => (ModalityChoice::Ir, DepthMode::Off, a),
        }
    }
}

/// Eight frames spread over the demo's 13 s (aisle, approach, close following, dark), colour on every one.
fn frames() -> &'static [Frame] {
    static FRAMES: std::sync::OnceLock<Vec<Frame>> = std::sync::OnceLock::new();
    FRAMES.get_or_init(|| {
        let calib = demo::calibration(1920, 1080);
        (0..8)
            .map(|i| {
                demo::render_frame(&calib, i, i as f64 * 1.6, true)
                    .expect("render")
                    .frame
            })
            .collect()
    })
}

fn pipeline(config: Config) -> Pipeline {
    let (modality, depth_detect, hog_search) = config.options();
    let spec = RunOptions {
        modality,
        depth_detect,
        hog_search,
        camera_height_m: demo::CAMERA_HEIGHT_M,
        ..RunOptions::default()
    }
    .validate()
    .expect("options");
    Pipeline::new(
        demo::calibration(1920, 1080),
        Model::builtin(&spec.model).expect("model"),
        spec.pipeline,
    )
    .expect("pipeline")
}

/// Runs frame `i` of `frames` (they repeat, as a recording at 20 Hz would go on; renumbered in place, so no
/// image is copied in the timed loop).
fn step(p: &mut Pipeline, frames: &mut [Frame], i: usize) -> StageTimes {
    let n = frames.len();
    let f = &mut frames[i % n];
    f.index = i;
    f.timestamp_ns = i as u64 * 50_000_000;
    p.process(f).expect("process").timings_ms
}

fn print_stage_times() {
    eprintln!("mean stage times (ms/frame) over 48 frames after 8 of warm-up, Kinect v2 sizes, colour on every frame:");
    eprintln!(
        "{:<16} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}",
        "config",
        "denoise",
        "d-det",
        "d-conf",
        "light",
        "ir-det",
        "c-resz",
        "c-reg",
        "c-det",
        "people",
        "sum"
    );
    for c in CONFIGS {
        let mut p = pipeline(c);
        let mut frames = frames().to_vec();
        let mut sum = StageTimes::default();
        for i in 0..56 {
            let t = step(&mut p, &mut frames, i);
            if i >= 8 {
                sum.add(&t);
            }
        }
        let m = sum.mean(48);
        eprintln!(
            "{:<16} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>7.2} {:>7.2}",
            c.to_string(),
            m.denoise,
            m.depth_detect,
            m.depth_confirm,
            m.lighting,
            m.ir_detect,
            m.color_resize,
            m.color_register,
            m.color_detect,
            m.people,
            m.total()
        );
    }
}

fn main() {
    // `cargo test --benches` runs this once with `--test`-like arguments: the table only on a real bench run
    if std::env::args().any(|a| a == "--bench") {
        print_stage_times();
    }
    divan::main();
}

#[divan::bench(args = CONFIGS, sample_count = 24)]
fn kinect2_frame(bencher: Bencher, config: Config) {
    let mut p = pipeline(config);
    let mut frames = frames().to_vec();
    for i in 0..8 {
        step(&mut p, &mut frames, i);
    }
    let mut i = 8usize;
    bencher.bench_local(|| {
        divan::black_box(step(&mut p, &mut frames, i));
        i += 1;
    });
}
