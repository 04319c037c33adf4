//! `sunlit eval --simulate`: the ground truth's images under simulated light, detected with and without
//! lighting adaptation (and on an IR rendering), scored per condition in the paper's table, plus the lighting
//! analysis's confusion matrix.

use super::eval::Args;
use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;
use sunlit_core::{Detection, Image, Rgb8};
use sunlit_eval::annotations::{GroundTruth, PredBox, PredFormat, PredFrame, Predictions};
use sunlit_eval::conditions::{replicate, Confusion};
use sunlit_eval::evaluate::PredictionSet;
use sunlit_hog::{ir_to_gray8, Detector, DetectorSpec, IrMapping};
use sunlit_light::{
    render_ir, AdaptiveDetector, AdaptiveOptions, LightingCondition, LightingOptions, LightingSpec,
    SimCondition,
};
use sunlit_pipeline::LightingMode;

/// `AdaptiveOptions` with the named measures switched off and `KEY=VALUE` settings applied (keys: dark_gamma,
/// over_gamma, veil_removal, clip_penalty, min_confidence, dark_radius, smooth_noise, hit_dark, hit_normal, hit_glare,
/// hit_overexposed, dark_blotch_knee, dark_blotch_slope, dark_blotch_max), and the lighting spec with the colour
/// weights among them (color_weight_dark, color_weight_glare, color_weight_overexposed). Any other key is an error.
pub fn adaptive_settings(
    without: &[String],
    set: &[String],
) -> anyhow::Result<(AdaptiveOptions, LightingSpec)> {
    let mut o = AdaptiveOptions::default();
    let mut lo = LightingOptions::default();
    for kv in set {
        let (k, v) = kv
            .split_once('=')
            .with_context(|| format!("--adapt {kv}: expected KEY=VALUE"))?;
        let v: f64 = v
            .trim()
            .parse()
            .with_context(|| format!("--adapt {kv}: not a number"))?;
        match k.trim() {
            "dark_gamma" => o.dark_gamma = v,
            "over_gamma" => o.over_gamma = v,
            "veil_removal" => o.veil_removal = v,
            "clip_penalty" => o.clip_penalty = v,
            "min_confidence" => o.min_confidence = v,
            "dark_radius" => {
                if !(0.0..=2.0).contains(&v) || v.fract() != 0.0 {
                    bail!("--adapt dark_radius={v}: use 0 (by the noise), 1 or 2");
                }
                o.dark_radius = v as usize
            }
            "dark_noise" => lo.dark_noise = v,
            "dark_smear" => lo.dark_smear = v,
            "dark_noise_ev" => lo.dark_noise_ev = v,
            "smooth_noise" => o.smooth_noise = v,
            "hit_dark" => o.hit_offset[0] = v,
            "hit_normal" => o.hit_offset[1] = v,
            "hit_glare" => o.hit_offset[2] = v,
            "hit_overexposed" => o.hit_offset[3] = v,
            "dark_blotch_knee" => o.dark_blotch_knee = v,
            "dark_blotch_slope" => o.dark_blotch_slope = v,
            "dark_blotch_max" => o.dark_blotch_max = v,
            "overexposed_share" => lo.overexposed_share = v,
            "overexposed_median" => lo.overexposed_median = v,
            "dark_ev" => lo.dark_ev = v,
            "dark_p99" => lo.dark_p99 = v,
            "veil_p01" => lo.veil_p01 = v,
            "glare_share" => lo.glare_share = v,
            "glare_p99" => lo.glare_p99 = v,
            "color_weight_dark" => lo.color_weight_dark = v,
            "color_weight_glare" => lo.color_weight_glare = v,
            "color_weight_overexposed" => lo.color_weight_overexposed = v,
            other => bail!("--adapt {other}: unknown setting"),
        }
    }
    for w in without {
        match w.trim() {
            "denoise" => o.denoise = false,
            "smooth" => o.smooth = false,
            "tone" => o.tone = false,
            "glare_mask" | "glare-mask" => o.glare_mask = false,
            "thresholds" => o.thresholds = false,
            "" => {}
            other => {
                bail!("--without {other}: known measures are denoise, smooth, tone, glare_mask, thresholds")
            }
        }
    }
    Ok((o, LightingSpec::new(lo)?))
}

