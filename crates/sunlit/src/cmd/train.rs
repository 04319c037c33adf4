//! `sunlit train`: a HOG + linear SVM detector from person crops and person-free images, with hard-negative
//! mining; writes Sunlit's JSON model (and optionally OpenCV's HOGDescriptor YAML).

use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::Instant;
use sunlit_core::{Image, Rgb8};
use sunlit_hog::HogParams;
use sunlit_train::augment::Augmented;
use sunlit_train::hog::HogFeatures;
use sunlit_train::model::{SunlitModel, TrainedModel};
use sunlit_train::svm::{Loss, SvmOptions};
use sunlit_train::train::{train, ImageSet, Progress, TrainOptions};

/// Options of `sunlit train`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Folder of person crops (PNG/JPEG); the detector window is cut from each crop's centre.
    #[arg(long)]
    pub pos: PathBuf,
    /// Folder of person-free images (PNG/JPEG) for random and hard negatives.
    #[arg(long)]
    pub neg: PathBuf,
    /// Model file to write (Sunlit JSON).
    #[arg(long)]
    pub out: PathBuf,
    /// Detector window WIDTHxHEIGHT.
    #[arg(long, default_value = "64x128", value_parser = parse_window)]
    pub window: (usize, usize),
    /// Hard-negative mining rounds.
    #[arg(long, default_value_t = 2)]
    pub rounds: usize,
    /// SVM cost C.
    #[arg(long, default_value_t = 0.01)]
    pub c: f64,
    /// Seed of every random choice (split, negative windows, solver order).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// SVM loss.
    #[arg(long, value_enum, default_value_t = LossArg::SquaredHinge)]
    pub loss: LossArg,
    /// Random negative windows per negative image.
    #[arg(long, default_value_t = 40)]
    pub negatives_per_image: usize,
    /// Fraction of source images held out for validation.
    #[arg(long, default_value_t = 0.2)]
    pub validation: f64,
    /// Image pyramid step for mining and validation.
    #[arg(long, default_value_t = 1.05)]
    pub scale_step: f64,
    /// Hard negatives kept per image and round.
    #[arg(long, default_value_t = 150)]
    pub hard_per_image: usize,
    /// Hard negatives kept over all rounds (each costs 15 KB of memory at 3780 values).
    #[arg(long, default_value_t = 30_000)]
    pub hard_total: usize,
    /// Keep the SVM's own bias (no shift to the best F1 on training scenes).
    #[arg(long)]
    pub no_calibrate: bool,
    /// Also write the model as OpenCV HOGDescriptor YAML here.
    #[arg(long)]
    pub opencv_yaml: Option<PathBuf>,
    /// Model name stored in the file (default: the output file's stem).
    #[arg(long)]
    pub name: Option<String>,
    /// Use only the first N positive files (sorted by name), for quick runs.
    #[arg(long)]
    pub limit_pos: Option<usize>,
    /// Use only N negative images, spread evenly over the sorted list.
    #[arg(long)]
    pub limit_neg: Option<usize>,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Augmentation: `lighting` adds, for every positive and negative image, one copy per
    /// --augment-conditions under simulated light (seeded by --seed), so the SVM learns people in the dark and
    /// against the sun, and that flare and noise are not people.
    #[arg(long, value_enum, default_value_t = AugmentArg::None)]
    pub augment: AugmentArg,
    /// Simulated conditions of --augment lighting.
    #[arg(long, value_delimiter = ',', default_values_t = vec!["dark".to_string(), "direct".to_string(), "overexposed".to_string()])]
    pub augment_conditions: Vec<String>,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum AugmentArg {
    None,
    Lighting,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum LossArg {
    Hinge,
    SquaredHinge,
}

pub(crate) fn parse_window(s: &str) -> Result<(usize, usize), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WIDTHxHEIGHT, got `{s}`"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<usize>()
            .map_err(|e| format!("`{v}` in `{s}`: {e}"))
    };
    let (w, h) = (p(w)?, p(h)?);
    if w == 0 || h == 0 || w % 8 != 0 || h % 8 != 0 {
        return Err(format!("window {w}x{h} must be positive multiples of 8"));
    }
    Ok((w, h))
}

