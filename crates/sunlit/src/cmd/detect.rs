//! `sunlit detect IMAGE...`: HOG people detection, one JSON line per image on stdout.
//!
//! Defaults equal OpenCV's `detectMultiScale` (scale 1.05, stride 8, padding 0, hit threshold 0, groupRectangles
//! with threshold 2), so results carry over from OpenCV. Coordinates are in the input image (after undoing
//! `--upscale`). Each line also carries the image's lighting analysis (`lighting`: exposure, noise, clipped and
//! crushed shares, glare regions, condition); `--lighting auto` acts on it. An image that cannot be read is reported on stderr with its name; the others still run, and the
//! exit status is non-zero.

use anyhow::Context;
use std::path::PathBuf;
use sunlit_core::{Image, Rgb8};
use sunlit_hog::{ir_to_gray8, IrMapping};
use sunlit_hog::{DetectorSpec, Grouping};
use sunlit_io::image_io::Image8;
use sunlit_light::{AdaptiveOptions, AdaptiveResult, LightingSpec};
use sunlit_pipeline::detect::{ImageDetector, ImageRecord};
use sunlit_pipeline::draw;

use super::opts::named;
use sunlit_pipeline::LightingMode;

/// How raw hits are grouped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum GroupArg {
    /// OpenCV's groupRectangles (default).
    Opencv,
    /// OpenCV's mean-shift grouping.
    Meanshift,
    /// Greedy non-maximum suppression.
    Nms,
    /// Raw hits.
    None,
}

/// Options of `sunlit detect`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Images (PNG or JPEG; with --ir, 16-bit infrared PNGs).
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// Model: a built-in name (opencv-default, opencv-daimler) or a file (.json, .yml/.yaml/.xml, .txt).
    #[arg(long, default_value = "opencv-default")]
    pub model: String,
    /// Enlarge the image by this factor before detection (finds small, far people).
    #[arg(long, default_value_t = 1.0)]
    pub upscale: f64,
    /// SVM score a window needs.
    #[arg(long, default_value_t = 0.0)]
    pub hit_threshold: f64,
    /// Pyramid scale step.
    #[arg(long, default_value_t = 1.05)]
    pub scale: f64,
    /// Window stride in pixels (both axes).
    #[arg(long, default_value_t = 8)]
    pub stride: usize,
    /// Padding in pixels (both axes).
    #[arg(long, default_value_t = 0)]
    pub padding: usize,
    /// Grouping of raw hits.
    #[arg(long, value_enum, default_value_t = GroupArg::Opencv)]
    pub group: GroupArg,
    /// Group threshold (opencv: clusters need more than this many hits; meanshift: density) / NMS IoU.
    #[arg(long)]
    pub group_threshold: Option<f64>,
    /// Inputs are 16-bit infrared images (mapped to 8 bits by percentile stretch + gamma).
    #[arg(long)]
    pub ir: bool,
    /// Write annotated images here (windows thin, person boxes thick).
    #[arg(long)]
    pub draw: Option<PathBuf>,
    /// Lighting adaptation: `off` is the plain detector (OpenCV's results); `auto` analyses each image, denoises
    /// and tone-maps dark ones, smooths noisy ones, masks glare regions and sets the hit threshold by condition.
    /// The analysis is reported either way.
    #[arg(long, default_value_t = LightingMode::Off, value_parser = named::<LightingMode>(LightingMode::names()))]
    pub lighting: LightingMode,
    /// With --lighting auto: adaptive measures to switch off (denoise, smooth, tone, glare_mask, thresholds).
    #[arg(long, value_delimiter = ',')]
    pub without: Vec<String>,
    /// With --lighting auto: settings KEY=VALUE (see `sunlit eval --adapt`).
    #[arg(long, value_delimiter = ',')]
    pub adapt: Vec<String>,
}

fn grouping(a: &Args) -> anyhow::Result<Grouping> {
    let name = match a.group {
        GroupArg::Opencv => "opencv",
        GroupArg::Meanshift => "meanshift",
        GroupArg::Nms => "nms",
        GroupArg::None => "none",
    };
    Grouping::named(name, a.group_threshold).context("--group-threshold")
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let model = sunlit_io::model::load_model(&args.model)?;
    let spec = DetectorSpec::builder()
        .scale(args.scale)
        .win_stride(args.stride, args.stride)
        .padding(args.padding, args.padding)
        .hit_threshold(args.hit_threshold)
        .upscale(args.upscale)
        .grouping(grouping(args)?)
        .build()
        .context("detector options")?;
    let (options, lighting) = match args.lighting {
        LightingMode::Auto => super::eval_light::adaptive_settings(&args.without, &args.adapt)?,
        LightingMode::Off => (AdaptiveOptions::default(), LightingSpec::default()),
    };
    let detector = ImageDetector::new(model, spec, args.lighting, options, lighting)?;
    if let Some(d) = &args.draw {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    let mapping = IrMapping::default();
    let mut failures = 0;
    let stdout = std::io::stdout();
    for path in &args.images {
        let result = (|| -> anyhow::Result<(Image<Rgb8>, AdaptiveResult)> {
            let ctx = || path.display().to_string();
            if args.ir {
                let ir = sunlit_io::image_io::read_ir16(path)?;
                let grey = ir_to_gray8(&ir, &mapping);
                let r = detector.detect_gray(grey.view()).with_context(ctx)?;
                return Ok((grey.to_rgb(), r));
            }
            Ok(match sunlit_io::image_io::read_image8(path)? {
                Image8::Gray(grey) => {
                    let r = detector.detect_gray(grey.view()).with_context(ctx)?;
                    (grey.to_rgb(), r)
                }
                Image8::Rgb(rgb) => {
                    let r = detector.detect_rgb(rgb.view()).with_context(ctx)?;
                    (rgb, r)
                }
            })
        })();
        let (img, r) = match result {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: {e:#}");
                failures += 1;
                continue;
            }
        };
        let name = path.to_string_lossy();
        let out = ImageRecord::new(&name, img.size(), &r);
        {
            use std::io::Write;
            let mut lock = stdout.lock();
            serde_json::to_writer(&mut lock, &out)?;
            writeln!(lock)?;
        }
        if let Some(dir) = &args.draw {
            let mut canvas = img;
            for d in &r.detections {
                draw::rect(&mut canvas, &d.window, draw::YELLOW, 1);
                draw::rect(&mut canvas, &d.person, draw::GREEN, 2);
            }
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "image".into());
            sunlit_io::image_io::write_png(&dir.join(format!("{stem}.png")), &canvas)?;
        }
    }
    anyhow::ensure!(
        failures == 0,
        "{failures} of {} images could not be processed",
        args.images.len()
    );
    Ok(())
}
