//! `sunlit evaluate-model`: scores models on held-out data — DET curve (miss rate against false positives per
//! window) and miss rate at 1e-4 FPPW on validation windows, and F1 on whole validation images (held-out crops
//! pasted into held-out person-free photos), with the same detection settings for every model.

use super::train::{file_name, list_images, load, progress_bar, spread};
use anyhow::{bail, Context};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use sunlit_hog::HogParams;
use sunlit_train::features::WindowFeatures;
use sunlit_train::hog::HogFeatures;
use sunlit_train::metrics::ImageScore;
use sunlit_train::model::{SunlitModel, TrainedModel};
use sunlit_train::scenes::{compose_scenes, SceneOptions};
use sunlit_train::split::source_key;
use sunlit_train::svm::LinearSvm;
use sunlit_train::train::{split_sets, validate, HeldOut, ImageSet};

/// Options of `sunlit evaluate-model`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Folder of person crops (the same as for training).
    #[arg(long)]
    pub pos: PathBuf,
    /// Folder of person-free images.
    #[arg(long)]
    pub neg: PathBuf,
    /// Model: a built-in name (opencv-default, opencv-daimler, sunlit-default) or a file (Sunlit JSON, OpenCV
    /// YAML/XML, plain). Repeat to compare.
    #[arg(long = "model", default_values_t = vec!["opencv-default".to_string()])]
    pub models: Vec<String>,
    /// Sunlit model whose training metadata names the held-out data (default: the first Sunlit model given).
    #[arg(long)]
    pub split_from: Option<String>,
    /// Without such metadata: split seed and fraction (as `sunlit train --seed --validation`).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[arg(long, default_value_t = 0.2)]
    pub validation: f64,
    /// Image pyramid step (window scores and detection).
    #[arg(long, default_value_t = 1.05)]
    pub scale_step: f64,
    /// People pasted into each validation image for the F1 score (0: skip the image-level score).
    #[arg(long, default_value_t = 3)]
    pub people_per_image: usize,
    /// Write the DET curves as CSV (model, threshold, fppw, miss_rate).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write the results table as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Use only N held-out negative images (spread evenly), for quick runs.
    #[arg(long)]
    pub limit_neg: Option<usize>,
    #[arg(long)]
    pub quiet: bool,
}

/// A model to evaluate, in the form both scorers need.
pub(crate) struct Candidate {
    pub name: String,
    pub params: HogParams,
    pub svm: LinearSvm,
    pub sunlit: Option<SunlitModel>,
}

/// Resolves a built-in name or a model file.
pub(crate) fn resolve_model(spec: &str) -> anyhow::Result<Candidate> {
    if sunlit_hog::Model::builtin_names().contains(&spec) {
        let m = sunlit_hog::Model::builtin(spec)?;
        return Ok(Candidate {
            name: spec.into(),
            params: m.params().clone(),
            svm: LinearSvm {
                weights: m.weights().to_vec(),
                bias: m.bias(),
            },
            sunlit: None,
        });
    }
    let path = Path::new(spec);
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("model `{spec}`: not a built-in and not a readable file"))?;
    let name = file_name(path);
    if text.trim_start().starts_with('{') {
        let m = SunlitModel::from_json(&text)
            .with_context(|| format!("model file {}", path.display()))?;
        return Ok(Candidate {
            name,
            params: m.hog.clone(),
            svm: m.svm(),
            sunlit: Some(m),
        });
    }
    let m = if text.contains("opencv")
        || text.trim_start().starts_with('<')
        || text.trim_start().starts_with('%')
    {
        sunlit_hog::Model::from_opencv(&text)
    } else {
        sunlit_hog::Model::from_plain(&text, (64, 128))
    }
    .with_context(|| format!("model file {}", path.display()))?;
    Ok(Candidate {
        name,
        params: m.params().clone(),
        svm: LinearSvm {
            weights: m.weights().to_vec(),
            bias: m.bias(),
        },
        sunlit: None,
    })
}

