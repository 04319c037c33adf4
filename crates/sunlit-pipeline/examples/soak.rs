//! Soak run: the pipeline over the demo recording looped for many frames (100,000 by default), with this
//! process's memory (RSS), open files and threads sampled as it goes; then the first two loops replayed in a
//! fresh pipeline, whose tracks must equal the soak's own first two loops line for line.
//!
//! cargo run --release -p sunlit-pipeline --example soak -- [--frames N] [--modality ir|color|both] [--out DIR]
//!
//! Writes `DIR/soak.csv` (frame, elapsed_s, rss_kib, open_files, threads) and `DIR/soak.svg` (RSS against frames),
//! prints a verdict and exits non-zero when memory, open files or threads grow after warm-up (the maxima of the
//! second half of the run after its first 10 % against those of the first half; memory may vary by 5 %), or the
//! replayed tracks differ. Linux only (`/proc/self`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use sunlit_camera::RgbdCalibration;
use sunlit_core::Frame;
use sunlit_io::calib::SizeHint;
use sunlit_io::stream::FrameStream;
use sunlit_pipeline::{
    demo, FrameResult, ModalityChoice, Pipeline, RunError, RunOptions, RunSpec, Sink, Source,
};

/// The recording, reopened at its end, `loops` times; stamps move on by the recording's span each loop.
struct Looped {
    recording: PathBuf,
    spec: RunSpec,
    calibration: RgbdCalibration,
    inner: Box<dyn FrameStream>,
    loop_index: u64,
    first_ns: Option<u64>,
    span_ns: u64,
    /// The last two stamps of the first loop (the span adds one frame interval).
    last_ns: [u64; 2],
    left: usize,
    index: usize,
}

impl Looped {
    fn open(recording: &Path, spec: &RunSpec, frames: usize) -> Result<Self, RunError> {
        let s = Source::recording(recording, &Default::default(), None, spec)?;
        let calibration = s.calibration.ok_or_else(|| RunError::NoFrames {
            recording: recording.display().to_string(),
            reason: "no calibration".into(),
        })?;
        Ok(Self {
            recording: recording.to_path_buf(),
            spec: spec.clone(),
            calibration,
            inner: s.stream,
            loop_index: 0,
            first_ns: None,
            span_ns: 0,
            last_ns: [0; 2],
            left: frames,
            index: 0,
        })
    }
}

impl FrameStream for Looped {
    fn name(&self) -> &str {
        "looped demo recording"
    }
    fn calibration(&self) -> Option<&RgbdCalibration> {
        Some(&self.calibration)
    }
    fn sizes(&self) -> SizeHint {
        self.inner.sizes()
    }
    fn remaining(&self) -> Option<usize> {
        Some(self.left)
    }
    fn next_frame(&mut self) -> sunlit_io::Result<Option<Frame>> {
        if self.left == 0 {
            return Ok(None);
        }
        let mut f = match self.inner.next_frame()? {
            Some(f) => f,
            None => {
                // one frame interval after the last, so the next loop's stamps keep increasing
                let first = self.first_ns.unwrap_or(0);
                let [prev, last] = self.last_ns;
                self.span_ns = (last - first) + (last - prev).max(1);
                self.loop_index += 1;
                let s = Source::recording(&self.recording, &Default::default(), None, &self.spec)
                    .map_err(|e| sunlit_io::IoError::Device {
                    device: "looped recording".into(),
                    reason: e.to_string(),
                })?;
                self.inner = s.stream;
                match self.inner.next_frame()? {
                    Some(f) => f,
                    None => return Ok(None),
                }
            }
        };
        self.first_ns.get_or_insert(f.timestamp_ns);
        if self.loop_index == 0 {
            self.last_ns = [self.last_ns[1], f.timestamp_ns];
        }
        f.timestamp_ns += self.loop_index * self.span_ns;
        f.index = self.index;
        self.index += 1;
        self.left -= 1;
        Ok(Some(f))
    }
}