/// A row of the table: the image as read, or one simulated condition.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Light {
    Raw,
    Sim(SimCondition),
}

impl Light {
    fn name(self) -> &'static str {
        match self {
            Light::Raw => "raw",
            Light::Sim(c) => c.name(),
        }
    }
    /// The analysis's expected label (`raw` has none: real light is what it is).
    fn expected(self) -> &'static str {
        match self {
            Light::Raw => "raw",
            Light::Sim(c) => c.expected().name(),
        }
    }
}

fn conditions(names: &[String]) -> anyhow::Result<Vec<Light>> {
    let mut v = Vec::new();
    for n in names {
        match n.trim() {
            "all" => v.extend(SimCondition::ALL.map(Light::Sim)),
            "raw" => v.push(Light::Raw),
            other => v.push(Light::Sim(SimCondition::parse(other)?)),
        }
    }
    v.dedup();
    Ok(v)
}

/// Share of a person's pixels (the middle of the labelled window: 60 % of its width, 80 % of its height) with a
/// channel at 250 or more.
fn clipped_share(img: &Image<Rgb8>, window: &sunlit_core::BBox) -> f64 {
    let (cx, cy) = window.center();
    let b = sunlit_core::BBox::from_center(cx, cy, window.w * 0.6, window.h * 0.8);
    let (w, h) = img.size();
    let x0 = b.x.max(0.0) as usize;
    let y0 = b.y.max(0.0) as usize;
    let x1 = (b.right().max(0.0) as usize).min(w);
    let y1 = (b.bottom().max(0.0) as usize).min(h);
    let (mut n, mut k) = (0usize, 0usize);
    for y in y0..y1 {
        for x in x0..x1 {
            if let Some(p) = img.pixel(x, y) {
                n += 1;
                k += usize::from(p.iter().any(|&v| v >= 250));
            }
        }
    }
    if n == 0 {
        0.0
    } else {
        k as f64 / n as f64
    }
}

/// Mean and standard deviation of the luma inside `b`.
fn luma_mean_sd(img: &Image<Rgb8>, b: &sunlit_core::BBox) -> (f64, f64) {
    let (w, h) = img.size();
    let (x0, y0) = (b.x.max(0.0) as usize, b.y.max(0.0) as usize);
    let (x1, y1) = (
        (b.right().max(0.0) as usize).min(w),
        (b.bottom().max(0.0) as usize).min(h),
    );
    let (mut n, mut s, mut s2) = (0f64, 0f64, 0f64);
    for y in y0..y1 {
        for x in x0..x1 {
            if let Some(p) = img.pixel(x, y) {
                let l = 0.299 * p[0] as f64 + 0.587 * p[1] as f64 + 0.114 * p[2] as f64;
                n += 1.0;
                s += l;
                s2 += l * l;
            }
        }
    }
    if n == 0.0 {
        return (0.0, 0.0);
    }
    let m = s / n;
    (m, (s2 / n - m * m).max(0.0).sqrt())
}

/// A person more than half of whose pixels are clipped is not visible to anyone looking at the frame (the
/// light erased them): their box becomes an ignore region, so finding them is not required and not wrong.
const INVISIBLE_CLIPPED: f64 = 0.5;

fn pred_frame(frame: u64, dets: &[Detection]) -> PredFrame {
    PredFrame {
        frame: Some(frame),
        image: None,
        modality: None,
        boxes: dets
            .iter()
            .map(|d| PredBox {
                window: d.window,
                bbox: d.person,
                score: d.score,
                track_id: None,
            })
            .collect(),
        line: 0,
    }
}