/// One model's results.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    pub model: String,
    pub window: (usize, usize),
    pub positive_windows: usize,
    pub negative_windows: usize,
    pub miss_rate_at_1e_4_fppw: Option<f64>,
    pub miss_rate_at_1e_3_fppw: Option<f64>,
    pub images: Option<ImageScore>,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    if args.models.is_empty() {
        bail!("give at least one --model");
    }
    let pos = list_images(&args.pos)?;
    let neg = list_images(&args.neg)?;
    let models = args
        .models
        .iter()
        .map(|m| resolve_model(m))
        .collect::<anyhow::Result<Vec<_>>>()?;

    // Held-out data: as recorded by the trainer, else a fresh split with the given seed.
    let split_model = match &args.split_from {
        Some(s) => resolve_model(s)?.sunlit,
        None => models
            .iter()
            .find_map(|m| m.sunlit.clone().filter(|s| s.training.is_some())),
    };
    let pos_names: Vec<String> = pos.iter().map(|p| file_name(p)).collect();
    let neg_names: Vec<String> = neg.iter().map(|p| file_name(p)).collect();
    let mut held = match split_model.and_then(|m| m.training) {
        Some(t) => {
            let ps: BTreeSet<&str> = t
                .validation_positive_sources
                .iter()
                .map(String::as_str)
                .collect();
            let ns: BTreeSet<&str> = t
                .validation_negative_images
                .iter()
                .map(String::as_str)
                .collect();
            HeldOut {
                positives: (0..pos_names.len())
                    .filter(|&i| ps.contains(source_key(&pos_names[i])))
                    .collect(),
                negatives: (0..neg_names.len())
                    .filter(|&i| ns.contains(neg_names[i].as_str()))
                    .collect(),
            }
        }
        None => split_sets(&pos_names, &neg_names, args.validation, args.seed)?.1,
    };
    held.negatives = spread(&held.negatives, args.limit_neg);
    if held.positives.is_empty() || held.negatives.is_empty() {
        bail!(
            "no held-out data: {} positive and {} negative files of the validation split are in these folders",
            held.positives.len(),
            held.negatives.len()
        );
    }
    let pl = |i: usize| load(&pos[i]);
    let nl = |i: usize| load(&neg[i]);
    let ps = ImageSet {
        names: pos_names.clone(),
        load: &pl,
    };
    let ns = ImageSet {
        names: neg_names.clone(),
        load: &nl,
    };

    // Whole images: same scenes for every model.
    let scenes = if args.people_per_image > 0 {
        let crops: Vec<_> = held.positives.iter().filter_map(|&i| pl(i).ok()).collect();
        let bgs: Vec<_> = held.negatives.iter().filter_map(|&i| nl(i).ok()).collect();
        let o = SceneOptions {
            people_per_image: args.people_per_image,
            seed: args.seed,
            ..SceneOptions::default()
        };
        compose_scenes(&bgs, &crops, (64, 128), &o)?
    } else {
        Vec::new()
    };

    let (pb, progress) = progress_bar(args.quiet);
    let mut rows = Vec::new();
    let mut csv = String::from("model,threshold,fppw,miss_rate\n");
    for m in &models {
        let features = HogFeatures::new(&m.params, args.scale_step)?;
        let (scores, _) = validate(&features, &ps, &ns, &held, &m.svm, -1.5, &progress)?;
        let det = scores.det();
        for p in det.thinned(200) {
            let _ = writeln!(csv, "{},{},{},{}", m.name, p.threshold, p.fppw, p.miss_rate);
        }
        let images = if scenes.is_empty() {
            None
        } else {
            progress(sunlit_train::train::Progress::Stage {
                name: format!("detecting ({})", m.name),
                total: scenes.len(),
            });
            let mut score = ImageScore::default();
            for s in &scenes {
                let found = features.detect(&s.image, &m.svm)?;
                score.add_image_ignoring(&found, &s.truth, &s.context, 0.5);
                progress(sunlit_train::train::Progress::Step);
            }
            Some(score)
        };
        let f = scores.figures();
        // scores over no windows are not "n/a", they are a wrong folder: say which files failed
        for (what, n, files, folder) in [
            (
                "positive crops",
                f.positive_windows,
                &held.positives,
                &args.pos,
            ),
            (
                "negative images",
                f.negative_windows,
                &held.negatives,
                &args.neg,
            ),
        ] {
            if n == 0 {
                let first = files.iter().find_map(|&i| {
                    let r = if what.starts_with("positive") {
                        pl(i)
                    } else {
                        nl(i)
                    };
                    r.err().map(|e| format!("{e:#}"))
                });
                bail!(
                    "{}: none of the {} held-out {what} gave a window to score{}",
                    folder.display(),
                    files.len(),
                    first
                        .map(|e| format!(" (first failure: {e})"))
                        .unwrap_or_default()
                );
            }
        }
        rows.push(Row {
            model: m.name.clone(),
            window: m.params.window,
            positive_windows: f.positive_windows,
            negative_windows: f.negative_windows,
            miss_rate_at_1e_4_fppw: f.miss_rate_at_1e_4_fppw,
            miss_rate_at_1e_3_fppw: f.miss_rate_at_1e_3_fppw,
            images,
        });
    }
    pb.finish_and_clear();

    let pct = |v: Option<f64>| {
        v.map(|v| format!("{:.1}%", v * 100.0))
            .unwrap_or_else(|| "n/a".into())
    };
    println!(
        "held out: {} positive crops, {} negative images; {} scenes with {} people",
        held.positives.len(),
        held.negatives.len(),
        scenes.len(),
        scenes.iter().map(|s| s.truth.len()).sum::<usize>()
    );
    println!(
        "{:<24} {:>8} {:>10} {:>10} {:>6} {:>6} {:>6} {:>7} {:>7} {:>7}",
        "model", "windows", "miss@1e-4", "miss@1e-3", "TP", "FP", "FN", "prec", "recall", "F1"
    );
    for r in &rows {
        let (tp, fp, fnn, p, rc, f1) = match r.images {
            Some(s) => (
                s.true_positives.to_string(),
                s.false_positives.to_string(),
                s.false_negatives.to_string(),
                format!("{:.3}", s.precision),
                format!("{:.3}", s.recall),
                format!("{:.3}", s.f1),
            ),
            None => Default::default(),
        };
        println!(
            "{:<24} {:>8} {:>10} {:>10} {:>6} {:>6} {:>6} {:>7} {:>7} {:>7}",
            r.model,
            r.negative_windows,
            pct(r.miss_rate_at_1e_4_fppw),
            pct(r.miss_rate_at_1e_3_fppw),
            tp,
            fp,
            fnn,
            p,
            rc,
            f1
        );
    }
    if let Some(p) = &args.csv {
        sunlit_io::image_io::write_atomic(p, csv.as_bytes())?;
    }
    if let Some(p) = &args.json {
        sunlit_io::image_io::write_atomic(p, serde_json::to_string_pretty(&rows)?.as_bytes())?;
    }
    Ok(())
}
