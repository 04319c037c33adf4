//! The training run: split by source image, positives (mirrored where the set lacks the mirror), random
//! negatives, a first SVM, then rounds of hard-negative mining over the training negatives at all pyramid scales,
//! and validation figures on the held-out split.

use crate::data::{needs_mirror, positive_descriptors, random_negative_descriptors};
use crate::features::WindowFeatures;
use crate::metrics::DetCurve;
use crate::model::{DataCounts, TrainingMetadata, ValidationFigures};
use crate::rng::SplitMix64;
use crate::split::{source_key, split_by_group};
use crate::svm::{train_svm, LinearSvm, Samples, SvmOptions, SvmSpec};
use crate::{Result, TrainError};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use sunlit_core::{Image, Rgb8};

/// Loads image `i` of a set; `Err` is a reason to skip it.
pub type LoadFn<'a> = dyn Fn(usize) -> std::result::Result<Image<Rgb8>, String> + Sync + 'a;

/// A list of named images loaded on demand (the caller does the IO; a load error becomes a counted skip).
pub struct ImageSet<'a> {
    /// Image names (file names; [`crate::split::source_key`] groups them by source).
    pub names: Vec<String>,
    /// Loads image `i` of `names`.
    pub load: &'a LoadFn<'a>,
}

/// Progress events (the CLI draws them; this crate prints nothing).
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// A stage begins with `total` steps.
    Stage {
        /// What the stage does.
        name: String,
        /// Steps it will take.
        total: usize,
    },
    /// One step of the current stage is done.
    Step,
    /// A stage's result in words.
    Note(String),
}

/// Options of a training run; [`TrainOptions::validate`] checks them once.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrainOptions {
    /// The solver's options (its seed is replaced by `seed`).
    pub svm: SvmOptions,
    /// Hard-negative mining rounds after the first training.
    pub rounds: usize,
    /// Random negative windows per negative image.
    pub negatives_per_image: usize,
    /// Fraction of source images held out (positives and negatives alike).
    pub validation_fraction: f64,
    /// Seed of the split, the random negatives and the solver.
    pub seed: u64,
    /// Negative windows scoring at least this are hard negatives (the hinge's margin starts at −1).
    pub mining_threshold: f64,
    /// At most this many hard negatives per image and round (the highest-scoring ones).
    pub hard_per_image: usize,
    /// At most this many hard negatives over all rounds (memory: 15 KB each at 3780 values).
    pub hard_total: usize,
    /// Validation negatives scoring below this are not stored (they only count as windows).
    pub validation_floor: f64,
    /// Shift the bias to the best F1 of full detection on scenes built from *training* data (crops pasted into
    /// training negatives), so the model's operating point suits the detector's fixed threshold and grouping.
    pub calibrate_bias: bool,
}

impl Default for TrainOptions {
    fn default() -> Self {
        Self {
            svm: SvmOptions {
                c: 0.01,
                ..SvmOptions::default()
            },
            rounds: 2,
            negatives_per_image: 40,
            validation_fraction: 0.2,
            seed: 0,
            mining_threshold: -0.5,
            hard_per_image: 150,
            hard_total: 30_000,
            validation_floor: -1.5,
            calibrate_bias: true,
        }
    }
}

/// Validated training options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainSpec {
    options: TrainOptions,
    svm: SvmSpec,
}

impl TrainOptions {
    /// Checks the options (the SVM's, `validation_fraction` in [0, 1), finite thresholds, at least one negative
    /// per image) or fails with [`TrainError::Invalid`].
    pub fn validate(self) -> Result<TrainSpec> {
        let svm = SvmOptions {
            seed: self.seed,
            ..self.svm
        }
        .validate()?;
        if !(0.0..1.0).contains(&self.validation_fraction) {
            return Err(TrainError::Invalid {
                field: "validation_fraction",
                reason: format!("must be in [0, 1), got {}", self.validation_fraction),
            });
        }
        for (field, v) in [
            ("mining_threshold", self.mining_threshold),
            ("validation_floor", self.validation_floor),
        ] {
            if !v.is_finite() {
                return Err(TrainError::Invalid {
                    field,
                    reason: format!("must be finite, got {v}"),
                });
            }
        }
        if self.negatives_per_image == 0 {
            return Err(TrainError::Invalid {
                field: "negatives_per_image",
                reason: "must be at least 1".into(),
            });
        }
        Ok(TrainSpec { options: self, svm })
    }
}