/// Image-level colour + IR fusion by the measured lighting (both images share one grid here): detections found
/// by both count once (the higher score); a detection seen by one modality only is kept when that modality is
/// trusted (colour weight ≥ 0.75 for colour, always for IR) and scores at least `lone_score`.
pub fn fuse_by_weight(
    color: &[Detection],
    ir: &[Detection],
    color_weight: f64,
    lone_score: f64,
) -> Vec<Detection> {
    let mut out = Vec::new();
    let mut ir_used = vec![false; ir.len()];
    for c in color {
        let best = ir
            .iter()
            .enumerate()
            .filter(|(k, _)| !ir_used[*k])
            .map(|(k, d)| (k, d.window.iou(&c.window)))
            .filter(|(_, iou)| *iou >= 0.5)
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match best {
            Some((k, _)) => {
                ir_used[k] = true;
                let d = if ir[k].score >= c.score * color_weight {
                    ir[k]
                } else {
                    *c
                };
                out.push(d);
            }
            None if color_weight >= 0.75 && c.score >= lone_score => out.push(*c),
            None => {}
        }
    }
    for (k, d) in ir.iter().enumerate() {
        if !ir_used[k] && (d.score >= lone_score || color_weight < 0.75) {
            out.push(*d);
        }
    }
    out
}

