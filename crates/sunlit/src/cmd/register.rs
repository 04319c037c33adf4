//! `sunlit register`: depth → colour registration (and colour → depth), upsampling, a point cloud.
//!
//! Every output path is claimed before the work starts (a missing folder for `--cloud` fails first) and the files
//! appear together at the end, so bad input (a size that disagrees with the calibration, a corrupt PNG, a broken
//! calibration, an unwritable output) leaves no partial outputs.

use anyhow::Context;
use std::path::PathBuf;
use sunlit_core::{DepthMm, Image, Rgb8};
use sunlit_io::calib::{load_calibration, load_calibration_scaled, SizeHint};
use sunlit_io::image_io::{read_depth_mm, read_ir16, read_rgb8, PngImage};
use sunlit_io::output::OutputFiles;
use sunlit_register::{RegisterSpec, Registration, Upsample};

/// Upsampling of registered depth to colour resolution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum UpsampleArg {
    /// One colour pixel per depth pixel (OpenCV registerDepth).
    None,
    Nearest,
    /// Bilinear, not across depth discontinuities.
    Bilinear,
    /// Edge-aware, guided by the colour image (needs --color).
    JointBilateral,
}

/// Options of `sunlit register`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Calibration: an iai_kinect2 folder, a Sunlit .toml or an Azure Kinect calibration.json.
    #[arg(long)]
    pub calib: PathBuf,
    /// Depth image (16-bit PNG, millimetres).
    #[arg(long)]
    pub depth: PathBuf,
    /// Colour image (8-bit PNG or JPEG).
    #[arg(long)]
    pub color: Option<PathBuf>,
    /// Infrared image (16-bit PNG) to put on the colour grid too.
    #[arg(long)]
    pub ir: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, value_enum, default_value_t = UpsampleArg::Bilinear)]
    pub upsample: UpsampleArg,
    /// Write a point cloud (.ply or .pcd; XYZRGB when --color is given).
    #[arg(long)]
    pub cloud: Option<PathBuf>,
    /// Write the point cloud as ASCII instead of binary.
    #[arg(long)]
    pub ascii: bool,
    /// Scale the calibration to the images' sizes (for images resized from the calibrated ones, same aspect
    /// ratio); without it, images of another size than the calibration's are an error.
    #[arg(long)]
    pub scale_calibration: bool,
}

/// Turbo-like false colour for depth between `near` and `far` mm (black = no depth).
fn false_color(depth: &Image<DepthMm>, near: f64, far: f64) -> Image<Rgb8> {
    let mut out = Image::<Rgb8>::new(depth.width(), depth.height());
    for (o, &d) in out.as_mut_slice().chunks_exact_mut(3).zip(depth.as_slice()) {
        if d == 0 {
            continue;
        }
        let t = ((d as f64 - near) / (far - near)).clamp(0.0, 1.0);
        // near = red, mid = green, far = blue
        let r = (1.0 - 2.0 * t).clamp(0.0, 1.0);
        let g = 1.0 - (2.0 * t - 1.0).abs();
        let b = (2.0 * t - 1.0).clamp(0.0, 1.0);
        o.copy_from_slice(&[(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8]);
    }
    out
}

fn blend(a: &Image<Rgb8>, b: &Image<Rgb8>, mask: &Image<DepthMm>) -> Image<Rgb8> {
    let mut out = a.clone();
    for ((o, bv), &m) in out
        .as_mut_slice()
        .chunks_exact_mut(3)
        .zip(b.as_slice().chunks_exact(3))
        .zip(mask.as_slice())
    {
        if m > 0 {
            for k in 0..3 {
                o[k] = ((o[k] as u16 + bv[k] as u16) / 2) as u8;
            }
        }
    }
    out
}

/// Removes the output folder on drop if this run created it and left it empty (a failed run).
struct CreatedDir<'a>(Option<&'a std::path::Path>);

