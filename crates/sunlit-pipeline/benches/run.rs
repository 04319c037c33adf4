//! Throughput of the per-frame pipeline of `sunlit run` on Kinect-v2-sized frames (depth and IR 512x424, colour
//! 1920x1080 detected at 960x540), IR-only and both modalities. PNG decoding runs on a second thread in
//! `sunlit run`; its cost is measured separately (`decode_frame`).
//!
//! cargo bench -p sunlit-pipeline --bench run

use divan::Bencher;
use sunlit_core::Frame;
use sunlit_hog::Model;
use sunlit_pipeline::{demo, ModalityChoice, Pipeline, RunOptions};

fn main() {
    divan::main();
}

fn frames() -> &'static [Frame] {
    static FRAMES: std::sync::OnceLock<Vec<Frame>> = std::sync::OnceLock::new();
    FRAMES.get_or_init(|| {
        let calib = demo::calibration(1920, 1080);
        (0..4)
            .map(|i| {
                demo::render_frame(&calib, i, i as f64 * 1.5, true)
                    .expect("render")
                    .frame
            })
            .collect()
    })
}

fn pipeline(modality: ModalityChoice) -> Pipeline {
    let spec = RunOptions {
        modality,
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

#[divan::bench(args = [ModalityChoice::Ir, ModalityChoice::Both], sample_count = 20)]
fn process_frame(bencher: Bencher, modality: ModalityChoice) {
    let frames = frames();
    let mut p = pipeline(modality);
    let mut i = 0usize;
    bencher.bench_local(|| {
        let mut f = frames[i % frames.len()].clone();
        f.index = i;
        f.timestamp_ns = i as u64 * 50_000_000;
        i += 1;
        divan::black_box(p.process(&f).expect("process"));
    });
}
