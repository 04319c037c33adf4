//! `sunlit record OUT`: writes a recording folder from a live camera (`--device`) or re-records a recording or bag
//! (`--from`), through the same `FrameStream` interface `sunlit run` reads.
//!
//! Frames are written as they are paired: every stream of a frame at the frame's (ToF) timestamp, so a colour image
//! a recording pairs with two ToF frames is written twice (`sunlit convert` copies stream by stream instead). Each
//! file is written atomically and Ctrl-C is honoured between frames, so a stopped recording holds whole frames only.

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use sunlit_io::calib::{load_calibration, write_calibration_toml};
use sunlit_io::recording::{ParallelWriter, Recording, RecordingWriter, Stream};
use sunlit_io::stream::{FrameStream, RecordingStream, Retimed};

use super::live::{DeviceArgs, LimitArgs};

/// A stream to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum StreamArg {
    Color,
    Depth,
    Ir,
}

/// Options of `sunlit record`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["from", "device"])))]
pub struct Args {
    /// Recording folder to write (created; must not exist or be empty).
    pub out: PathBuf,
    /// Re-record this recording folder or bag (.mcap, .bag) instead of a live camera.
    #[arg(long, conflicts_with = "device")]
    pub from: Option<PathBuf>,
    #[command(flatten)]
    pub topics: super::opts::TopicArgs,
    #[command(flatten)]
    pub device: DeviceArgs,
    #[command(flatten)]
    pub limits: LimitArgs,
    /// Streams to write.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "color,depth,ir"
    )]
    pub streams: Vec<StreamArg>,
    /// With --from: play the recording at its own pace and stamp frames with the wall clock, as a live camera.
    #[arg(long, requires = "from")]
    pub retime: bool,
    /// With --from: how streams are paired to the ToF frames.
    #[command(flatten)]
    pub tolerance: super::opts::ToleranceArg,
    /// Calibration to write (default: the source's own: a recording's file or a bag's CameraInfo + TF, a device's
    /// factory parameters).
    #[arg(long)]
    pub calib: Option<PathBuf>,
    /// Do not show a progress bar.
    #[arg(long)]
    pub quiet: bool,
}

impl From<StreamArg> for Stream {
    fn from(s: StreamArg) -> Self {
        match s {
            StreamArg::Color => Stream::Color,
            StreamArg::Depth => Stream::Depth,
            StreamArg::Ir => Stream::Ir,
        }
    }
}

fn wanted(args: &Args) -> Vec<Stream> {
    let mut v: Vec<Stream> = args.streams.iter().map(|&s| Stream::from(s)).collect();
    v.sort();
    v.dedup();
    v
}

fn open_from(path: &Path, args: &Args, streams: &[Stream]) -> anyhow::Result<RecordingStream> {
    let tolerance_ns = sunlit_pipeline::options::tolerance_ns(args.tolerance.tolerance_ms)
        .context("--tolerance-ms")?;
    let rec = Recording::open_with(path, &args.topics.bag_topics())?;
    for w in &rec.listing_warnings {
        eprintln!("warning: {w}");
    }
    let reference = [Stream::Depth, Stream::Ir, Stream::Color]
        .into_iter()
        .find(|s| streams.contains(s) && !rec.stream(*s).is_empty())
        .with_context(|| {
            format!(
                "{}: none of the streams asked for (--streams) has frames",
                path.display()
            )
        })?;
    let (plans, _) = rec.pair(reference, streams, tolerance_ns)?;
    let calib = match rec
        .bag_calibration(super::convert::size_hint(&rec))
        .unwrap_or_else(|| load_calibration(path, super::convert::size_hint(&rec)))
    {
        Ok(c) => Some(c),
        Err(e) => {
            if args.calib.is_none() {
                eprintln!("warning: no calibration written: {e}");
            }
            None
        }
    };
    Ok(RecordingStream::new(rec, plans, calib))
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    let streams = wanted(args);
    args.limits.validate()?;
    // fail on the output before a device spends seconds opening
    if args.out.exists()
        && std::fs::read_dir(&args.out)
            .with_context(|| format!("{}: cannot read", args.out.display()))?
            .next()
            .is_some()
    {
        anyhow::bail!(
            "{}: folder exists and is not empty (sunlit record never overwrites)",
            args.out.display()
        );
    }
    let source: Box<dyn FrameStream> = match (&args.from, args.device.device) {
        (Some(p), _) => {
            let s = Box::new(open_from(p, args, &streams)?);
            if args.retime {
                Box::new(Retimed::new(s))
            } else {
                s
            }
        }
        (None, Some(kind)) => super::live::open_device(kind, &args.device)?,
        (None, None) => anyhow::bail!("give --device or --from"),
    };
    let calib = match &args.calib {
        Some(p) => Some(load_calibration(p, source.sizes())?),
        None => source.calibration().copied(),
    };
    super::live::stop_on_ctrl_c();
    let mut source = args.limits.apply(source)?;
    let name = source.name().to_string();

    let w = RecordingWriter::create(&args.out)?;
    if let Some(c) = &calib {
        write_calibration_toml(&w.root().join("calibration.toml"), c)?;
    }
    let pb = match (args.quiet, source.remaining()) {
        (true, _) => ProgressBar::hidden(),
        (false, Some(n)) => ProgressBar::new(n as u64),
        (false, None) => ProgressBar::no_length(),
    };
    pb.set_style(
        ProgressStyle::with_template("record {bar:30} {pos} frames {per_sec} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let (mut frames, mut skipped, mut per_stream) = (0usize, 0usize, [0usize; 3]);
    let mut failure = None;
    let writers = ParallelWriter::start(&w);
    loop {
        let mut f = match source.next_frame() {
            Ok(Some(f)) => f,
            Ok(None) => break,
            Err(e) if e.ends_stream() => {
                failure = Some(e);
                break;
            }
            Err(e) => {
                pb.println(format!("warning: frame skipped: {e}"));
                skipped += 1;
                continue;
            }
        };
        if !streams.contains(&Stream::Color) {
            f.color = None;
        }
        if !streams.contains(&Stream::Depth) {
            f.depth_mm = None;
        }
        if !streams.contains(&Stream::Ir) {
            f.ir = None;
        }
        for (n, present) in
            per_stream
                .iter_mut()
                .zip([f.color.is_some(), f.depth_mm.is_some(), f.ir.is_some()])
        {
            *n += present as usize;
        }
        if !writers.send(f) {
            break;
        }
        frames += 1;
        pb.inc(1);
    }
    let written = writers.finish();
    pb.finish_and_clear();
    written.with_context(|| format!("writing {}", args.out.display()))?;
    println!(
        "{}: {frames} frames from {name} (color {}, depth {}, ir {}), {skipped} skipped{}{}",
        args.out.display(),
        per_stream[0],
        per_stream[1],
        per_stream[2],
        if calib.is_some() {
            ", calibration.toml"
        } else {
            ", no calibration"
        },
        if super::live::stopped() {
            "; stopped by Ctrl-C"
        } else {
            ""
        }
    );
    if let Some(e) = failure {
        anyhow::bail!("recording stopped after {frames} frames: {e}");
    }
    anyhow::ensure!(frames > 0, "no frame recorded from {name}");
    Ok(())
}
