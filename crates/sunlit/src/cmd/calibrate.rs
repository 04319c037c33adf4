//! `sunlit calibrate intrinsics|stereo|depth`: board images in; calibration files, a Markdown + JSON report and a
//! picture per image (detected corners in green, reprojected ones in red) out.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde_json::json;
use sunlit_calib::{
    calibrate_intrinsics, calibrate_stereo, depth_offset, find_chessboard, find_circle_grid,
    initial_intrinsics, BoardKind, BoardSpec, CameraGuess, ChessSpec, CircleSpec, DistortionModel,
    IntrinsicsCalibration, IntrinsicsOptions, IntrinsicsSpec, LensDistortion, StereoOptions,
    StereoSpec,
};
use sunlit_camera::formats::{iai, opencv, sunlit as sunlit_toml};
use sunlit_camera::{CameraModel, RgbdCalibration};
use sunlit_core::{Gray8, Image, Rgb8};
use sunlit_io::image_io;

/// Options of `sunlit calibrate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

#[derive(clap::Subcommand, Debug)]
pub enum What {
    /// One camera's intrinsics and distortion (Zhang + Levenberg–Marquardt).
    Intrinsics(IntrinsicsArgs),
    /// IR (depth camera) ↔ colour extrinsics from synchronised pairs, both cameras refined jointly.
    Stereo(StereoArgs),
    /// The depth shift (iai_kinect2's depthShift) from IR board images and the depth images taken with them.
    Depth(DepthArgs),
}

#[derive(clap::Args, Debug, Clone)]
pub struct BoardArgs {
    /// Inner corners (chessboard) or circles, COLSxROWS (OpenCV's patternSize), e.g. 9x6.
    #[arg(long, default_value = "9x6")]
    pub board: String,
    /// chess, circles (symmetric grid) or acircles (OpenCV's asymmetric grid).
    #[arg(long, default_value = "chess")]
    pub pattern: String,
    /// Square size (chessboard) or circle spacing, metres.
    #[arg(long, default_value_t = 0.025)]
    pub square: f64,
    /// cornerSubPix half window in pixels (11 = OpenCV samples' (11, 11)).
    #[arg(long, default_value_t = 11)]
    pub subpix_window: usize,
}

/// OpenCV's calibrateCamera / stereoCalibrate flags (`CALIB_*` of the same names).
#[derive(clap::Args, Debug, Clone)]
pub struct FlagArgs {
    /// Rational radial model (1 + k1 r² + k2 r⁴ + k3 r⁶) / (1 + k4 r² + k5 r⁴ + k6 r⁶) (CALIB_RATIONAL_MODEL). The
    /// exact coefficients go to opencv_calibration.yml; Sunlit's own files get the nearest k1, k2, p1, p2, k3
    /// (its worst pixel error is in the report).
    #[arg(long)]
    pub rational: bool,
    /// Keep fx / fy at its initial value: 1, or the initial guess's with --opencv-init.
    #[arg(long)]
    pub fix_aspect_ratio: bool,
    /// Keep the principal point at the image centre.
    #[arg(long)]
    pub fix_principal_point: bool,
    /// p1 = p2 = 0.
    #[arg(long)]
    pub zero_tangential: bool,
    /// Keep these radial coefficients at their initial value (0), e.g. --fix-k 3,4,5 (k4..k6 need --rational).
    #[arg(long, value_delimiter = ',', value_name = "N,...")]
    pub fix_k: Vec<u8>,
    /// k3 = 0 (same as --fix-k 3).
    #[arg(long)]
    pub fix_k3: bool,
    /// Start from OpenCV's initCameraMatrix2D (principal point at the centre, focal lengths from the boards'
    /// vanishing points) instead of Zhang's closed form / each camera's own calibration (CALIB_USE_INTRINSIC_GUESS
    /// as OpenCV's stereo_calib sample uses it).
    #[arg(long)]
    pub opencv_init: bool,
}

