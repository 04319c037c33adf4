//! `sunlit demo`: generate the sample recording (`sunlit_pipeline::demo`) and run the whole pipeline on it with
//! each modality (and once without depth detection), scored against the generated ground truth, then `sunlit eval`
//! as a user runs it.

use super::opts::parse_size;
use super::run::{print_summary, recording_source, run_to, OutputArgs};
use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use sunlit_core::Modality;
use sunlit_io::output::OutputDir;
use sunlit_pipeline::demo::{self, DemoScorer, Segment};
use sunlit_pipeline::{DepthMode, HogSearch, ModalityChoice, RunOptions};

/// Options of `sunlit demo`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Output folder (the recording goes to OUT/recording, results to OUT/run).
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// Depth / IR frame rate of the generated recording (colour runs at half of it, as in the paper).
    #[arg(long, default_value_t = 15.0)]
    pub fps: f64,
    /// Colour resolution of the generated recording, WIDTHxHEIGHT.
    #[arg(long, default_value = "960x540", value_parser = parse_size)]
    pub color_size: (usize, usize),
    /// Only generate the recording, do not run the pipeline.
    #[arg(long)]
    pub generate_only: bool,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    // the recording is staged beside its folder and moved into place when whole; an earlier demo recording there
    // is replaced, a folder holding anything else refused
    let rec_dir = args.out.join("recording");
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let staged = OutputDir::create_replacing(&rec_dir, &[], &demo::RECORDING_LAYOUT)?;
    let g = generate(staged.path(), args.fps, args.color_size)?;
    staged.commit()?;
    eprintln!(
        "demo recording: {} ({} depth/IR frames at {} fps, {} colour frames)",
        rec_dir.display(),
        g.tof_frames,
        args.fps,
        g.color_frames
    );
    if args.generate_only {
        return Ok(());
    }
    run_demo(&rec_dir, &args.out.join("run"))
}

