//! `sunlit eval`: score detections or tracks against ground truth; print the paper's table, write reports/plots.

use anyhow::{bail, Context};
use std::path::{Path, PathBuf};
use sunlit_eval::annotations::GroundTruth;
use sunlit_eval::evaluate::{evaluate, EvalReport, EvalSpec, PredictionSet};
use sunlit_eval::matching::{MatchOn, MatchSpec};
use sunlit_eval::plot::{self, PlotKind};
use sunlit_eval::report;

/// Options of `sunlit eval`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Ground truth: MOTChallenge gt.txt, CVML XML (PETS) or Sunlit GT JSON lines.
    #[arg(long)]
    pub gt: PathBuf,
    /// A prediction file (repeatable): `sunlit detect` / `sunlit run` JSON lines, MOT results or tracks.txt.
    #[arg(long)]
    pub pred: Vec<PathBuf>,
    /// Label of each --pred, in order (default: its --modality, else the file's modality, else its file stem).
    #[arg(long)]
    pub label: Vec<String>,
    /// Modality to keep from each --pred, in order (ir, color, depth): a `sunlit run` detections.jsonl holds every
    /// detector's detections, each on its own grid (IR and depth: the depth grid, colour: the colour grid), so
    /// score each against the ground truth of its grid. Default: every detection of the file.
    #[arg(long)]
    pub modality: Vec<String>,
    /// Colour predictions (shorthand for --pred FILE --label color; listed first).
    #[arg(long)]
    pub pred_color: Option<PathBuf>,
    /// IR predictions (shorthand for --pred FILE --label ir; listed after colour).
    #[arg(long)]
    pub pred_ir: Option<PathBuf>,
    /// IoU a prediction needs to find a person.
    #[arg(long, default_value_t = 0.5)]
    pub iou: f64,
    /// Which predicted box to compare with the labels: `box` (person box) or `window` (detector window).
    #[arg(long = "match", default_value = "box", value_parser = super::opts::named::<MatchOn>(vec!["box", "window"]))]
    pub match_on: MatchOn,
    /// Predictions naming images (`sunlit detect`) against frame-numbered ground truth (MOT, CVML) are paired by
    /// the number the image's name ends in plus this (1 for images counted from 0 against frames from 1).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub frame_offset: i64,
    /// Count only predictions with at least this score in the frame metrics (curves use all).
    #[arg(long)]
    pub min_score: Option<f64>,
    /// Conditions by frame range (`first[-last] condition [lux]` per line), for ground truth without them.
    #[arg(long)]
    pub conditions: Option<PathBuf>,
    /// Folder for report.md, report.json and plots (SVG + PNG); created if missing.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Simulated lighting (comma-separated: clean, dark, dusk, diffuse, direct, overexposed, backlit, or `all`):
    /// the ground truth's images (Sunlit GT `image`, relative to the GT file) are degraded under each condition
    /// and detected here, and the paper's table comes out per condition. No --pred needed.
    /// `raw` is the image as read, no simulation (real light; its row is scored like the others).
    #[arg(long, value_delimiter = ',')]
    pub simulate: Vec<String>,
    /// With --simulate: degradation model, `a` (light on the scene, then sensor noise) or `b` (a camera: lens
    /// glare, auto-exposure, Bayer sensor, ISP, JPEG). Tune on one, score on the other.
    #[arg(long, default_value_t = sunlit_light::SimModel::Scene)]
    pub sim_model: sunlit_light::SimModel,
    /// With --simulate: lighting modes to compare, each a column (off: the plain detector; auto: adaptive).
    #[arg(
        long,
        value_delimiter = ',',
        default_values_t = [sunlit_pipeline::LightingMode::Off, sunlit_pipeline::LightingMode::Auto],
        value_parser = super::opts::named::<sunlit_pipeline::LightingMode>(sunlit_pipeline::LightingMode::names())
    )]
    pub lighting: Vec<sunlit_pipeline::LightingMode>,
    /// With --simulate: detector model (built-in name or file).
    #[arg(long, default_value = "opencv-default")]
    pub model: String,
    /// With --simulate: also the IR path (an IR rendering of each clean image; columns `ir` and `both`, the
    /// pair fused by the measured lighting).
    #[arg(long)]
    pub ir: bool,
    /// With --simulate: adaptive measures to switch off in `auto` (denoise, smooth, tone, glare_mask, thresholds), to
    /// measure each one's effect.
    #[arg(long, value_delimiter = ',')]
    pub without: Vec<String>,
    /// With --simulate: adaptive settings `KEY=VALUE` (dark_gamma, over_gamma, veil_removal, max_glare_overlap,
    /// min_source_share, smooth_noise, hit_dark, hit_normal, hit_glare, hit_overexposed: offsets added to the
    /// hit threshold per condition; dark_blotch_knee, dark_blotch_slope, dark_blotch_max: the dark threshold's
    /// further drop on blotchy frames).
    #[arg(long, value_delimiter = ',')]
    pub adapt: Vec<String>,
    /// With --simulate: seed of every degradation (image `i` uses `seed · 1000003 + i`).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// With --simulate: use only the first N ground-truth images.
    #[arg(long)]
    pub limit: Option<usize>,
    /// With --simulate: also write every degraded image as DIR/CONDITION/FRAME.png, to look at what was scored
    /// (`detections.csv` in --out lists every detection by the same frame numbers).
    #[arg(long, value_name = "DIR")]
    pub save_images: Option<PathBuf>,
}