impl TrainSpec {
    /// The validated options.
    pub fn options(&self) -> &TrainOptions {
        &self.options
    }
}

/// What a training run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainOutcome {
    /// The trained classifier.
    pub svm: LinearSvm,
    /// How it was trained, for the model file.
    pub metadata: TrainingMetadata,
}

/// Held-out data, by name.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HeldOut {
    /// Indices into the positive set.
    pub positives: Vec<usize>,
    /// Indices into the negative set.
    pub negatives: Vec<usize>,
}

/// Splits positives and negatives by source image with `seed` (the same split [`train`] uses).
pub fn split_sets(
    positive_names: &[String],
    negative_names: &[String],
    fraction: f64,
    seed: u64,
) -> Result<(HeldOut, HeldOut)> {
    let pk: Vec<&str> = positive_names.iter().map(|n| source_key(n)).collect();
    let nk: Vec<&str> = negative_names.iter().map(|n| source_key(n)).collect();
    let ps = split_by_group(&pk, fraction, SplitMix64::derive(seed, 1).next_u64())?;
    let ns = split_by_group(&nk, fraction, SplitMix64::derive(seed, 2).next_u64())?;
    Ok((
        HeldOut {
            positives: ps.train,
            negatives: ns.train,
        },
        HeldOut {
            positives: ps.validation,
            negatives: ns.validation,
        },
    ))
}

fn load_all(
    set: &ImageSet<'_>,
    ids: &[usize],
    progress: &(dyn Fn(Progress) + Sync),
) -> (Vec<(usize, Image<Rgb8>)>, Vec<String>) {
    let loaded: Vec<std::result::Result<(usize, Image<Rgb8>), String>> = ids
        .par_iter()
        .map(|&i| {
            let r = (set.load)(i).map(|img| (i, img));
            progress(Progress::Step);
            r
        })
        .collect();
    let mut ok = Vec::new();
    let mut skipped = Vec::new();
    for (r, &i) in loaded.into_iter().zip(ids) {
        match r {
            Ok(v) => ok.push(v),
            Err(e) => skipped.push(format!(
                "{}: {e}",
                set.names.get(i).map(String::as_str).unwrap_or("?")
            )),
        }
    }
    (ok, skipped)
}

