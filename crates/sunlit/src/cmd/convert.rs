//! `sunlit convert IN OUT`: recording folders ⇄ ROS bags (ROS 2 MCAP, ROS 1 .bag), bag ⇄ bag.
//!
//! The direction follows the paths: an output ending in `.mcap` or `.bag` is written as that bag, anything else as a
//! recording folder. Depth and IR stay 16-bit end to end (`16UC1` messages, 16-bit PNG files), so a round trip is
//! bit-exact; the calibration travels as `CameraInfo` + `/tf_static` in bags and `calibration.toml` in folders.
//! `--rosbag2` writes a rosbag2 bag folder instead (`OUT/OUT_0.mcap` + `metadata.yaml`, for `ros2 bag play OUT`).
//!
//! The output appears whole or not at all: a bag is written to `.NAME.partial` and renamed at the end, a folder is
//! staged beside its target (`sunlit_io::output::OutputDir`); Ctrl-C stops at an image boundary and removes the
//! partial output. An output inside the input is refused before anything is read.

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use sunlit_io::bag::{write_bag, write_rosbag2, BagFormat, McapCompression};
use sunlit_io::calib::{load_calibration, write_calibration_toml, SizeHint};
use sunlit_io::recording::{Recording, RecordingWriter, Stream, StreamImage};

/// MCAP chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CompressionArg {
    None,
    Zstd,
    Lz4,
}

/// Options of `sunlit convert`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A recording folder or a bag (.mcap, .bag).
    pub input: PathBuf,
    /// A bag to write (.mcap ROS 2, .bag ROS 1) or a recording folder (created; must not exist or be empty).
    pub output: PathBuf,
    #[command(flatten)]
    pub topics: super::opts::TopicArgs,
    /// Calibration to write (default: the input's own: calibration file of a folder, CameraInfo + TF of a bag).
    #[arg(long)]
    pub calib: Option<PathBuf>,
    /// Chunk compression of a written MCAP (ROS 1 bags are written uncompressed).
    #[arg(long, value_enum, default_value_t = CompressionArg::None)]
    pub compression: CompressionArg,
    /// Write OUTPUT as a rosbag2 bag folder (`OUTPUT/<name>_0.mcap` and `metadata.yaml`, as `ros2 bag record -s
    /// mcap` leaves one) instead of a recording folder.
    #[arg(long)]
    pub rosbag2: bool,
    /// Do not show a progress bar.
    #[arg(long)]
    pub quiet: bool,
}

fn bar(args: &Args, n: usize) -> ProgressBar {
    let b = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(n as u64)
    };
    b.set_style(
        ProgressStyle::with_template("convert {bar:30} {pos}/{len} images {per_sec} {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b
}

pub(crate) fn size_hint(rec: &Recording) -> SizeHint {
    let size = |s: Stream| {
        rec.stream(s)
            .first()
            .and_then(|f| match rec.load_one(s, &f.source).ok()? {
                StreamImage::Color(c) => Some(c.size()),
                StreamImage::Depth(d) => Some(d.size()),
                StreamImage::Ir(i) => Some(i.size()),
            })
    };
    SizeHint {
        color: size(Stream::Color),
        depth: size(Stream::Depth).or_else(|| size(Stream::Ir)),
    }
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    sunlit_io::output::check_outside(&args.output, &[&args.input])?;
    // the first Ctrl-C stops between images, so the partial output is removed instead of left behind
    super::live::stop_on_ctrl_c();
    let rec = Recording::open_with(&args.input, &args.topics.bag_topics())?;
    for w in &rec.listing_warnings {
        eprintln!("warning: {w}");
    }
    let hint = size_hint(&rec);
    let calib = match &args.calib {
        Some(p) => Some(load_calibration(p, hint)?),
        None => match rec
            .bag_calibration(hint)
            .unwrap_or_else(|| load_calibration(&args.input, hint))
        {
            Ok(c) => Some(c),
            Err(e) => {
                eprintln!("warning: no calibration written: {e}");
                None
            }
        },
    };
    let total: usize = rec.streams().map(|(_, n)| n).sum();
    let pb = bar(args, total);
    // Some(None): a rosbag2 folder; Some(Some(format)): one bag file
    let bag = if args.rosbag2 {
        Some(None)
    } else {
        BagFormat::from_path(&args.output).map(Some)
    };
    if let Some(bag_format) = bag {
        let compression = match args.compression {
            CompressionArg::None => McapCompression::None,
            CompressionArg::Zstd => McapCompression::Zstd,
            CompressionArg::Lz4 => McapCompression::Lz4,
        };
        let progress = |n| {
            pb.set_position(n as u64);
            if super::live::stopped() {
                std::ops::ControlFlow::Break(())
            } else {
                std::ops::ControlFlow::Continue(())
            }
        };
        let stats = match bag_format {
            None => write_rosbag2(&rec, calib.as_ref(), &args.output, compression, progress),
            Some(format) => write_bag(
                &rec,
                calib.as_ref(),
                &args.output,
                format,
                compression,
                progress,
            ),
        }
        .with_context(|| format!("writing {}", args.output.display()))?;
        pb.finish_and_clear();
        for s in &stats.skipped {
            eprintln!("warning: skipped {s}");
        }
        println!(
            "{}: {} images, {} camera infos, {} transforms ({} frames skipped)",
            args.output.display(),
            stats.images,
            stats.camera_infos,
            stats.transforms,
            stats.skipped.len()
        );
        return Ok(());
    }
    let staged = sunlit_io::output::OutputDir::create(&args.output, &[&args.input])?;
    let mut w = RecordingWriter::create(staged.path())?;
    let (mut written, mut skipped) = (0usize, 0usize);
    for (s, _) in rec.streams().collect::<Vec<_>>() {
        for f in rec.stream(s) {
            if super::live::stopped() {
                // `staged`, dropped uncommitted, removes what was written
                anyhow::bail!("{}: interrupted; nothing written", args.output.display());
            }
            pb.inc(1);
            let img = match rec.load_one(s, &f.source) {
                Ok(i) => i,
                Err(e) => {
                    // named on stderr even with --quiet (a hidden bar prints nothing)
                    pb.suspend(|| eprintln!("warning: skipped {e}"));
                    skipped += 1;
                    continue;
                }
            };
            match &img {
                StreamImage::Color(c) => w.write_stream(s, f.timestamp_ns, Some(c))?,
                StreamImage::Depth(d) => w.write_stream(s, f.timestamp_ns, Some(d))?,
                StreamImage::Ir(i) => w.write_stream(s, f.timestamp_ns, Some(i))?,
            }
            written += 1;
        }
    }
    if let Some(c) = &calib {
        write_calibration_toml(&w.root().join("calibration.toml"), c)?;
    }
    staged.commit()?;
    pb.finish_and_clear();
    println!(
        "{}: {written} images ({skipped} skipped){}",
        args.output.display(),
        if calib.is_some() {
            ", calibration.toml"
        } else {
            ""
        }
    );
    Ok(())
}
