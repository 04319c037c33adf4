//! `sunlit demo`: generate the sample recording and run the whole pipeline on it.

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use sunlit::demo;
use sunlit_io::recording::{RecordingWriter, Stream};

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
    #[arg(long, default_value = "960x540")]
    pub color_size: String,
    /// Only generate the recording, do not run the pipeline.
    #[arg(long)]
    pub generate_only: bool,
}

pub(crate) fn parse_size(s: &str) -> anyhow::Result<(usize, usize)> {
    let (w, h) = s
        .split_once('x')
        .with_context(|| format!("size `{s}` is not WIDTHxHEIGHT"))?;
    let w: usize = w
        .trim()
        .parse()
        .with_context(|| format!("width in `{s}`"))?;
    let h: usize = h
        .trim()
        .parse()
        .with_context(|| format!("height in `{s}`"))?;
    anyhow::ensure!(
        w >= 64 && h >= 64,
        "size `{s}` is too small (at least 64x64)"
    );
    Ok((w, h))
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.fps.is_finite() && args.fps > 0.0 && args.fps <= 120.0,
        "--fps must be in (0, 120]"
    );
    let (cw, ch) = parse_size(&args.color_size)?;
    let rec_dir = args.out.join("recording");
    if rec_dir.exists() {
        std::fs::remove_dir_all(&rec_dir)
            .with_context(|| format!("removing old {}", rec_dir.display()))?;
    }
    generate(&rec_dir, args.fps, (cw, ch))?;
    if args.generate_only {
        return Ok(());
    }
    super::run::run_demo(&rec_dir, &args.out.join("run"))
}