/// PNG/JPEG files of `dir`, sorted by name. An unreadable or empty folder is an error naming it.
pub(crate) fn list_images(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("cannot read folder {}", dir.display()))?;
    let mut files = Vec::new();
    for e in entries {
        let p = e
            .with_context(|| format!("cannot list {}", dir.display()))?
            .path();
        let ext = p
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if p.is_file() && matches!(ext.as_deref(), Some("png" | "jpg" | "jpeg")) {
            files.push(p);
        }
    }
    files.sort();
    if files.is_empty() {
        bail!("no PNG or JPEG files in {}", dir.display());
    }
    Ok(files)
}

pub(crate) fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

pub(crate) fn load(p: &Path) -> Result<Image<Rgb8>, String> {
    sunlit_io::image_io::read_rgb8(p).map_err(|e| e.to_string())
}

/// `n` items spread evenly over `v` (all of them when `n >= len`).
pub(crate) fn spread<T: Clone>(v: &[T], n: Option<usize>) -> Vec<T> {
    match n {
        Some(n) if n < v.len() && n > 0 => (0..n).map(|k| v[k * v.len() / n].clone()).collect(),
        _ => v.to_vec(),
    }
}

/// A progress callback drawing one bar per stage (or nothing).
pub(crate) fn progress_bar(quiet: bool) -> (ProgressBar, impl Fn(Progress) + Sync) {
    let pb = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(0)
    };
    pb.set_style(
        ProgressStyle::with_template("{msg:28} [{bar:40}] {pos}/{len} {elapsed_precise}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let bar = pb.clone();
    let f = move |p: Progress| match p {
        Progress::Stage { name, total } => {
            bar.set_length(total as u64);
            bar.set_position(0);
            bar.set_message(name);
        }
        Progress::Step => bar.inc(1),
        Progress::Note(s) => bar.println(s),
    };
    (pb, f)
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let start = Instant::now();
    // the outputs are claimed before the (long) training: `--out .` or a missing folder fails now, not after it
    let inputs = [args.pos.as_path(), args.neg.as_path()];
    let mut out = sunlit_io::output::OutputFiles::new();
    let o_model = out.add(&args.out, &inputs)?;
    let o_yaml = args
        .opencv_yaml
        .as_ref()
        .map(|y| out.add(y, &inputs))
        .transpose()?;
    let mut pos = list_images(&args.pos)?;
    if let Some(n) = args.limit_pos {
        pos.truncate(n);
    }
    let neg = spread(&list_images(&args.neg)?, args.limit_neg);
    let params = HogParams {
        window: args.window,
        ..HogParams::default()
    };
    let features = HogFeatures::new(&params, args.scale_step)?;
    let loss = match args.loss {
        LossArg::Hinge => Loss::Hinge,
        LossArg::SquaredHinge => Loss::SquaredHinge,
    };
    let spec = TrainOptions {
        svm: SvmOptions {
            loss,
            c: args.c,
            ..SvmOptions::default()
        },
        rounds: args.rounds,
        negatives_per_image: args.negatives_per_image,
        validation_fraction: args.validation,
        seed: args.seed,
        hard_per_image: args.hard_per_image,
        calibrate_bias: !args.no_calibrate,
        hard_total: args.hard_total,
        ..TrainOptions::default()
    }
    .validate()?;
    let pl = |i: usize| load(&pos[i]);
    let nl = |i: usize| load(&neg[i]);
    let ps = ImageSet {
        names: pos.iter().map(|p| file_name(p)).collect(),
        load: &pl,
    };
    let ns = ImageSet {
        names: neg.iter().map(|p| file_name(p)).collect(),
        load: &nl,
    };
    let conds: Vec<sunlit_light::SimCondition> = if args.augment == AugmentArg::Lighting {
        args.augment_conditions
            .iter()
            .map(|c| sunlit_light::SimCondition::parse(c))
            .collect::<Result<_, _>>()?
    } else {
        Vec::new()
    };
    let tags: Vec<&str> = conds.iter().map(|c| c.name()).collect();
    let seed = args.seed;
    let relight = |img: Image<Rgb8>, item: usize, copy: usize| {
        let s = seed
            .wrapping_mul(0x9E37_79B9)
            .wrapping_add((item * 64 + copy) as u64);
        sunlit_light::simulate(&img, conds[copy], s).unwrap_or(img)
    };
    let (pa, na) = (
        Augmented::new(&ps, &tags, &relight),
        Augmented::new(&ns, &tags, &relight),
    );
    let (pal, nal) = (|i: usize| pa.load(i), |i: usize| na.load(i));
    let (ps, ns) = if conds.is_empty() {
        (ps, ns)
    } else {
        (
            ImageSet {
                names: pa.names(),
                load: &pal,
            },
            ImageSet {
                names: na.names(),
                load: &nal,
            },
        )
    };
    let data = format!(
        "positives: {} ({} files); negatives: {} ({} files)",
        args.pos.display(),
        pos.len(),
        args.neg.display(),
        neg.len()
    );
    let (pb, progress) = progress_bar(args.quiet);
    let outcome = train(&features, &ps, &ns, &spec, &data, &progress)?;
    pb.finish_and_clear();

    let name = args.name.clone().unwrap_or_else(|| {
        args.out
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "sunlit-model".into())
    });
    let t = outcome.metadata.clone();
    let model = SunlitModel::from_svm(&name, params, &outcome.svm, Some(outcome.metadata))?;
    out.write(o_model, model.to_json()?.as_bytes())?;
    if let Some(id) = o_yaml {
        out.write(id, model.to_hog_model()?.to_opencv_yaml().as_bytes())?;
    }
    out.commit()?;
    let pct = |v: Option<f64>| {
        v.map(|v| format!("{:.1}%", v * 100.0))
            .unwrap_or_else(|| "n/a".into())
    };
    println!(
        "trained {name}: {} positive windows ({} crops, {} sources), {} random + {:?} hard negatives from {} images; {} skipped",
        t.train.positive_windows,
        t.train.positive_crops,
        t.train.positive_sources,
        t.train.random_negatives,
        t.train.hard_negatives,
        t.train.negative_images,
        t.train.skipped.len() + t.validation_data.skipped.len()
    );
    for s in t
        .train
        .skipped
        .iter()
        .chain(&t.validation_data.skipped)
        .take(10)
    {
        println!("  skipped {s}");
    }
    println!(
        "validation: {} positive windows, {} negative windows: miss rate {} at 1e-4 FPPW, {} at 1e-3 FPPW",
        t.validation.positive_windows,
        t.validation.negative_windows,
        pct(t.validation.miss_rate_at_1e_4_fppw),
        pct(t.validation.miss_rate_at_1e_3_fppw)
    );
    println!(
        "bias offset from calibration on training scenes: {:+.2}",
        t.bias_offset
    );
    println!(
        "wrote {} in {:.1} s",
        args.out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_parsing() {
        assert_eq!(parse_window("64x128"), Ok((64, 128)));
        assert_eq!(parse_window("48X96"), Ok((48, 96)));
        assert!(parse_window("64").is_err());
        assert!(parse_window("0x128").is_err());
        assert!(parse_window("60x128").is_err());
        assert_eq!(spread(&[1, 2, 3, 4], Some(2)), vec![1, 3]);
        assert_eq!(spread(&[1, 2], Some(5)), vec![1, 2]);
    }
}