/// Positive descriptors of `ids`, with mirror copies where the set lacks them.
fn positives(
    features: &dyn WindowFeatures,
    set: &ImageSet<'_>,
    ids: &[usize],
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<(Samples, DataCounts)> {
    progress(Progress::Stage {
        name: "loading positives".into(),
        total: ids.len(),
    });
    let (crops, mut skipped) = load_all(set, ids, progress);
    let groups: Vec<&str> = crops
        .iter()
        .map(|(i, _)| source_key(&set.names[*i]))
        .collect();
    let imgs: Vec<&Image<Rgb8>> = crops.iter().map(|(_, c)| c).collect();
    let mirror = needs_mirror(&imgs, &groups);
    progress(Progress::Stage {
        name: "positive descriptors".into(),
        total: crops.len(),
    });
    let descs: Vec<std::result::Result<Vec<Vec<f32>>, String>> = crops
        .par_iter()
        .zip(&mirror)
        .map(|((i, c), &m)| {
            let r = positive_descriptors(features, c, &set.names[*i], m).map_err(|e| e.to_string());
            progress(Progress::Step);
            r
        })
        .collect();
    let mut samples = Samples::new(features.dim());
    let mut used = 0;
    for d in descs {
        match d {
            Ok(ds) => {
                used += 1;
                for x in ds {
                    samples.push(&x, true)?;
                }
            }
            Err(e) => skipped.push(e),
        }
    }
    let sources: BTreeSet<&str> = groups.iter().copied().collect();
    let counts = DataCounts {
        positive_crops: used,
        positive_sources: sources.len(),
        positive_windows: samples.len(),
        positive_mirrors_present: mirror.iter().filter(|m| !**m).count(),
        skipped,
        ..DataCounts::default()
    };
    Ok((samples, counts))
}

/// Trains a detector. `positives` are person crops (window at the centre), `negatives` person-free images.
pub fn train(
    features: &dyn WindowFeatures,
    positives_set: &ImageSet<'_>,
    negatives_set: &ImageSet<'_>,
    spec: &TrainSpec,
    data: &str,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<TrainOutcome> {
    let o = spec.options;
    if positives_set.names.is_empty() {
        return Err(TrainError::Empty {
            what: "positive set",
            hint: " (no image files found)".into(),
        });
    }
    if negatives_set.names.is_empty() {
        return Err(TrainError::Empty {
            what: "negative set",
            hint: " (no image files found)".into(),
        });
    }
    let (tr, va) = split_sets(
        &positives_set.names,
        &negatives_set.names,
        o.validation_fraction,
        o.seed,
    )?;

    let (pos, mut train_counts) = positives(features, positives_set, &tr.positives, progress)?;
    if pos.is_empty() {
        return Err(TrainError::Empty {
            what: "usable positive set",
            hint: format!(
                " (all {} crops skipped: {})",
                tr.positives.len(),
                train_counts.skipped.first().cloned().unwrap_or_default()
            ),
        });
    }

    // Random negatives, seeded per image index so parallel order does not matter.
    progress(Progress::Stage {
        name: "random negatives".into(),
        total: tr.negatives.len(),
    });
    let neg_seed = SplitMix64::derive(o.seed, 3).next_u64();
    let rand: Vec<std::result::Result<Vec<Vec<f32>>, String>> = tr
        .negatives
        .par_iter()
        .map(|&i| {
            let r = (negatives_set.load)(i).and_then(|img| {
                random_negative_descriptors(
                    features,
                    &img,
                    &negatives_set.names[i],
                    o.negatives_per_image,
                    neg_seed ^ (i as u64).wrapping_mul(0x9E37_79B9),
                )
                .map_err(|e| e.to_string())
            });
            progress(Progress::Step);
            r.map_err(|e| format!("{}: {e}", negatives_set.names[i]))
        })
        .collect();
    let mut neg = Samples::new(features.dim());
    let mut usable_neg: Vec<usize> = Vec::new();
    for (r, &i) in rand.into_iter().zip(&tr.negatives) {
        match r {
            Ok(ds) => {
                usable_neg.push(i);
                for x in ds {
                    neg.push(&x, false)?;
                }
            }
            Err(e) => train_counts.skipped.push(e),
        }
    }
    if neg.is_empty() {
        return Err(TrainError::Empty {
            what: "usable negative set",
            hint: " (every negative image was skipped)".into(),
        });
    }
    train_counts.negative_images = usable_neg.len();
    train_counts.random_negatives = neg.len();

    // One sample set, positives first, negatives appended as they are found (no copies of 300 MB sets).
    let mut all = pos;
    all.extend(&neg)?;
    let n_pos = all.len() - neg.len();
    drop(neg);
    progress(Progress::Stage {
        name: "training SVM".into(),
        total: 1,
    });
    let (mut svm, report) = train_svm(&all, &spec.svm)?;
    progress(Progress::Step);
    let mut solver = vec![report];
    progress(Progress::Note(format!(
        "round 0: {} positives, {} negatives, {} epochs",
        n_pos,
        all.len() - n_pos,
        report.epochs
    )));

    let mut hard_total = 0;
    for round in 1..=o.rounds {
        progress(Progress::Stage {
            name: format!("mining round {round}"),
            total: usable_neg.len(),
        });
        type Mined = Result<Vec<(f64, Vec<f32>)>>;
        let found: Vec<Mined> = usable_neg
            .par_iter()
            .map(|&i| {
                let r = (negatives_set.load)(i)
                    .map_err(TrainError::Features)
                    .and_then(|img| {
                        let scan =
                            features.scan(&img, &svm, o.mining_threshold, o.hard_per_image)?;
                        Ok(scan
                            .hits
                            .into_iter()
                            .filter_map(|h| h.descriptor.map(|d| (h.score, d)))
                            .collect())
                    });
                progress(Progress::Step);
                r
            })
            .collect();
        let mut hard: Vec<(f64, Vec<f32>)> = Vec::new();
        for f in found {
            hard.extend(f?);
        }
        // Keep the hardest within the budget; stable sort keeps image order among equal scores.
        hard.sort_by(|a, b| b.0.total_cmp(&a.0));
        hard.truncate(o.hard_total.saturating_sub(hard_total));
        hard_total += hard.len();
        train_counts.hard_negatives.push(hard.len());
        for (_, d) in &hard {
            all.push(d, false)?;
        }
        if hard.is_empty() {
            progress(Progress::Note(format!(
                "round {round}: no hard negatives left"
            )));
            break;
        }
        progress(Progress::Stage {
            name: format!("retraining (round {round})"),
            total: 1,
        });
        let (s, r) = train_svm(&all, &spec.svm)?;
        progress(Progress::Step);
        progress(Progress::Note(format!(
            "round {round}: +{} hard negatives, {} epochs",
            hard.len(),
            r.epochs
        )));
        svm = s;
        solver.push(r);
    }

    let mut bias_offset = 0.0;
    if o.calibrate_bias {
        let (offset, f1) = calibrate_bias(
            features,
            positives_set,
            negatives_set,
            &tr.positives,
            &usable_neg,
            &svm,
            o.seed,
            progress,
        )?;
        progress(Progress::Note(format!(
            "bias offset {offset:+.2} (F1 {f1:.3} on training scenes)"
        )));
        svm.bias += offset as f32;
        bias_offset = offset;
    }

    let (validation, validation_data) = validate(
        features,
        positives_set,
        negatives_set,
        &va,
        &svm,
        o.validation_floor,
        progress,
    )?;
    let metadata = TrainingMetadata {
        data: data.to_string(),
        seed: o.seed,
        rounds: o.rounds,
        svm: *spec.svm.options(),
        validation_fraction: o.validation_fraction,
        train: train_counts,
        validation_data,
        solver,
        validation: validation.figures(),
        bias_offset,
        validation_positive_sources: va
            .positives
            .iter()
            .map(|&i| source_key(&positives_set.names[i]).to_string())
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect(),
        validation_negative_images: va
            .negatives
            .iter()
            .map(|&i| negatives_set.names[i].clone())
            .collect(),
    };
    Ok(TrainOutcome { svm, metadata })
}

/// Window scores of a model on held-out data.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowScores {
    /// Scores of the held-out positive windows.
    pub positive: Vec<f64>,
    /// Negative windows scoring at least the floor.
    pub negative: Vec<f64>,
    /// Negative windows scanned, kept or not.
    pub negative_windows: usize,
}

impl WindowScores {
    /// The DET curve of these scores.
    pub fn det(&self) -> DetCurve {
        DetCurve::from_scores(&self.positive, &self.negative, self.negative_windows)
    }
    /// The validation figures recorded in the model file (no OpenCV comparison).
    pub fn figures(&self) -> ValidationFigures {
        let det = self.det();
        ValidationFigures {
            positive_windows: self.positive.len(),
            negative_windows: self.negative_windows,
            miss_rate_at_1e_4_fppw: det.miss_rate_at_fppw(1e-4),
            miss_rate_at_1e_3_fppw: det.miss_rate_at_fppw(1e-3),
            opencv_default_miss_rate_at_1e_4_fppw: None,
        }
    }
}

/// Scores `svm` on held-out positives (centre windows, mirrored where missing) and on every window of the
/// held-out negative images at all scales.
pub fn validate(
    features: &dyn WindowFeatures,
    positives_set: &ImageSet<'_>,
    negatives_set: &ImageSet<'_>,
    held_out: &HeldOut,
    svm: &LinearSvm,
    floor: f64,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<(WindowScores, DataCounts)> {
    let (pos, mut counts) = positives(features, positives_set, &held_out.positives, progress)?;
    let positive: Vec<f64> = (0..pos.len()).map(|i| svm.score(pos.row(i))).collect();
    progress(Progress::Stage {
        name: "validation negatives".into(),
        total: held_out.negatives.len(),
    });
    type ScanResult = std::result::Result<(Vec<f64>, usize), String>;
    let scans: Vec<ScanResult> = held_out
        .negatives
        .par_iter()
        .map(|&i| {
            let r = (negatives_set.load)(i)
                .and_then(|img| {
                    features
                        .scan(&img, svm, floor, 0)
                        .map_err(|e| e.to_string())
                })
                .map(|s| (s.hits.iter().map(|h| h.score).collect(), s.windows));
            progress(Progress::Step);
            r.map_err(|e| format!("{}: {e}", negatives_set.names[i]))
        })
        .collect();
    let mut negative = Vec::new();
    let mut negative_windows = 0;
    for s in scans {
        match s {
            Ok((sc, n)) => {
                negative.extend(sc);
                negative_windows += n;
                counts.negative_images += 1;
            }
            Err(e) => counts.skipped.push(e),
        }
    }
    Ok((
        WindowScores {
            positive,
            negative,
            negative_windows,
        },
        counts,
    ))
}

/// Bias offsets tried by [`calibrate_bias`]: −1.0 ..= +1.0 in steps of 0.1.
const OFFSETS: std::ops::RangeInclusive<i32> = -10..=10;

/// The bias offset with the best F1 of full detection (threshold 0, OpenCV grouping) on scenes made from the
/// training crops and training negatives; returns `(offset, f1)`. Ties go to the smallest shift.
#[allow(clippy::too_many_arguments)]
pub fn calibrate_bias(
    features: &dyn WindowFeatures,
    positives_set: &ImageSet<'_>,
    negatives_set: &ImageSet<'_>,
    positive_ids: &[usize],
    negative_ids: &[usize],
    svm: &LinearSvm,
    seed: u64,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<(f64, f64)> {
    use crate::hog::group_rectangles;
    use crate::metrics::ImageScore;
    use crate::scenes::{compose_scenes, SceneOptions};
    // A bounded sample keeps this to a few seconds: 60 backgrounds, 3 people each.
    let mut rng = SplitMix64::derive(seed, 4);
    let mut negs = negative_ids.to_vec();
    rng.shuffle(&mut negs);
    negs.truncate(60);
    let mut poss = positive_ids.to_vec();
    rng.shuffle(&mut poss);
    poss.truncate(180);
    let crops: Vec<Image<Rgb8>> = poss
        .iter()
        .filter_map(|&i| (positives_set.load)(i).ok())
        .collect();
    let bgs: Vec<Image<Rgb8>> = negs
        .iter()
        .filter_map(|&i| (negatives_set.load)(i).ok())
        .collect();
    if crops.is_empty() || bgs.is_empty() {
        return Ok((0.0, 0.0));
    }
    let o = SceneOptions {
        seed: rng.next_u64(),
        ..SceneOptions::default()
    };
    let scenes = compose_scenes(&bgs, &crops, features.window(), &o)?;
    progress(Progress::Stage {
        name: "calibrating bias".into(),
        total: scenes.len(),
    });
    let lowest = -(*OFFSETS.end() as f64) / 10.0;
    let raw: Vec<Result<Vec<(sunlit_core::BBox, f64)>>> = scenes
        .par_iter()
        .map(|s| {
            let r = features
                .scan(&s.image, svm, lowest, 0)
                .map(|sc| sc.hits.iter().map(|h| (h.window, h.score)).collect());
            progress(Progress::Step);
            r
        })
        .collect();
    let raw: Vec<Vec<(sunlit_core::BBox, f64)>> = raw.into_iter().collect::<Result<_>>()?;
    let mut best = (0.0f64, f64::NEG_INFINITY);
    for k in OFFSETS {
        let d = k as f64 / 10.0;
        let mut score = ImageScore::default();
        for (hits, scene) in raw.iter().zip(&scenes) {
            let shifted: Vec<_> = hits
                .iter()
                .filter(|h| h.1 + d >= 0.0)
                .map(|h| (h.0, h.1 + d))
                .collect();
            score.add_image_ignoring(
                &group_rectangles(&shifted, 2, 0.2),
                &scene.truth,
                &scene.context,
                0.5,
            );
        }
        if score.f1 > best.1 + 1e-12
            || ((score.f1 - best.1).abs() <= 1e-12 && d.abs() < best.0.abs())
        {
            best = (d, score.f1);
        }
    }
    Ok(best)
}