/// Writes the demo recording into `dir`, with a progress bar.
fn generate(
    dir: &Path,
    fps: f64,
    color_size: (usize, usize),
) -> anyhow::Result<demo::GeneratedRecording> {
    let bar = ProgressBar::hidden();
    bar.set_style(
        ProgressStyle::with_template("rendering {bar:30} {pos}/{len} frames {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
    let g = demo::generate(dir, fps, color_size, &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    Ok(g)
}

/// One run of the demo: its output folder's name and what differs from Sunlit's defaults.
struct DemoRun {
    name: String,
    modality: ModalityChoice,
    depth_detect: DepthMode,
    hog_search: HogSearch,
}

/// The demo's runs: each modality with Sunlit's defaults (depth detection, full-image HOG beyond its range),
/// both images with the whole HOG pyramid beside depth, and both images without depth detection (the image
/// detectors alone).
fn runs() -> Vec<DemoRun> {
    let mut v: Vec<_> = ModalityChoice::ALL
        .iter()
        .map(|&m| DemoRun {
            name: m.as_str().to_string(),
            modality: m,
            depth_detect: DepthMode::Auto,
            hog_search: HogSearch::BeyondDepth,
        })
        .collect();
    v.push(DemoRun {
        name: "both-hog-all".into(),
        modality: ModalityChoice::Both,
        depth_detect: DepthMode::Auto,
        hog_search: HogSearch::All,
    });
    v.push(DemoRun {
        name: "both-no-depth".into(),
        modality: ModalityChoice::Both,
        depth_detect: DepthMode::Off,
        hog_search: HogSearch::All,
    });
    v
}

/// Runs every modality on the demo recording and scores them against its ground truth.
fn run_demo(recording: &Path, out: &Path) -> anyhow::Result<()> {
    // each run's folder is staged beside itself and moved into place, so their parent must exist
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut results = Vec::new();
    for DemoRun {
        name,
        modality,
        depth_detect,
        hog_search,
    } in runs()
    {
        let spec = RunOptions {
            modality,
            depth_detect,
            hog_search,
            camera_height_m: demo::CAMERA_HEIGHT_M,
            ..RunOptions::default()
        }
        .validate()?;
        let output = OutputArgs {
            out: out.join(&name),
            draw_every: usize::from(name == ModalityChoice::Both.as_str()),
            ..OutputArgs::default()
        };
        let mut scorer = DemoScorer::new(recording, &spec)?;
        let source = recording_source(recording, &Default::default(), None, &spec)?;
        let summary = run_to(source, &spec, &output, &[recording], &mut [&mut scorer])?;
        if summary.interrupted {
            println!(
                "interrupted: {} holds the frames done",
                output.out.display()
            );
            return Ok(());
        }
        results.push((name, output.out, summary, scorer));
    }
    for (m, dir, s, _) in &results {
        println!("== run {m} ==");
        print_summary(s, dir);
    }
    let mut scores = serde_json::Map::new();
    println!("\n== scores against the generated ground truth (IoU >= 0.5 on the person box) ==");
    println!(
        "{:<14} {:<6} {:>6} {:>6} {:>6} {:>9} {:>9} {:>9} {:>8}",
        "run", "grid", "P", "R", "F1", "people", "posters", "posters", "frames"
    );
    println!(
        "{:<14} {:<6} {:>6} {:>6} {:>6} {:>9} {:>9} {:>9} {:>8}",
        "", "", "", "", "", "kept", "detected", "rejected", ""
    );
    for (m, _, _, scorer) in &results {
        for (grid, d) in scorer.detection_scores() {
            if d.detections == 0 {
                // e.g. full-image IR HOG beyond the depth range: no IR level sees that far
                println!("{:<14} {:<6} {:>6} (no detections)", m, grid.as_str(), "-");
                continue;
            }
            println!(
                "{:<14} {:<6} {:>6.3} {:>6.3} {:>6.3} {:>9} {:>9} {:>9} {:>8}",
                m,
                grid.as_str(),
                d.precision,
                d.recall,
                d.f1,
                format!("{}/{}", d.people_kept, d.people_detected),
                d.posters_detected,
                d.posters_rejected,
                d.frames
            );
            scores.insert(format!("{m}/{}", grid.as_str()), serde_json::to_value(d)?);
        }
    }
    println!(
        "\n{:<14} {:>6} {:>6} {:>6} {:>6} {:>4} {:>4} {:>10}",
        "run", "MOTA", "MOTP", "IDF1", "IDsw", "FP", "FN", "follow ok"
    );
    for (m, _, _, scorer) in &results {
        let t = scorer.tracking_score();
        println!(
            "{:<14} {:>6.3} {:>6.3} {:>6.3} {:>6} {:>4} {:>4} {:>10}",
            m,
            t.mota,
            t.motp,
            t.idf1,
            t.id_switches,
            t.false_positives,
            t.misses,
            format!("{}/{}", t.follow_on_worker, t.follow_frames)
        );
        scores.insert(format!("{m}/tracking"), serde_json::to_value(t)?);
    }
    println!(
        "\nfollow target on the worker, per segment (frames followed on the worker / frames of the segment):"
    );
    print!("{:<14}", "run");
    for g in Segment::ALL {
        print!(" {:>16}", g.as_str());
    }
    println!();
    for (m, _, _, scorer) in &results {
        print!("{m:<14}");
        let seg = scorer.segment_scores();
        for g in Segment::ALL {
            match seg.iter().find(|(s, _)| *s == g) {
                Some((_, s)) => print!(
                    " {:>16}",
                    format!(
                        "{}/{} {:.0}%",
                        s.on_worker,
                        s.frames,
                        100.0 * s.on_worker_share
                    )
                ),
                None => print!(" {:>16}", "-"),
            }
        }
        println!();
        let seg: serde_json::Map<_, _> = seg
            .iter()
            .map(|(g, s)| Ok((g.as_str().to_string(), serde_json::to_value(s)?)))
            .collect::<Result<_, serde_json::Error>>()?;
        scores.insert(format!("{m}/follow_by_segment"), seg.into());
    }
    sunlit_io::image_io::write_atomic(
        &out.join("scores.json"),
        serde_json::to_string_pretty(&serde_json::Value::Object(scores))?.as_bytes(),
    )?;
    // the evaluation stage as a user runs it: the paper's table, report.md / report.json and plots; the
    // both-hog-all run's detections.jsonl holds whole-pyramid IR and depth detections, both on the depth grid of
    // gt_ir.txt
    println!(
        "\n== sunlit eval --gt gt_ir.txt --pred D --modality ir --pred D --modality depth (D = both-hog-all/detections.jsonl) =="
    );
    let dets = out.join("both-hog-all").join("detections.jsonl");
    super::eval::run(&super::eval::Args::from_flags([
        "--gt".as_ref(),
        recording.join("gt_ir.txt").as_os_str(),
        "--pred".as_ref(),
        dets.as_os_str(),
        "--modality".as_ref(),
        Modality::Ir.as_str().as_ref(),
        "--pred".as_ref(),
        dets.as_os_str(),
        "--modality".as_ref(),
        "depth".as_ref(),
        "--out".as_ref(),
        out.join("eval-ir").as_os_str(),
    ])?)?;
    println!(
        "\nannotated frames: {}",
        out.join(ModalityChoice::Both.as_str())
            .join("frames")
            .display()
    );
    Ok(())
}