/// Ground truth replicated per condition, the prediction sets, report texts (name, text) and one degraded
/// example image per condition.
pub type Simulated = (
    GroundTruth,
    Vec<PredictionSet>,
    Vec<(String, String)>,
    Vec<(&'static str, Image<Rgb8>)>,
);

/// Per condition and set: precision, recall and F1 (text).
pub fn condition_table(r: &sunlit_eval::evaluate::EvalReport) -> String {
    let f = |v: Option<f64>| v.map_or_else(|| "–".to_string(), |v| format!("{v:.3}"));
    let mut s = format!("\n{:<12} {:>6}", "condition", "people");
    for l in &r.labels {
        s.push_str(&format!("  {:>22}", format!("{l}: P / R / F1")));
    }
    s.push('\n');
    for row in &r.conditions {
        let people = row.counts.first().map_or(0, |c| c.tp + c.fn_);
        s.push_str(&format!("{:<12} {:>6}", row.condition, people));
        for c in &row.counts {
            s.push_str(&format!(
                "  {:>22}",
                format!("{} / {} / {}", f(c.precision()), f(c.recall()), f(c.f1()))
            ));
        }
        s.push('\n');
    }
    s
}

pub fn simulated(args: &Args, gt: &GroundTruth) -> anyhow::Result<Simulated> {
    let conds = conditions(&args.simulate)?;
    let sim_model = args.sim_model;
    let model = sunlit_io::model::load_model(&args.model)?;
    let plain = Detector::new(model.clone(), DetectorSpec::default())?;
    let (options, lighting) = adaptive_settings(&args.without, &args.adapt)?;
    let adaptive = AdaptiveDetector::new(model, DetectorSpec::default(), lighting, options)?;
    let frames: Vec<_> = gt
        .frames
        .iter()
        .take(args.limit.unwrap_or(usize::MAX))
        .cloned()
        .collect();
    let base = GroundTruth {
        frames,
        ..gt.clone()
    };
    let root = args.gt.parent().unwrap_or(Path::new("."));
    let names: Vec<&str> = conds.iter().map(|c| c.name()).collect();
    let mut out_gt = replicate(&base, &names);
    let mut invisible = vec![0usize; conds.len()];
    let n = base.frames.len();
    let mut labels: Vec<String> = args
        .lighting
        .iter()
        .map(|m| m.as_str().to_string())
        .collect();
    if args.ir {
        labels.extend(["ir".to_string(), "both".to_string()]);
    }
    let mut per: Vec<Vec<PredFrame>> = vec![Vec::new(); labels.len()];
    let mut confusion = Confusion::new(&LightingCondition::ALL.map(|c| c.name()));
    // Per row: how many frames the analysis gave each label.
    let mut analysed = vec![[0usize; 4]; conds.len()];
    let bar = ProgressBar::new((n * conds.len()) as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} {bar:30} {pos}/{len} {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message("simulated lighting");
    let mut samples = Vec::new();
    let mut csv = String::from("frame,image,simulated,analysed,mean_luminance,exposure_ev,p01,p50,p99,noise_sigma,noise_floor,noise_coarse,clipped_share,crushed_share,glare_share,glare_regions,applied\n");
    if let Some(dir) = &args.save_images {
        for c in &conds {
            let d = dir.join(c.name());
            std::fs::create_dir_all(&d)
                .with_context(|| format!("{}: cannot create folder", d.display()))?;
        }
    }
    let mut dets_csv =
        String::from("frame,image,simulated,label,x,y,w,h,score,match,clipped,luma_mean,luma_sd\n");
    let (t_adapt, t_plain) = (std::cell::Cell::new(0.0), std::cell::Cell::new(0.0));
    for (i, f) in base.frames.iter().enumerate() {
        let Some(rel) = &f.image else {
            bail!(
                "{}: frame on line {} names no image (--simulate needs Sunlit GT with `image`)",
                args.gt.display(),
                f.line
            );
        };
        let path = root.join(rel);
        let img: Image<Rgb8> = sunlit_io::image_io::read_rgb8(&path)?;
        let seed = args.seed.wrapping_mul(1_000_003).wrapping_add(i as u64);
        // People occlude a backlit sky: the labelled boxes, shrunk to the person inside a detector window.
        let subjects: Vec<sunlit_core::BBox> = f
            .boxes
            .iter()
            .map(|b| {
                let bb = b.bbox;
                sunlit_core::BBox::from_center(bb.center().0, bb.center().1, bb.w * 0.6, bb.h * 0.8)
            })
            .collect();
        let ir_dets = if args.ir {
            let ir = render_ir(&img, seed)?;
            plain.detect_gray(&ir_to_gray8(&ir, &IrMapping::default()))?
        } else {
            Vec::new()
        };
        for (ci, c) in conds.iter().enumerate() {
            let frame = (ci * n + i + 1) as u64;
            let deg = match c {
                Light::Raw => img.clone(),
                Light::Sim(c) => sim_model
                    .degrade(&img, *c, seed, &subjects)
                    .with_context(|| path.display().to_string())?,
            };
            let g = &mut out_gt.frames[ci * n + i];
            let (seen, erased): (Vec<_>, Vec<_>) = std::mem::take(&mut g.boxes)
                .into_iter()
                .partition(|b| clipped_share(&deg, &b.bbox) <= INVISIBLE_CLIPPED);
            invisible[ci] += erased.len();
            g.ignore_regions.extend(erased.iter().map(|b| b.bbox));
            g.boxes = seen;
            if i == 0 {
                samples.push((c.name(), deg.clone()));
            }
            if let Some(dir) = &args.save_images {
                let path = dir.join(c.name()).join(format!("{frame:05}.png"));
                sunlit_io::image_io::write_png(&path, &deg)?;
            }
            let t = std::time::Instant::now();
            let off = if args.lighting.contains(&sunlit_pipeline::LightingMode::Off) {
                plain.detect_rgb(&deg)?
            } else {
                Vec::new()
            };
            t_plain.set(t_plain.get() + t.elapsed().as_secs_f64());
            let t = std::time::Instant::now();
            let auto = adaptive.detect_rgb(&deg)?;
            t_adapt.set(t_adapt.get() + t.elapsed().as_secs_f64());
            confusion.add(c.expected(), auto.condition.name());
            let st = &auto.stats;
            csv.push_str(&format!(
                "{frame},{},{},{},{:.2},{:.3},{},{},{},{:.3},{:.3},{:.3},{:.4},{:.4},{:.4},{},{}\n",
                rel,
                c.name(),
                auto.condition.name(),
                st.mean_luminance,
                st.exposure_ev,
                st.p01,
                st.p50,
                st.p99,
                st.noise_sigma,
                st.noise_floor,
                st.noise_coarse,
                st.clipped_share,
                st.crushed_share,
                st.glare_share,
                st.glare_regions.len(),
                auto.applied.join("+")
            ));
            if let Some(j) = LightingCondition::ALL
                .iter()
                .position(|&l| l == auto.condition)
            {
                analysed[ci][j] += 1;
            }
            let fused = if args.ir {
                let w = lighting.weights(auto.condition).color;
                // Tuned on the training-split scenes: 0.5 (the first choice) dropped lone detections the
                // adaptive colour path finds at scores −0.3..0.5 (RESULTS.md).
                fuse_by_weight(&auto.detections, &ir_dets, w, 0.0)
            } else {
                Vec::new()
            };
            let mut outputs: Vec<(&str, &[Detection])> = Vec::new();
            for m in &args.lighting {
                let d = match m {
                    LightingMode::Off => &off,
                    LightingMode::Auto => &auto.detections,
                };
                outputs.push((m.as_str(), d));
            }
            if args.ir {
                outputs.push(("ir", &ir_dets));
                outputs.push(("both", &fused));
            }
            let g = &out_gt.frames[ci * n + i];
            for (k, (label, d)) in outputs.iter().enumerate() {
                per[k].push(pred_frame(frame, d));
                for det in *d {
                    let b = det.window;
                    // A rough label for looking at detections (the scoring itself matches one to one).
                    let kind = if g.boxes.iter().any(|t| t.bbox.iou(&b) >= 0.5) {
                        "person"
                    } else if g
                        .ignore_regions
                        .iter()
                        .any(|r| b.intersection_over_area(r) >= 0.5)
                    {
                        "ignore"
                    } else {
                        "background"
                    };
                    let (m, sd) = luma_mean_sd(&deg, &b);
                    dets_csv.push_str(&format!(
                        "{frame},{rel},{},{label},{:.1},{:.1},{:.1},{:.1},{:.4},{kind},{:.3},{m:.1},{sd:.1}\n",
                        c.name(),
                        b.x,
                        b.y,
                        b.w,
                        b.h,
                        det.score,
                        clipped_share(&deg, &b),
                    ));
                }
            }
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    let sets = labels
        .iter()
        .zip(per)
        .map(|(l, frames)| {
            PredictionSet::new(
                l.clone(),
                Predictions {
                    format: PredFormat::Detect,
                    frames,
                    warnings: Vec::new(),
                },
            )
        })
        .collect();
    let mut text = format!(
        "\ndegradation model {} ({:?}); people more than {:.0} % clipped, not visible, ignored: {}\n",
        sim_model.name(),
        sim_model,
        100.0 * INVISIBLE_CLIPPED,
        conds
            .iter()
            .zip(&invisible)
            .map(|(c, k)| format!("{} {k}", c.name()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    text.push_str(&format!(
        "lighting analysis on the simulated frames (expected label per condition: {}):\n{}",
        conds
            .iter()
            .map(|c| format!("{}→{}", c.name(), c.expected()))
            .collect::<Vec<_>>()
            .join(", "),
        confusion.table()
    ));
    for (c, m) in conds.iter().zip(&analysed) {
        let row: Vec<String> = LightingCondition::ALL
            .iter()
            .zip(m)
            .map(|(l, k)| format!("{} {k}", l.name()))
            .collect();
        text.push_str(&format!("  {:<12} {}\n", c.name(), row.join(", ")));
    }
    text.push_str(&format!(
        "detection wall time per frame: plain {:.1} ms, adaptive (analysis + adaptation + detection) {:.1} ms\n",
        1e3 * t_plain.get() / (n * conds.len()).max(1) as f64,
        1e3 * t_adapt.get() / (n * conds.len()).max(1) as f64
    ));
    let extra = vec![
        ("lighting.txt".to_string(), text),
        ("lighting.csv".to_string(), csv),
        ("detections.csv".to_string(), dets_csv),
    ];
    Ok((out_gt, sets, extra, samples))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn det(x: f64, score: f64) -> Detection {
        let b = sunlit_core::BBox::new(x, 0.0, 64.0, 128.0);
        Detection {
            window: b,
            person: b,
            score,
        }
    }

    #[test]
    fn fusion_follows_the_colour_weight() {
        let color = [det(0.0, 1.0), det(200.0, 0.9)];
        let ir = [det(2.0, 0.8), det(400.0, 0.7)];
        // Trusted colour: the shared person once, plus each lone detection.
        let all = fuse_by_weight(&color, &ir, 1.0, 0.5);
        assert_eq!(all.len(), 3);
        // Untrusted colour (dark): IR alone, whatever colour says.
        let dark = fuse_by_weight(&color, &ir, 0.0, 0.5);
        assert_eq!(dark.len(), 2);
        assert!(dark.iter().all(|d| d.window.x != 200.0));
        // Weak lone detections are dropped when both modalities are trusted, below `lone_score`.
        assert_eq!(fuse_by_weight(&[det(0.0, 0.2)], &[], 1.0, 0.5).len(), 0);
        assert_eq!(fuse_by_weight(&[det(0.0, 0.2)], &[], 1.0, 0.0).len(), 1);
    }

    #[test]
    fn people_the_light_clipped_to_white_are_not_visible() {
        let mut img = Image::<Rgb8>::filled(200, 200, 90);
        let person = sunlit_core::BBox::new(20.0, 20.0, 64.0, 128.0);
        assert_eq!(clipped_share(&img, &person), 0.0);
        // White over the top 60 % of the person (the middle 60 % x 80 % of the window is what counts).
        for y in 0..97 {
            img.row_mut(y).unwrap()[..120 * 3].fill(255);
        }
        let s = clipped_share(&img, &person);
        assert!(s > INVISIBLE_CLIPPED && s < 1.0, "{s}");
        assert_eq!(
            clipped_share(&img, &sunlit_core::BBox::new(500.0, 0.0, 10.0, 10.0)),
            0.0
        );
        let (m, sd) = luma_mean_sd(
            &Image::filled(10, 10, 40),
            &sunlit_core::BBox::new(2.0, 2.0, 6.0, 6.0),
        );
        assert!((m - 40.0).abs() < 1e-9 && sd < 1e-6, "{m} {sd}");
        // a box outside the image has no pixels to measure
        assert_eq!(
            luma_mean_sd(&Image::filled(10, 10, 40), &person),
            (0.0, 0.0)
        );
    }

    #[test]
    fn measures_switch_off_by_name_and_settings_parse() {
        let (o, l) = adaptive_settings(
            &["denoise".into()],
            &["hit_dark=-0.2".into(), "color_weight_dark=0".into()],
        )
        .unwrap();
        assert!(!o.denoise && o.tone);
        assert_eq!(o.hit_offset[0], -0.2);
        assert_eq!(l.options().color_weight_dark, 0.0);
        assert!(adaptive_settings(&[], &["color_weight_darkk=1".into()]).is_err());
        assert!(adaptive_settings(&[], &["color_weight_glare=2".into()]).is_err());
        assert!(adaptive_settings(&["magic".into()], &[]).is_err());
        assert!(adaptive_settings(&[], &["dark_gamma".into()]).is_err());
        assert!(adaptive_settings(&[], &["hit_dark=x".into()]).is_err());
        assert!(adaptive_settings(&[], &["dark_radius=1.5".into()]).is_err());
        let (o, l) =
            adaptive_settings(&[], &["dark_radius=1".into(), "dark_smear=3".into()]).unwrap();
        assert_eq!((o.dark_radius, l.options().dark_smear), (1, 3.0));
        assert!(conditions(&["all".into()]).unwrap().len() == 7);
        assert!(conditions(&["fog".into()]).is_err());
    }
}