/// This process's resident memory (KiB), open files and threads.
fn sample() -> (u64, usize, usize) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.split_whitespace().next())
            .and_then(|v| v.parse::<u64>().ok())
            .unwrap_or(0)
    };
    let fds = std::fs::read_dir("/proc/self/fd")
        .map(|d| d.count())
        .unwrap_or(0);
    (field("VmRSS:"), fds, field("Threads:") as usize)
}

/// Samples every `every` frames and keeps the tracks of the first `keep_frames` frames.
struct Soak {
    every: usize,
    keep_frames: usize,
    t0: Instant,
    rows: Vec<(usize, f64, u64, usize, usize)>,
    tracks: Vec<String>,
    bar_every: usize,
    /// Each sample is appended here as it is taken (a long run that is stopped keeps its curve).
    csv: Option<std::fs::File>,
}

impl Sink for Soak {
    fn frame(&mut self, _: &Frame, r: &FrameResult, _: &mut Pipeline) -> Result<(), RunError> {
        if r.frame <= self.keep_frames {
            for t in &r.tracks {
                let [x, y, w, h] = t.bbox;
                self.tracks.push(format!(
                    "{},{},{x:.2},{y:.2},{w:.2},{h:.2},{:.4}",
                    r.frame, t.id, t.score
                ));
            }
        }
        if r.frame.is_multiple_of(self.every) {
            let (rss, fds, threads) = sample();
            let row = (r.frame, self.t0.elapsed().as_secs_f64(), rss, fds, threads);
            if let Some(f) = self.csv.as_mut() {
                use std::io::Write;
                writeln!(f, "{},{:.1},{},{},{}", row.0, row.1, row.2, row.3, row.4)
                    .map_err(|e| RunError::output("soak.csv", e))?;
            }
            self.rows.push(row);
        }
        if r.frame.is_multiple_of(self.bar_every) {
            eprintln!(
                "{} frames, {:.0} s, RSS {} KiB",
                r.frame,
                self.t0.elapsed().as_secs_f64(),
                sample().0
            );
        }
        Ok(())
    }
}