impl Args {
    /// The options these command-line flags give (every other option at its default), as `sunlit eval FLAGS`
    /// would parse them.
    pub fn from_flags<'a>(
        flags: impl IntoIterator<Item = &'a std::ffi::OsStr>,
    ) -> anyhow::Result<Self> {
        #[derive(clap::Parser)]
        struct Eval {
            #[command(flatten)]
            args: Args,
        }
        let argv = std::iter::once(std::ffi::OsStr::new("eval")).chain(flags);
        Ok(<Eval as clap::Parser>::try_parse_from(argv)?.args)
    }
}

/// The prediction sets of `--pred-color`, `--pred-ir` and `--pred` (with `--label`), in that order.
fn load_sets(args: &Args, gt: &GroundTruth, spec: &EvalSpec) -> anyhow::Result<Vec<PredictionSet>> {
    for (n, what) in [
        (args.label.len(), "--label"),
        (args.modality.len(), "--modality"),
    ] {
        if n > args.pred.len() {
            bail!("{n} {what} given for {} --pred", args.pred.len());
        }
    }
    let mut files: Vec<(&Path, Option<&str>, Option<&str>)> = Vec::new();
    for (path, fixed) in [(&args.pred_color, "color"), (&args.pred_ir, "ir")] {
        if let Some(p) = path {
            files.push((p, Some(fixed), None));
        }
    }
    for (k, p) in args.pred.iter().enumerate() {
        files.push((
            p,
            args.label.get(k).map(String::as_str),
            args.modality.get(k).map(String::as_str),
        ));
    }
    if files.is_empty() {
        bail!("no predictions: give --pred FILE (or --pred-color / --pred-ir)");
    }
    let sets = sunlit_io::annotations::read_prediction_sets_of(&files, gt, spec)?;
    for ((path, _, _), set) in files.iter().zip(&sets) {
        if set.predictions.frames.is_empty() {
            eprintln!(
                "warning: {}: no predictions in the file (empty?): every frame is scored as nothing detected",
                path.display()
            );
        }
    }
    Ok(sets)
}

/// Everything `--out` receives, rendered before anything is written.
fn render_outputs(r: &EvalReport) -> anyhow::Result<Vec<(String, Vec<u8>)>> {
    let mut files = Vec::new();
    let mut pngs = Vec::new();
    for kind in PlotKind::ALL {
        files.push((
            format!("{}.svg", kind.name()),
            plot::svg(r, kind)?.into_bytes(),
        ));
        files.push((format!("{}.png", kind.name()), plot::png(r, kind)?));
        pngs.push(format!("{}.png", kind.name()));
    }
    let names: Vec<&str> = pngs.iter().map(String::as_str).collect();
    files.push(("report.md".into(), report::markdown(r, &names).into_bytes()));
    files.push(("report.json".into(), report::json(r)?.into_bytes()));
    Ok(files)
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let spec = EvalSpec::new(MatchSpec::new(args.iou, args.match_on)?, args.min_score)?
        .with_frame_offset(args.frame_offset)
        .with_limits(sunlit_io::limits());
    let mut gt = sunlit_io::annotations::read_ground_truth(&args.gt)?;
    if let Some(c) = &args.conditions {
        gt.apply_conditions(&sunlit_io::annotations::read_conditions(c)?);
    }
    let (gt, sets, mut extra, samples) = if args.simulate.is_empty() {
        let sets = load_sets(args, &gt, &spec)?;
        (gt, sets, Vec::new(), Vec::new())
    } else {
        super::eval_light::simulated(args, &gt)?
    };
    let r = evaluate(&gt, &sets, &spec)?;
    if !args.simulate.is_empty() {
        extra.insert(
            0,
            (
                "conditions.txt".into(),
                super::eval_light::condition_table(&r),
            ),
        );
    }
    print!("{}", report::table(&r));
    for s in &r.sets {
        let c = &s.overall;
        let f = |v: Option<f64>| v.map_or_else(|| "–".to_string(), |v| format!("{v:.3}"));
        print!(
            "{}: TP {} FP {} FN {}  precision {} recall {} F1 {}  AP {}  log-avg MR {}",
            s.label,
            c.tp,
            c.fp,
            c.fn_,
            f(c.precision()),
            f(c.recall()),
            f(c.f1()),
            f(s.curves.ap),
            f(s.curves.lamr)
        );
        if let Some(m) = &s.tracking {
            print!(
                "  MOTA {:.3} MOTP {:.3} IDF1 {:.3} IDsw {} frag {}",
                m.mota, m.motp, m.idf1, m.id_switches, m.fragmentations
            );
        }
        println!();
    }
    let warnings = r.gt_warnings.len() + r.sets.iter().map(|s| s.warnings.len()).sum::<usize>();
    if warnings > 0 {
        eprintln!("warning: {warnings} doubtful line(s) in the inputs (listed in report.md)");
    }
    for (name, text) in &extra {
        if name.ends_with(".txt") {
            print!("{text}");
        }
    }
    if let Some(out) = &args.out {
        let mut files = render_outputs(&r)?;
        files.extend(extra.into_iter().map(|(n, t)| (n, t.into_bytes())));
        for (name, img) in &samples {
            files.push((format!("sample_{name}.png"), {
                use sunlit_io::image_io::PngImage;
                img.to_png()?
            }));
        }
        std::fs::create_dir_all(out)
            .with_context(|| format!("{}: cannot create folder", out.display()))?;
        for (name, bytes) in &files {
            sunlit_io::image_io::write_atomic(&out.join(name), bytes)?;
        }
        eprintln!("wrote {} files to {}", files.len(), out.display());
    }
    Ok(())
}