#[derive(clap::Args, Debug)]
pub struct IntrinsicsArgs {
    #[command(flatten)]
    pub board: BoardArgs,
    #[command(flatten)]
    pub flags: FlagArgs,
    /// The images are 16-bit IR (contrast-stretched before detection); the camera file is calib_ir.yaml.
    #[arg(long)]
    pub ir: bool,
    /// Output folder (calibration files, report.md, report.json, views/*.png).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Board images.
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct StereoArgs {
    #[command(flatten)]
    pub board: BoardArgs,
    #[command(flatten)]
    pub flags: FlagArgs,
    /// Keep each camera's own intrinsics and refine only the poses.
    #[arg(long)]
    pub fix_intrinsics: bool,
    /// Both cameras share fx and fy (CALIB_SAME_FOCAL_LENGTH).
    #[arg(long)]
    pub same_focal_length: bool,
    /// The depth camera's images (16-bit IR PNG, or 8-bit), in pair order.
    #[arg(long, num_args = 1.., required = true)]
    pub ir: Vec<PathBuf>,
    /// The colour images, in the same order.
    #[arg(long, num_args = 1.., required = true)]
    pub color: Vec<PathBuf>,
    /// The "IR" images are 8-bit colour/grey photos (e.g. a plain stereo pair): no IR contrast stretch.
    #[arg(long)]
    pub ir_is_8bit: bool,
    #[arg(long, short)]
    pub out: PathBuf,
}

#[derive(clap::Args, Debug)]
pub struct DepthArgs {
    #[command(flatten)]
    pub board: BoardArgs,
    /// The IR camera (iai_kinect2 calib_ir.yaml, e.g. from `sunlit calibrate stereo`).
    #[arg(long)]
    pub ir_calib: PathBuf,
    /// IR board images (16-bit PNG).
    #[arg(long, num_args = 1.., required = true)]
    pub ir: Vec<PathBuf>,
    /// Depth images (16-bit PNG, mm), in the same order.
    #[arg(long, num_args = 1.., required = true)]
    pub depth: Vec<PathBuf>,
    /// Width of the distance bins of the error report, metres.
    #[arg(long, default_value_t = 0.25)]
    pub bin: f64,
    #[arg(long, short)]
    pub out: PathBuf,
}

pub fn run(args: &Args) -> Result<()> {
    match &args.what {
        What::Intrinsics(a) => run_intrinsics(a),
        What::Stereo(a) => run_stereo(a),
        What::Depth(a) => run_depth(a),
    }
}

/// The configured board detector.
enum Detector {
    Chess(ChessSpec),
    Circles(CircleSpec),
}

impl Detector {
    fn board(&self) -> &BoardSpec {
        match self {
            Detector::Chess(s) => s.board(),
            Detector::Circles(s) => s.board(),
        }
    }
    fn find(&self, img: &Image<Gray8>) -> sunlit_calib::Result<Vec<[f64; 2]>> {
        match self {
            Detector::Chess(s) => find_chessboard(img, s),
            Detector::Circles(s) => find_circle_grid(img, s),
        }
    }
}

fn board_spec(b: &BoardArgs) -> Result<Detector> {
    let (c, r) = b
        .board
        .split_once(['x', 'X'])
        .context("--board must be COLSxROWS, e.g. 9x6")?;
    let cols: usize = c
        .trim()
        .parse()
        .context("--board: columns must be a number")?;
    let rows: usize = r.trim().parse().context("--board: rows must be a number")?;
    let kind = match b.pattern.as_str() {
        "chess" => BoardKind::Chessboard,
        "circles" => BoardKind::SymmetricCircles,
        "acircles" => BoardKind::AsymmetricCircles,
        other => bail!("--pattern {other:?}: use chess, circles or acircles"),
    };
    let board = BoardSpec::new(kind, cols, rows, b.square)?;
    Ok(match kind {
        BoardKind::Chessboard => Detector::Chess(ChessSpec::new(board, b.subpix_window)?),
        _ => Detector::Circles(CircleSpec::new(board)?),
    })
}

fn intrinsics_spec(f: &FlagArgs) -> Result<IntrinsicsSpec> {
    let mut fix_k = [false; 6];
    for &k in &f.fix_k {
        if !(1..=6).contains(&k) {
            bail!("--fix-k {k}: radial coefficients are k1..k6");
        }
        fix_k[usize::from(k) - 1] = true;
    }
    fix_k[2] |= f.fix_k3;
    Ok(IntrinsicsSpec::new(IntrinsicsOptions {
        model: if f.rational {
            DistortionModel::Rational
        } else {
            DistortionModel::Polynomial
        },
        fix_aspect_ratio: f.fix_aspect_ratio,
        fix_principal_point: f.fix_principal_point,
        zero_tangential: f.zero_tangential,
        fix_k,
        ..Default::default()
    })?)
}

/// `spec`, starting from initCameraMatrix2D when `--opencv-init` is given.
fn with_init(
    spec: IntrinsicsSpec,
    f: &FlagArgs,
    board: &BoardSpec,
    views: &[Vec<[f64; 2]>],
    size: (usize, usize),
) -> Result<IntrinsicsSpec> {
    if !f.opencv_init {
        return Ok(spec);
    }
    let k = initial_intrinsics(board, views, size.0, size.1, None)?;
    Ok(spec.with_guess(CameraGuess {
        intrinsics: k,
        distortion: LensDistortion::default(),
    })?)
}

/// Loads an image for detection: 16-bit IR is stretched (1st..99th percentile), anything else is read as grey.
fn load_gray(path: &Path, ir: bool) -> Result<Image<Gray8>> {
    if ir {
        if let Ok(img) = image_io::read_ir16(path) {
            // boards want a linear stretch (gamma 1), unlike the detector's default gamma 0.5
            let stretch = sunlit_hog::IrMapping::new(
                sunlit_hog::IrRange::Percentile {
                    low: 1.0,
                    high: 99.0,
                },
                1.0,
                true,
            )?;
            return Ok(sunlit_hog::ir_to_gray8(&img, &stretch));
        }
    }
    Ok(image_io::read_gray8(path)?)
}

struct Detection {
    path: PathBuf,
    gray: Image<Gray8>,
    corners: std::result::Result<Vec<[f64; 2]>, String>,
}

fn detect_all(paths: &[PathBuf], ir: bool, spec: &Detector, what: &str) -> Result<Vec<Detection>> {
    use rayon::prelude::*;
    let bar = indicatif::ProgressBar::new(paths.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(format!("detecting boards ({what})"));
    let out: Result<Vec<Detection>> = paths
        .par_iter()
        .map(|p| {
            let gray = load_gray(p, ir)?;
            let corners = spec.find(&gray).map_err(|e| e.to_string());
            bar.inc(1);
            Ok(Detection {
                path: p.clone(),
                gray,
                corners,
            })
        })
        .collect();
    bar.finish_and_clear();
    out
}

fn check_sizes(dets: &[Detection], what: &str) -> Result<(usize, usize)> {
    let first = dets.first().context("no images given")?;
    let size = first.gray.size();
    for d in dets {
        if d.gray.size() != size {
            bail!(
                "{what}: {} is {}x{} but {} is {}x{}; all images of one camera must have the same size",
                d.path.display(),
                d.gray.width(),
                d.gray.height(),
                first.path.display(),
                size.0,
                size.1
            );
        }
    }
    Ok(size)
}

fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

fn write(path: &Path, text: &str) -> Result<()> {
    image_io::write_atomic(path, text.as_bytes())?;
    Ok(())
}

fn run_intrinsics(a: &IntrinsicsArgs) -> Result<()> {
    let spec = board_spec(&a.board)?;
    let ispec = intrinsics_spec(&a.flags)?;
    let dets = detect_all(&a.images, a.ir, &spec, "camera")?;
    let size = check_sizes(&dets, "images")?;
    let found: Vec<&Detection> = dets.iter().filter(|d| d.corners.is_ok()).collect();
    if found.is_empty() {
        bail!(
            "no {}x{} board found in any of the {} images; check --board (inner corners, not squares) and capture \
             the whole board, sharp and evenly lit",
            spec.board().cols,
            spec.board().rows,
            dets.len()
        );
    }
    let views: Vec<Vec<[f64; 2]>> = found
        .iter()
        .filter_map(|d| d.corners.clone().ok())
        .collect();
    let ispec = with_init(ispec, &a.flags, spec.board(), &views, size)?;
    let calib =
        calibrate_intrinsics(spec.board(), &views, size.0, size.1, &ispec).with_context(|| {
            format!(
                "calibrating from {} of {} images with a board",
                found.len(),
                dets.len()
            )
        })?;
    std::fs::create_dir_all(a.out.join("views"))
        .with_context(|| format!("creating {}", a.out.display()))?;
    let role = if a.ir {
        "calib_ir.yaml"
    } else {
        "calib_color.yaml"
    };
    write(&a.out.join(role), &iai::write_calib_camera(&calib.camera))?;
    write(
        &a.out.join("camera.toml"),
        &sunlit_toml::write_camera_toml(&calib.camera),
    )?;
    write(
        &a.out.join("opencv_calibration.yml"),
        &opencv_yaml(vec![
            ("camera_matrix", k_mat(&calib)?),
            ("distortion_coefficients", d_mat(&calib)?),
        ]),
    )?;
    let per_image = views_report(&dets, &calib, &a.out, "")?;
    let report = json!({
        "command": "intrinsics",
        "board": board_json(spec.board()),
        "images": dets.len(),
        "used": found.len(),
        "camera": camera_json(&calib),
        "std_dev": calib.std_dev,
        "rms_px": calib.rms_px,
        "iterations": calib.iterations,
        "per_image": per_image,
    });
    write(
        &a.out.join("report.json"),
        &serde_json::to_string_pretty(&report)?,
    )?;
    let md = format!(
        "# Intrinsics calibration\n\n{} of {} images with a {}x{} board; RMS reprojection error **{:.4} px**.\n\n{}\n\
         ## Per image\n\n{}",
        found.len(),
        dets.len(),
        spec.board().cols,
        spec.board().rows,
        calib.rms_px,
        camera_md(&calib),
        views_md(&per_image)
    );
    write(&a.out.join("report.md"), &md)?;
    println!(
        "{} of {} boards found; fx {:.3} fy {:.3} cx {:.3} cy {:.3}, RMS {:.4} px; wrote {} and report.md",
        found.len(),
        dets.len(),
        calib.camera.intrinsics.fx,
        calib.camera.intrinsics.fy,
        calib.camera.intrinsics.cx,
        calib.camera.intrinsics.cy,
        calib.rms_px,
        a.out.join(role).display()
    );
    Ok(())
}

fn run_stereo(a: &StereoArgs) -> Result<()> {
    if a.ir.len() != a.color.len() {
        bail!(
            "{} IR images but {} colour images: give one colour image per IR image, taken at the same moment",
            a.ir.len(),
            a.color.len()
        );
    }
    let spec = board_spec(&a.board)?;
    let ispec = intrinsics_spec(&a.flags)?;
    let ir = detect_all(&a.ir, !a.ir_is_8bit, &spec, "IR")?;
    let color = detect_all(&a.color, false, &spec, "colour")?;
    let size_ir = check_sizes(&ir, "IR images")?;
    let size_color = check_sizes(&color, "colour images")?;
    let pairs: Vec<usize> = (0..ir.len())
        .filter(|&i| ir[i].corners.is_ok() && color[i].corners.is_ok())
        .collect();
    if pairs.is_empty() {
        bail!(
            "no pair has the board in both images ({} IR, {} colour boards found); capture the board where both \
             cameras see all of it",
            ir.iter().filter(|d| d.corners.is_ok()).count(),
            color.iter().filter(|d| d.corners.is_ok()).count()
        );
    }
    let va: Vec<Vec<[f64; 2]>> = pairs
        .iter()
        .filter_map(|&i| ir[i].corners.clone().ok())
        .collect();
    let vb: Vec<Vec<[f64; 2]>> = pairs
        .iter()
        .filter_map(|&i| color[i].corners.clone().ok())
        .collect();
    let sspec = StereoSpec::new(StereoOptions {
        a: with_init(ispec, &a.flags, spec.board(), &va, size_ir)?,
        b: with_init(ispec, &a.flags, spec.board(), &vb, size_color)?,
        fix_intrinsics: a.fix_intrinsics,
        same_focal_length: a.same_focal_length,
    })?;
    let s = calibrate_stereo(spec.board(), &va, &vb, size_ir, size_color, &sspec).with_context(
        || {
            format!(
                "stereo calibration from {} of {} pairs",
                pairs.len(),
                ir.len()
            )
        },
    )?;
    std::fs::create_dir_all(a.out.join("views"))
        .with_context(|| format!("creating {}", a.out.display()))?;
    let rig = RgbdCalibration {
        color: s.b.camera,
        depth: s.a.camera,
        color_from_depth: s.b_from_a,
        depth_shift_mm: 0.0,
    };
    write(
        &a.out.join("calib_ir.yaml"),
        &iai::write_calib_camera(&rig.depth),
    )?;
    write(
        &a.out.join("calib_color.yaml"),
        &iai::write_calib_camera(&rig.color),
    )?;
    write(
        &a.out.join("calib_pose.yaml"),
        &iai::write_calib_pose_full(&rig),
    )?;
    write(
        &a.out.join("calibration.toml"),
        &sunlit_toml::write_rgbd_toml(&rig),
    )?;
    let r = s.b_from_a.rotation();
    let t = s.b_from_a.translation();
    write(
        &a.out.join("opencv_calibration.yml"),
        &opencv_yaml(vec![
            ("M1", k_mat(&s.a)?),
            ("D1", d_mat(&s.a)?),
            ("M2", k_mat(&s.b)?),
            ("D2", d_mat(&s.b)?),
            ("R", fs_mat(3, 3, r.iter().flatten().copied().collect())?),
            ("T", fs_mat(3, 1, t.to_vec())?),
        ]),
    )?;
    // Only the used pairs have fits; keep the per-image lists aligned with them.
    let ir_used: Vec<&Detection> = pairs.iter().map(|&i| &ir[i]).collect();
    let color_used: Vec<&Detection> = pairs.iter().map(|&i| &color[i]).collect();
    let ir_rep = views_report_refs(&ir, &ir_used, &s.a, &a.out, "ir_")?;
    let color_rep = views_report_refs(&color, &color_used, &s.b, &a.out, "color_")?;
    let t = s.b_from_a.translation();
    let report = json!({
        "command": "stereo",
        "board": board_json(spec.board()),
        "pairs": ir.len(),
        "used_pairs": pairs.len(),
        "ir": { "camera": camera_json(&s.a), "std_dev": s.a.std_dev, "rms_px": s.a.rms_px, "per_image": ir_rep },
        "color": { "camera": camera_json(&s.b), "std_dev": s.b.std_dev, "rms_px": s.b.rms_px, "per_image": color_rep },
        "color_from_depth": { "rotation": s.b_from_a.rotation(), "translation_m": t, "std_dev_rodrigues_rad_translation_m": s.b_from_a_std },
        "baseline_m": s.baseline_m(),
        "rms_px": s.rms_px,
    });
    write(
        &a.out.join("report.json"),
        &serde_json::to_string_pretty(&report)?,
    )?;
    let md = format!(
        "# Stereo calibration (IR → colour)\n\n{} of {} pairs used; RMS **{:.4} px**; baseline **{:.5} m**; \
         T = ({:.5}, {:.5}, {:.5}) m (σ {:.5}, {:.5}, {:.5}).\n\n## IR camera\n\n{}\n## Colour camera\n\n{}\n\
         ## IR images\n\n{}\n## Colour images\n\n{}",
        pairs.len(),
        ir.len(),
        s.rms_px,
        s.baseline_m(),
        t[0],
        t[1],
        t[2],
        s.b_from_a_std[3],
        s.b_from_a_std[4],
        s.b_from_a_std[5],
        camera_md(&s.a),
        camera_md(&s.b),
        views_md(&ir_rep),
        views_md(&color_rep)
    );
    write(&a.out.join("report.md"), &md)?;
    println!(
        "{} of {} pairs used; baseline {:.5} m, RMS {:.4} px; wrote calib_ir/color/pose.yaml, calibration.toml and \
         report.md to {}",
        pairs.len(),
        ir.len(),
        s.baseline_m(),
        s.rms_px,
        a.out.display()
    );
    Ok(())
}

fn run_depth(a: &DepthArgs) -> Result<()> {
    if a.ir.len() != a.depth.len() {
        bail!(
            "{} IR images but {} depth images: give the depth image taken with each IR image",
            a.ir.len(),
            a.depth.len()
        );
    }
    let spec = board_spec(&a.board)?;
    let dets = detect_all(&a.ir, true, &spec, "IR")?;
    let size = check_sizes(&dets, "IR images")?;
    let text = std::fs::read_to_string(&a.ir_calib)
        .with_context(|| format!("reading {}", a.ir_calib.display()))?;
    let ir_cam = iai::parse_calib_camera(&text, "calib_ir.yaml", size)
        .with_context(|| format!("parsing {}", a.ir_calib.display()))?;
    let mut poses = Vec::new();
    let mut depths = Vec::new();
    let mut names = Vec::new();
    for (d, dp) in dets.iter().zip(&a.depth) {
        let Ok(c) = &d.corners else { continue };
        let pose = board_pose(&ir_cam, spec.board(), c)
            .with_context(|| format!("board pose in {}", d.path.display()))?;
        let depth = image_io::read_depth_mm(dp)?;
        poses.push(pose);
        depths.push(depth);
        names.push(file_name(&d.path));
    }
    if poses.is_empty() {
        bail!("no board found in any of the {} IR images; capture the board where the IR camera sees all of it", dets.len());
    }
    let views: Vec<_> = poses.iter().copied().zip(depths.iter()).collect();
    let rep = depth_offset(&ir_cam, spec.board(), &views, a.bin)?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    write(
        &a.out.join("calib_depth.yaml"),
        &iai::write_calib_depth(rep.depth_shift_mm),
    )?;
    let report = json!({ "command": "depth", "images": names, "result": rep });
    write(
        &a.out.join("report.json"),
        &serde_json::to_string_pretty(&report)?,
    )?;
    let mut md = format!(
        "# Depth offset\n\n{} views, {} board pixels: depthShift **{:.2} mm**; RMS error {:.2} mm before, {:.2} mm \
         after.\n\n| distance (m) | pixels | mean error (mm) | std (mm) |\n|---|---|---|---|\n",
        names.len(),
        rep.samples,
        rep.depth_shift_mm,
        rep.rms_before_mm,
        rep.rms_after_mm
    );
    for b in &rep.bins {
        md += &format!(
            "| {:.2}–{:.2} | {} | {:.2} | {:.2} |\n",
            b.from_m, b.to_m, b.count, b.mean_error_mm, b.std_mm
        );
    }
    write(&a.out.join("report.md"), &md)?;
    println!(
        "depthShift {:.2} mm from {} views; wrote {}",
        rep.depth_shift_mm,
        names.len(),
        a.out.join("calib_depth.yaml").display()
    );
    Ok(())
}

/// The board pose in a calibrated camera: a one-view calibration with every intrinsic held, i.e. PnP by LM.
fn board_pose(
    cam: &CameraModel,
    board: &BoardSpec,
    corners: &[[f64; 2]],
) -> Result<sunlit_camera::RigidTransform> {
    Ok(sunlit_calib::board_pose(cam, board, corners)?)
}

fn board_json(b: &BoardSpec) -> serde_json::Value {
    json!({ "cols": b.cols, "rows": b.rows, "square_m": b.spacing_m })
}

fn camera_json(c: &IntrinsicsCalibration) -> serde_json::Value {
    let k = &c.camera.intrinsics;
    json!({
        "width": k.width, "height": k.height, "fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy,
        "distortion_k1_k2_p1_p2_k3": c.camera.distortion.coeffs(),
        "opencv_distortion_k1_k2_p1_p2_k3_k4_k5_k6": c.distortion.opencv_coeffs(),
        "polynomial_fit_max_px": c.polynomial_fit_px,
    })
}

fn fs_mat(rows: usize, cols: usize, data: Vec<f64>) -> Result<opencv::FsNode> {
    Ok(opencv::FsNode::Mat(opencv::FsMat::new(rows, cols, data)?))
}

fn k_mat(c: &IntrinsicsCalibration) -> Result<opencv::FsNode> {
    let k = &c.camera.intrinsics;
    fs_mat(3, 3, vec![k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0])
}

fn d_mat(c: &IntrinsicsCalibration) -> Result<opencv::FsNode> {
    let d = c.distortion.opencv_coeffs();
    let n = if c.distortion.is_polynomial() { 5 } else { 8 };
    fs_mat(1, n, d[..n].to_vec())
}

/// The exact calibration as OpenCV FileStorage YAML: calibrateCamera's `camera_matrix` / `distortion_coefficients`,
/// or stereo_calib's `M1 D1 M2 D2 R T` (8 coefficients with the rational model).
fn opencv_yaml(entries: Vec<(&str, opencv::FsNode)>) -> String {
    opencv::write_yaml(&opencv::FsNode::Map(
        entries
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
    ))
}

fn camera_md(c: &IntrinsicsCalibration) -> String {
    let k = &c.camera.intrinsics;
    let d = &c.distortion;
    let s = &c.std_dev;
    let mut md = format!(
        "| parameter | value | σ |\n|---|---|---|\n| fx | {:.3} | {:.3} |\n| fy | {:.3} | {:.3} |\n| cx | {:.3} | {:.3} |\n\
         | cy | {:.3} | {:.3} |\n| k1 | {:.5} | {:.5} |\n| k2 | {:.5} | {:.5} |\n| p1 | {:.6} | {:.6} |\n\
         | p2 | {:.6} | {:.6} |\n| k3 | {:.5} | {:.5} |\n",
        k.fx, s.fx, k.fy, s.fy, k.cx, s.cx, k.cy, s.cy, d.k[0], s.k1, d.k[1], s.k2, d.p1, s.p1, d.p2, s.p2, d.k[2], s.k3
    );
    if !d.is_polynomial() {
        md += &format!(
            "| k4 | {:.5} | {:.5} |\n| k5 | {:.5} | {:.5} |\n| k6 | {:.5} | {:.5} |\n\n\
             Rational model: exact coefficients in opencv_calibration.yml; Sunlit's files hold the nearest k1, k2, \
             p1, p2, k3 = {:?}, at most **{:.3} px** from it over the image.\n",
            d.k[3], s.k4, d.k[4], s.k5, d.k[5], s.k6, c.camera.distortion.coeffs(), c.polynomial_fit_px
        );
    }
    md
}

fn views_report(
    dets: &[Detection],
    calib: &IntrinsicsCalibration,
    out: &Path,
    prefix: &str,
) -> Result<Vec<serde_json::Value>> {
    let used: Vec<&Detection> = dets.iter().filter(|d| d.corners.is_ok()).collect();
    views_report_refs(dets, &used, calib, out, prefix)
}

/// One JSON entry and one picture per image; `used[i]` is the image of `calib.views[i]`.
fn views_report_refs(
    dets: &[Detection],
    used: &[&Detection],
    calib: &IntrinsicsCalibration,
    out: &Path,
    prefix: &str,
) -> Result<Vec<serde_json::Value>> {
    let mut entries = Vec::with_capacity(dets.len());
    for d in dets {
        let name = file_name(&d.path);
        let fit = used
            .iter()
            .position(|u| std::ptr::eq(*u, d))
            .and_then(|i| calib.views.get(i));
        let picture = format!(
            "views/{prefix}{}.png",
            name.rsplit_once('.').map_or(name.as_str(), |n| n.0)
        );
        let mut rgb = d.gray.to_rgb();
        if let Ok(c) = &d.corners {
            draw_corners(&mut rgb, c, fit.map(|f| f.reprojected.as_slice()));
        }
        image_io::write_png(&out.join(&picture), &rgb)?;
        entries.push(match (fit, &d.corners) {
            (Some(f), _) => json!({
                "image": name, "found": true, "used": true, "rms_px": f.rms_px, "max_px": f.max_px,
                "outlier": f.outlier, "picture": picture,
            }),
            (None, Ok(_)) => {
                json!({ "image": name, "found": true, "used": false, "picture": picture })
            }
            (None, Err(e)) => {
                json!({ "image": name, "found": false, "reason": e, "picture": picture })
            }
        });
    }
    Ok(entries)
}

fn views_md(entries: &[serde_json::Value]) -> String {
    let mut md =
        String::from("| image | board | RMS (px) | max (px) | note |\n|---|---|---|---|---|\n");
    for e in entries {
        let name = e["image"].as_str().unwrap_or("?");
        if e["found"].as_bool() != Some(true) {
            md += &format!(
                "| {name} | not found | | | {} |\n",
                e["reason"].as_str().unwrap_or("")
            );
        } else if e["used"].as_bool() != Some(true) {
            md += &format!("| {name} | found | | | its pair has no board |\n");
        } else {
            let note = if e["outlier"].as_bool() == Some(true) {
                "**outlier: retake or drop**"
            } else {
                ""
            };
            md += &format!(
                "| {name} | found | {:.4} | {:.4} | {note} |\n",
                e["rms_px"].as_f64().unwrap_or(f64::NAN),
                e["max_px"].as_f64().unwrap_or(f64::NAN)
            );
        }
    }
    md
}

/// Detected corners as green circles joined in detection order (so the orientation shows), reprojections as red
/// crosses.
fn draw_corners(img: &mut Image<Rgb8>, corners: &[[f64; 2]], reprojected: Option<&[[f64; 2]]>) {
    let (w, h) = img.size();
    let data = img.as_mut_slice();
    let mut put = |x: i64, y: i64, c: [u8; 3]| {
        if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
            let i = 3 * (y as usize * w + x as usize);
            data[i..i + 3].copy_from_slice(&c);
        }
    };
    for pair in corners.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let n = ((b[0] - a[0]).abs().max((b[1] - a[1]).abs()).ceil() as usize).clamp(1, 4000);
        for k in 0..=n {
            let t = k as f64 / n as f64;
            put(
                (a[0] + t * (b[0] - a[0])).round() as i64,
                (a[1] + t * (b[1] - a[1])).round() as i64,
                [255, 200, 0],
            );
        }
    }
    for (i, c) in corners.iter().enumerate() {
        let colour = if i == 0 { [0, 128, 255] } else { [0, 255, 0] };
        for k in 0..32 {
            let a = k as f64 * std::f64::consts::TAU / 32.0;
            put(
                (c[0] + 4.0 * a.cos()).round() as i64,
                (c[1] + 4.0 * a.sin()).round() as i64,
                colour,
            );
        }
    }
    for r in reprojected.unwrap_or(&[]) {
        let (x, y) = (r[0].round() as i64, r[1].round() as i64);
        for d in -3..=3 {
            put(x + d, y, [255, 0, 0]);
            put(x, y + d, [255, 0, 0]);
        }
    }
}