impl Drop for CreatedDir<'_> {
    fn drop(&mut self) {
        if let Some(d) = self.0 {
            let _ = std::fs::remove_dir(d);
        }
    }
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    // outputs first: a bad output path fails before anything is read or computed
    let mut inputs: Vec<&std::path::Path> = vec![&args.calib, &args.depth];
    inputs.extend(args.color.as_deref());
    inputs.extend(args.ir.as_deref());
    if let Some(c) = &args.cloud {
        sunlit_io::cloud::format_for(c, args.ascii)?;
    }
    sunlit_io::output::check_outside(&args.out, &inputs)?;
    let created = !args.out.exists();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut created = CreatedDir(created.then_some(args.out.as_path()));
    let mut out = OutputFiles::new();
    let o_registered = out.add(&args.out.join("registered_depth.png"), &inputs)?;
    let o_overlay = out.add(&args.out.join("overlay.png"), &inputs)?;
    let o_color = args
        .color
        .as_ref()
        .map(|_| out.add(&args.out.join("color_on_depth.png"), &inputs))
        .transpose()?;
    let o_ir = args
        .ir
        .as_ref()
        .map(|_| out.add(&args.out.join("ir_on_color.png"), &inputs))
        .transpose()?;
    let o_cloud = args
        .cloud
        .as_ref()
        .map(|c| out.add(c, &inputs))
        .transpose()?;

    let depth = read_depth_mm(&args.depth)?;
    let color = args.color.as_deref().map(read_rgb8).transpose()?;
    let ir = args.ir.as_deref().map(read_ir16).transpose()?;
    let hint = SizeHint {
        color: color.as_ref().map(|c| c.size()),
        depth: Some(depth.size()),
    };
    let calib = if args.scale_calibration {
        load_calibration_scaled(&args.calib, hint)?
    } else {
        load_calibration(&args.calib, hint)?
    };
    let d = &calib.depth.intrinsics;
    d.check_image_size("depth image", depth.width(), depth.height())
        .with_context(|| args.depth.display().to_string())?;
    if let (Some(c), Some(p)) = (&color, &args.color) {
        calib
            .color
            .intrinsics
            .check_image_size("colour image", c.width(), c.height())
            .with_context(|| p.display().to_string())?;
    }
    if let (Some(i), Some(p)) = (&ir, &args.ir) {
        d.check_image_size("IR image", i.width(), i.height())
            .with_context(|| p.display().to_string())?;
    }
    let upsample = match args.upsample {
        UpsampleArg::None => Upsample::None,
        UpsampleArg::Nearest => Upsample::Nearest,
        UpsampleArg::Bilinear => Upsample::Bilinear,
        UpsampleArg::JointBilateral => {
            anyhow::ensure!(
                color.is_some(),
                "--upsample joint-bilateral is guided by the colour image: give --color"
            );
            Upsample::JointBilateral
        }
    };
    let mut reg = Registration::new(&calib, RegisterSpec::with_upsample(upsample))?;
    let registered = reg.depth_to_color(&depth, color.as_ref())?;
    let color_on_depth = color
        .as_ref()
        .map(|c| reg.color_on_depth(&depth, c))
        .transpose()?;
    let ir_on_color = ir
        .as_ref()
        .map(|i| reg.ir_on_color(&registered, i))
        .transpose()?;
    let cloud = args
        .cloud
        .as_ref()
        .map(|_| reg.point_cloud(&depth, color_on_depth.as_ref()))
        .transpose()?;
    // robust range for the picture: 2nd..98th percentile of registered depth
    let mut vals: Vec<u16> = registered
        .as_slice()
        .iter()
        .copied()
        .filter(|&v| v > 0)
        .collect();
    vals.sort_unstable();
    let pick = |q: f64| {
        vals.get(((vals.len() as f64 - 1.0) * q) as usize)
            .copied()
            .unwrap_or(0) as f64
    };
    let (near, far) = (pick(0.02), pick(0.98).max(pick(0.02) + 1.0));
    let overlay = {
        let fc = false_color(&registered, near, far);
        match &color {
            Some(c) => blend(c, &fc, &registered),
            None => fc,
        }
    };

    out.write(o_registered, &registered.to_png()?)?;
    out.write(o_overlay, &overlay.to_png()?)?;
    if let (Some(id), Some(c)) = (o_color, &color_on_depth) {
        out.write(id, &c.color.to_png()?)?;
    }
    if let (Some(id), Some(i)) = (o_ir, &ir_on_color) {
        out.write(id, &i.to_png()?)?;
    }
    if let (Some(id), Some(cloud), Some(path)) = (o_cloud, &cloud, &args.cloud) {
        let bytes = cloud
            .encode(sunlit_io::cloud::format_for(path, args.ascii)?)
            .with_context(|| path.display().to_string())?;
        out.write(id, &bytes)?;
    }
    out.commit()?;
    created.0 = None;
    let valid = registered.as_slice().iter().filter(|&&v| v > 0).count();
    println!(
        "registered {}x{} depth onto {}x{} colour: {} pixels with depth ({:.1}%), outputs in {}",
        depth.width(),
        depth.height(),
        registered.width(),
        registered.height(),
        valid,
        100.0 * valid as f64 / registered.len().max(1) as f64,
        args.out.display()
    );
    Ok(())
}