/// Writes the demo recording with its calibration and ground truth in MOTChallenge form, numbered by ToF frame:
/// `gt_ir.txt` / `gt_color.txt` (people on the depth / colour grid) and `posters_ir.txt` / `posters_color.txt`
/// (the person-shaped figures of the wrong size, which the depth filter must reject).
pub(crate) fn generate(
    dir: &std::path::Path,
    fps: f64,
    color_size: (usize, usize),
) -> anyhow::Result<()> {
    let calib = demo::calibration(color_size.0, color_size.1);
    let n = (demo::DURATION_S * fps).round() as usize;
    let mut writer = RecordingWriter::create(dir)?;
    sunlit_io::calib::write_calibration_toml(&dir.join("calibration.toml"), &calib)?;
    let bar = ProgressBar::new(n as u64).with_style(
        ProgressStyle::with_template("rendering {bar:30} {pos}/{len} frames {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut gt = [String::new(), String::new(), String::new(), String::new()];
    let mut colour_frames = 0;
    for i in 0..n {
        let t = i as f64 / fps;
        let with_color = i % 2 == 0;
        let f = demo::render_frame(&calib, i, t, with_color)?;
        let ts = f.frame.timestamp_ns + 1_000_000_000;
        writer.write_stream(Stream::Depth, ts, f.frame.depth_mm.as_ref())?;
        writer.write_stream(Stream::Ir, ts, f.frame.ir.as_ref())?;
        if with_color {
            // colour is exposed 4 ms after the ToF frame, as with unsynchronised cameras
            writer.write_stream(Stream::Color, ts + 4_000_000, f.frame.color.as_ref())?;
            colour_frames += 1;
        }
        gt[0].push_str(&demo::mot_gt_lines(i + 1, &f.gt_depth, true));
        gt[1].push_str(&demo::mot_gt_lines(i + 1, &f.gt_color, true));
        gt[2].push_str(&demo::mot_gt_lines(i + 1, &f.gt_depth, false));
        gt[3].push_str(&demo::mot_gt_lines(i + 1, &f.gt_color, false));
        bar.inc(1);
    }
    bar.finish_and_clear();
    for (name, text) in [
        "gt_ir.txt",
        "gt_color.txt",
        "posters_ir.txt",
        "posters_color.txt",
    ]
    .iter()
    .zip(&gt)
    {
        writer.write_file(name, text.as_bytes())?;
    }
    eprintln!(
        "demo recording: {} ({n} depth/IR frames at {fps} fps, {colour_frames} colour frames)",
        dir.display()
    );
    Ok(())
}

/// Scores the demo runs against the generated ground truth and prints (and writes `OUT/scores.json`) the figures.
pub(crate) fn score_demo(recording: &std::path::Path, out: &std::path::Path) -> anyhow::Result<()> {
    use sunlit_eval::matching::{match_frame, MatchSpec};
    let spec = MatchSpec::default();
    let gt_of = |grid: &str| -> anyhow::Result<(
        sunlit_eval::annotations::GroundTruth,
        sunlit_eval::annotations::GroundTruth,
    )> {
        Ok((
            sunlit_io::annotations::read_ground_truth(&recording.join(format!("gt_{grid}.txt")))?,
            sunlit_io::annotations::read_ground_truth(
                &recording.join(format!("posters_{grid}.txt")),
            )?,
        ))
    };
    let grids = [("ir", gt_of("ir")?), ("color", gt_of("color")?)];
    let mut scores = serde_json::Map::new();
    println!("\n== scores against the generated ground truth (IoU >= 0.5 on the person box) ==");
    println!(
        "{:<8} {:<6} {:>6} {:>6} {:>6} {:>9} {:>9} {:>9} {:>8}",
        "run", "grid", "P", "R", "F1", "people", "posters", "posters", "frames"
    );
    println!(
        "{:<8} {:<6} {:>6} {:>6} {:>6} {:>9} {:>9} {:>9} {:>8}",
        "", "", "", "", "", "kept", "detected", "rejected", ""
    );
    for run in ["ir", "color", "both"] {
        let text = std::fs::read_to_string(out.join(run).join("detections.jsonl"))?;
        for (grid, (people, posters)) in &grids {
            if (run == "ir" && *grid == "color") || (run == "color" && *grid == "ir") {
                continue;
            }
            let (mut tp, mut fp, mut fn_, mut frames) = (0, 0, 0, 0);
            let (mut people_found, mut people_kept, mut posters_found, mut posters_rejected) =
                (0, 0, 0, 0);
            for line in text.lines() {
                let v: serde_json::Value = serde_json::from_str(line)?;
                let frame = v["frame"].as_u64().unwrap_or(0);
                let dets: Vec<&serde_json::Value> = v["detections"]
                    .as_array()
                    .map(|a| a.iter().filter(|d| d["modality"] == *grid).collect())
                    .unwrap_or_default();
                let ran = run != "color"
                    || *grid != "color"
                    || !v["warnings"].as_array().is_some_and(|w| {
                        w.iter()
                            .any(|x| x.as_str().is_some_and(|s| s.contains("colour")))
                    });
                // colour only runs on frames with a colour image: frames without one are not scored for colour
                let has_color = v["lighting"].is_object();
                if *grid == "color" && !has_color || !ran {
                    continue;
                }
                frames += 1;
                let to_pred = |d: &serde_json::Value| -> sunlit_eval::annotations::PredBox {
                    let b = |k: &str| {
                        let a = d[k].as_array().cloned().unwrap_or_default();
                        let g = |i: usize| a.get(i).and_then(|x| x.as_f64()).unwrap_or(0.0);
                        sunlit_core::BBox::new(g(0), g(1), g(2), g(3))
                    };
                    sunlit_eval::annotations::PredBox {
                        window: b("window"),
                        bbox: b("box"),
                        score: d["score"].as_f64().unwrap_or(0.0),
                        track_id: None,
                    }
                };
                let all: Vec<_> = dets.iter().map(|d| to_pred(d)).collect();
                let kept: Vec<_> = dets
                    .iter()
                    .filter(|d| d["kept"] == true)
                    .map(|d| to_pred(d))
                    .collect();
                let gt_frame = |g: &sunlit_eval::annotations::GroundTruth| {
                    g.frames.iter().find(|f| f.frame == Some(frame)).cloned()
                };
                if let Some(g) = gt_frame(people) {
                    let m = match_frame(&g, &kept, &spec);
                    tp += m.tp;
                    fn_ += m.fn_;
                    // a kept detection on a poster or on nothing is a false positive; on a hidden person it is ignored
                    fp += m.fp;
                    let m_all = match_frame(&g, &all, &spec);
                    people_found += m_all.tp;
                    people_kept += m.tp;
                } else {
                    fp += kept.len();
                }
                if let Some(p) = gt_frame(posters) {
                    let m_all = match_frame(&p, &all, &spec);
                    for (k, gi) in m_all.gt_of.iter().enumerate() {
                        if gi.is_some() {
                            posters_found += 1;
                            if dets[k]["kept"] != true {
                                posters_rejected += 1;
                            }
                        }
                    }
                }
            }
            let p = tp as f64 / (tp + fp).max(1) as f64;
            let r = tp as f64 / (tp + fn_).max(1) as f64;
            let f1 = if p + r > 0.0 {
                2.0 * p * r / (p + r)
            } else {
                0.0
            };
            println!(
                "{run:<8} {grid:<6} {p:>6.3} {r:>6.3} {f1:>6.3} {:>9} {posters_found:>9} {posters_rejected:>9} {frames:>8}",
                format!("{people_kept}/{people_found}")
            );
            scores.insert(
                format!("{run}/{grid}"),
                serde_json::json!({"precision": p, "recall": r, "f1": f1, "tp": tp, "fp": fp, "fn": fn_, "frames": frames,
                    "people_detected": people_found, "people_kept": people_kept, "posters_detected": posters_found, "posters_rejected": posters_rejected}),
            );
        }
    }
    // tracking: tracks.txt on the run's track grid against that grid's people
    println!(
        "\n{:<8} {:>6} {:>6} {:>6} {:>6} {:>4} {:>4} {:>10}",
        "run", "MOTA", "MOTP", "IDF1", "IDsw", "FP", "FN", "follow ok"
    );
    for (run, grid) in [("ir", "ir"), ("color", "color"), ("both", "color")] {
        let gt = &grids.iter().find(|g| g.0 == grid).map(|g| &g.1 .0);
        let Some(gt) = gt else { continue };
        let preds = sunlit_io::annotations::read_predictions(&out.join(run).join("tracks.txt"))?;
        let gt_boxes: Vec<sunlit_eval::mot::TrackBox> = gt
            .frames
            .iter()
            .flat_map(|f| {
                f.boxes
                    .iter()
                    .filter(|b| !b.ignore)
                    .map(move |b| sunlit_eval::mot::TrackBox {
                        frame: f.frame.unwrap_or(0),
                        id: b.id.unwrap_or(0),
                        bbox: b.bbox,
                    })
            })
            .collect();
        let hyp: Vec<sunlit_eval::mot::TrackBox> = preds
            .frames
            .iter()
            .flat_map(|f| {
                f.boxes.iter().map(move |b| sunlit_eval::mot::TrackBox {
                    frame: f.frame.unwrap_or(0),
                    id: b.track_id.unwrap_or(0),
                    bbox: b.bbox,
                })
            })
            .collect();
        // only the frames the run processed (a colour-only run skips ToF frames without colour)
        let processed: std::collections::BTreeSet<u64> =
            std::fs::read_to_string(out.join(run).join("detections.jsonl"))?
                .lines()
                .filter_map(|l| {
                    serde_json::from_str::<serde_json::Value>(l).ok()?["frame"].as_u64()
                })
                .collect();
        let gt_boxes: Vec<_> = gt_boxes
            .into_iter()
            .filter(|b| processed.contains(&b.frame))
            .collect();
        let m = sunlit_eval::mot::evaluate_tracks(&gt_boxes, &hyp, 0.5);
        // follow: frames where the followed track's box is on the worker (GT id 1)
        let follow = std::fs::read_to_string(out.join(run).join("follow.csv"))?;
        let (mut ok, mut following) = (0, 0);
        for l in follow.lines().skip(1) {
            let c: Vec<&str> = l.split(',').collect();
            if c.get(2) != Some(&"following") {
                continue;
            }
            following += 1;
            let (Some(frame), Some(id)) = (
                c.first().and_then(|x| x.parse::<u64>().ok()),
                c.get(3).and_then(|x| x.parse::<u64>().ok()),
            ) else {
                continue;
            };
            let tb = hyp.iter().find(|h| h.frame == frame && h.id == id);
            let wb = gt_boxes.iter().find(|g| g.frame == frame && g.id == 1);
            if let (Some(t), Some(w)) = (tb, wb) {
                if t.bbox.iou(&w.bbox) >= 0.5 {
                    ok += 1;
                }
            }
        }
        println!(
            "{run:<8} {:>6.3} {:>6.3} {:>6.3} {:>6} {:>4} {:>4} {:>10}",
            m.mota,
            m.motp,
            m.idf1,
            m.id_switches,
            m.num_false_positives,
            m.num_misses,
            format!("{ok}/{following}")
        );
        scores.insert(
            format!("{run}/tracking"),
            serde_json::json!({"mota": m.mota, "motp": m.motp, "idf1": m.idf1, "id_switches": m.id_switches,
                "false_positives": m.num_false_positives, "misses": m.num_misses, "follow_frames": following, "follow_on_worker": ok}),
        );
    }
    sunlit_io::image_io::write_atomic(
        &out.join("scores.json"),
        serde_json::to_string_pretty(&serde_json::Value::Object(scores))?.as_bytes(),
    )?;
    Ok(())
}