fn svg(rows: &[(usize, f64, u64, usize, usize)]) -> String {
    let (w, h, m) = (720.0, 360.0, 60.0);
    let max_f = rows.last().map(|r| r.0).unwrap_or(1).max(1) as f64;
    let max_r = rows.iter().map(|r| r.2).max().unwrap_or(1).max(1) as f64 * 1.1;
    let pts: Vec<String> = rows
        .iter()
        .map(|r| {
            format!(
                "{:.1},{:.1}",
                m + (w - 2.0 * m) * r.0 as f64 / max_f,
                h - m - (h - 2.0 * m) * r.2 as f64 / max_r
            )
        })
        .collect();
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\
<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\
<line x1=\"{m}\" y1=\"{b}\" x2=\"{r}\" y2=\"{b}\" stroke=\"black\"/><line x1=\"{m}\" y1=\"{m}\" x2=\"{m}\" y2=\"{b}\" stroke=\"black\"/>\
<text x=\"{cx}\" y=\"{ty}\" text-anchor=\"middle\">frames (0 – {max_f:.0})</text>\
<text x=\"14\" y=\"{cy}\" transform=\"rotate(-90 14 {cy})\" text-anchor=\"middle\">RSS (KiB, 0 – {max_r:.0})</text>\
<text x=\"{cx}\" y=\"30\" text-anchor=\"middle\">sunlit soak: resident memory over the run</text>\
<polyline fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"1.5\" points=\"{}\"/></svg>\n",
        pts.join(" "),
        b = h - m,
        r = w - m,
        cx = w / 2.0,
        ty = h - 20.0,
        cy = h / 2.0,
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut frames = 100_000usize;
    let mut modality = ModalityChoice::Ir;
    let mut out = PathBuf::from("target/soak");
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--frames" => frames = value()?.parse()?,
            "--modality" => modality = value()?.parse()?,
            "--out" => out = PathBuf::from(value()?),
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    std::fs::create_dir_all(&out)?;
    let recording = out.join("recording");
    if !recording.join("calibration.toml").exists() {
        demo::generate(&recording, 15.0, (960, 540), &mut |_, _| {})?;
    }
    let spec = RunOptions {
        modality,
        camera_height_m: demo::CAMERA_HEIGHT_M,
        ..RunOptions::default()
    }
    .validate()?;
    let loop_frames = Looped::open(&recording, &spec, usize::MAX)?
        .inner
        .remaining()
        .unwrap_or(0);
    let keep = 2 * loop_frames;
    let mut soak = Soak {
        every: 500.min(frames.max(1)),
        keep_frames: keep,
        t0: Instant::now(),
        rows: Vec::new(),
        tracks: Vec::new(),
        bar_every: 10_000,
        csv: Some({
            use std::io::Write;
            let mut f = std::fs::File::create(out.join("soak.csv"))?;
            writeln!(f, "frame,elapsed_s,rss_kib,open_files,threads")?;
            f
        }),
    };
    let stream = Looped::open(&recording, &spec, frames)?;
    let calib = stream.calibration;
    let summary = sunlit_pipeline::run(
        Source::live(Box::new(stream), Some(calib)),
        &spec,
        &mut [&mut soak],
    )?;
    // the replay: the first two loops in a fresh pipeline
    let mut replay = Soak {
        every: usize::MAX,
        keep_frames: keep,
        t0: Instant::now(),
        rows: Vec::new(),
        tracks: Vec::new(),
        bar_every: usize::MAX,
        csv: None,
    };
    let stream = Looped::open(&recording, &spec, keep.min(frames))?;
    sunlit_pipeline::run(
        Source::live(Box::new(stream), Some(calib)),
        &spec,
        &mut [&mut replay],
    )?;

    std::fs::write(out.join("soak.svg"), svg(&soak.rows))?;

    let after_warmup: Vec<_> = soak.rows.iter().filter(|r| r.0 * 10 >= frames).collect();
    if after_warmup.len() < 4 {
        return Err("too few samples: run more frames".into());
    }
    // growth: the second half of the run after warm-up against its first half (threads come and go with the
    // detectors' scoped workers, and the loader may hold a file at a sample: compare maxima, not single samples)
    let (early, late) = after_warmup.split_at(after_warmup.len() / 2);
    let max_of = |rows: &[&(usize, f64, u64, usize, usize)],
                  f: fn(&(usize, f64, u64, usize, usize)) -> u64| {
        rows.iter().map(|r| f(r)).max().unwrap_or(0)
    };
    let (rss_early, rss_late) = (max_of(early, |r| r.2), max_of(late, |r| r.2));
    let growth = rss_late as f64 / rss_early.max(1) as f64 - 1.0;
    let (fd_early, fd_late) = (max_of(early, |r| r.3 as u64), max_of(late, |r| r.3 as u64));
    let (th_early, th_late) = (max_of(early, |r| r.4 as u64), max_of(late, |r| r.4 as u64));
    let same = soak.tracks == replay.tracks;
    let mut verdict = BTreeMap::new();
    verdict.insert("frames", summary.frames_processed.to_string());
    verdict.insert("fps", format!("{:.1}", summary.processing_fps));
    verdict.insert(
        "rss_kib max (first half -> second half after warm-up)",
        format!("{rss_early} -> {rss_late} ({:+.2} %)", 100.0 * growth),
    );
    verdict.insert(
        "open files max (first half -> second half)",
        format!("{fd_early} -> {fd_late}"),
    );
    verdict.insert(
        "threads max (first half -> second half)",
        format!("{th_early} -> {th_late}"),
    );
    verdict.insert(
        "replayed tracks",
        format!(
            "{} ({} track lines over the first {keep} frames)",
            if same { "identical" } else { "DIFFERENT" },
            soak.tracks.len()
        ),
    );
    for (k, v) in &verdict {
        println!("{k}: {v}");
    }
    println!(
        "samples: {}, plot: {}",
        out.join("soak.csv").display(),
        out.join("soak.svg").display()
    );
    let ok = growth <= 0.05 && fd_late <= fd_early && th_late <= th_early && same;
    if !ok {
        return Err("soak failed: memory, files or threads grew, or the replay differs".into());
    }
    Ok(())
}
