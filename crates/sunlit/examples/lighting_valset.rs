//! Builds the lighting validation set: held-out INRIA person crops pasted into held-out person-free photos at
//! known places (`sunlit_train::scenes::compose_scenes`), written as PNGs plus Sunlit GT JSON lines whose boxes
//! are the 64x128 detector windows (score with `--match window`). Each pasted crop is also an ignore region: its
//! context holds unlabelled people (see `sunlit_train::scenes`), so detections inside it are neither right nor wrong.
//!
//! The held-out side is the split `sunlit train` uses with the same `--seed` and `--validation` (by source image),
//! so a model trained with those settings has seen none of these crops or backgrounds.
//!
//! ```sh
//! cargo run --release --example lighting_valset -- \
//!     --pos /work/shared/data/inria-person/pos --neg /work/shared/data/negatives/images --out target/lighting-val
//! sunlit eval --gt target/lighting-val/gt.jsonl --simulate all --match window
//! ```
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};
use sunlit_core::{Image, Rgb8};
use sunlit_train::scenes::{compose_scenes, SceneOptions};
use sunlit_train::train::split_sets;

fn images(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            matches!(
                p.extension()
                    .and_then(|e| e.to_str())
                    .map(str::to_ascii_lowercase)
                    .as_deref(),
                Some("png" | "jpg" | "jpeg")
            )
        })
        .collect();
    v.sort();
    if v.is_empty() {
        bail!("no images in {}", dir.display());
    }
    Ok(v)
}

fn name(p: &Path) -> String {
    p.file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let (mut pos, mut neg, mut out) = (None, None, None);
    let (mut seed, mut passes, mut people) = (0u64, 2usize, 3usize);
    // `held-out` (default): the evaluation set. `train`: scenes from the training side, to tune settings on
    // crops and backgrounds that the evaluation never shows.
    let mut split = String::from("held-out");
    while let Some(a) = args.next() {
        let mut val = || args.next().with_context(|| format!("{a} needs a value"));
        match a.as_str() {
            "--pos" => pos = Some(PathBuf::from(val()?)),
            "--neg" => neg = Some(PathBuf::from(val()?)),
            "--out" => out = Some(PathBuf::from(val()?)),
            "--seed" => seed = val()?.parse()?,
            "--passes" => passes = val()?.parse()?,
            "--people" => people = val()?.parse()?,
            "--split" => split = val()?,
            other => {
                bail!("unknown argument {other} (--pos --neg --out [--seed --passes --people --split])")
            }
        }
    }
    let (pos, neg, out) = (
        pos.context("--pos DIR")?,
        neg.context("--neg DIR")?,
        out.context("--out DIR")?,
    );
    let (pos, neg) = (images(&pos)?, images(&neg)?);
    let pn: Vec<String> = pos.iter().map(|p| name(p)).collect();
    let nn: Vec<String> = neg.iter().map(|p| name(p)).collect();
    let (train, held) = split_sets(&pn, &nn, 0.2, seed)?;
    let held = match split.as_str() {
        "held-out" => held,
        "train" => train,
        other => bail!("--split {other}: use held-out or train"),
    };
    let read = |p: &Path| -> anyhow::Result<Image<Rgb8>> { Ok(sunlit_io::image_io::read_rgb8(p)?) };
    let crops: Vec<Image<Rgb8>> = held
        .positives
        .iter()
        .map(|&i| read(&pos[i]))
        .collect::<Result<_, _>>()?;
    let bgs: Vec<Image<Rgb8>> = held
        .negatives
        .iter()
        .map(|&i| read(&neg[i]))
        .collect::<Result<_, _>>()?;
    std::fs::create_dir_all(out.join("images"))?;
    let mut gt = String::new();
    let mut frame = 0;
    for pass in 0..passes {
        let o = SceneOptions {
            people_per_image: people,
            seed: seed.wrapping_add(pass as u64 * 1000),
            ..SceneOptions::default()
        };
        for s in compose_scenes(&bgs, &crops, (64, 128), &o)? {
            frame += 1;
            let file = format!("images/scene_{frame:04}.png");
            sunlit_io::image_io::write_png(&out.join(&file), &s.image)?;
            let boxes: Vec<serde_json::Value> = s
                .truth
                .iter()
                .map(|b| serde_json::json!({"box": [b.x, b.y, b.w, b.h]}))
                .collect();
            let ignore: Vec<[f64; 4]> = s.context.iter().map(|b| [b.x, b.y, b.w, b.h]).collect();
            gt.push_str(
                &serde_json::json!({"frame": frame, "image": file, "boxes": boxes,
                    "ignore_regions": ignore})
                .to_string(),
            );
            gt.push('\n');
        }
    }
    sunlit_io::image_io::write_atomic(&out.join("gt.jsonl"), gt.as_bytes())?;
    eprintln!(
        "{frame} images from {} held-out crops and {} held-out backgrounds in {}",
        crops.len(),
        bgs.len(),
        out.display()
    );
    Ok(())
}
