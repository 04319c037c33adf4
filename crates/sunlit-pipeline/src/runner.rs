//! The run loop: frames from a [`Source`] through the [`Pipeline`] to every [`Sink`].
//!
//! One loop serves every front end. Frames are decoded (or waited for) on a second thread so IO overlaps
//! detection; a source that prefers the newest frame (a live ROS 2 subscription) is read on the processing thread
//! instead, so no frame waits in a queue. The pipeline is built at the first frame for which a calibration is known
//! (a recording's is known before the run; a ROS 2 node's arrives on `camera_info` and `/tf_static`): earlier
//! frames are counted in [`Summary::frames_without_calibration`].

use crate::options::{ModalityChoice, RunSpec, TrackGrid};
use crate::pipeline::{FrameResult, Pipeline, PipelineSpec, StageTimes};
use crate::RunError;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::time::{Duration, Instant};
use sunlit_camera::RgbdCalibration;
use sunlit_core::Frame;
use sunlit_io::bag::BagTopics;
use sunlit_io::calib::{load_calibration, SizeHint};
use sunlit_io::recording::{PairingStats, Recording, Stream};
use sunlit_io::stream::{FrameStream, RecordingStream};

/// Where a run's frames come from, with what is known of them before the run.
pub struct Source {
    /// The frames.
    pub stream: Box<dyn FrameStream>,
    /// The rig calibration to use; `None`: the stream's own ([`FrameStream::calibration`]), once it has one.
    pub calibration: Option<RgbdCalibration>,
    /// Frames the source will deliver, where known (recordings).
    pub frames: Option<usize>,
    /// How the recording's streams were paired (empty for live sources).
    pub pairing: PairingStats,
    /// ToF frames left out before the run because a colour-only run had no colour image for them.
    pub frames_without_color: usize,
    /// Entries of the recording that could not be listed (bad names, damaged bag records).
    pub listing_warnings: Vec<String>,
}

impl Source {
    /// A recording folder or ROS bag, paired to its ToF frames for the run in `spec`, with its calibration
    /// (`calib`, else the bag's `CameraInfo` + TF, else the folder's calibration file).
    pub fn recording(
        path: &Path,
        topics: &BagTopics,
        calib: Option<&Path>,
        spec: &RunSpec,
    ) -> Result<Self, RunError> {
        let rec = Recording::open_with(path, topics)?;
        let listing_warnings = rec.listing_warnings.clone();
        let reference = if rec.stream(Stream::Depth).is_empty() {
            Stream::Ir
        } else {
            Stream::Depth
        };
        let wanted = [Stream::Depth, Stream::Ir, Stream::Color];
        let (mut plans, pairing) = rec.pair(reference, &wanted, spec.tolerance_ns)?;
        // Colour-only runs at the colour rate: ToF frames without a colour partner are not processed (counted).
        let mut frames_without_color = 0;
        if spec.pipeline.modality == ModalityChoice::Color {
            let before = plans.len();
            plans.retain(|p| p.color.is_some());
            frames_without_color = before - plans.len();
            if plans.is_empty() {
                return Err(RunError::NoFrames {
                    recording: path.display().to_string(),
                    reason: format!(
                        "no frame has a colour image within {} ms of a depth frame",
                        spec.tolerance_ns as f64 / 1e6
                    ),
                });
            }
        }
        // sizes for the calibration check come from the first frame that decodes
        let first =
            plans
                .iter()
                .find_map(|p| rec.load(p).ok())
                .ok_or_else(|| RunError::NoFrames {
                    recording: path.display().to_string(),
                    reason: "no frame of the recording could be decoded".into(),
                })?;
        let hint = SizeHint {
            color: first.color.as_ref().map(|c| c.size()),
            depth: first
                .depth_mm
                .as_ref()
                .map(|d| d.size())
                .or(first.ir.as_ref().map(|i| i.size())),
        };
        let calibration = match calib {
            Some(p) => load_calibration(p, hint),
            None => rec
                .bag_calibration(hint)
                .unwrap_or_else(|| load_calibration(path, hint)),
        }
        .map_err(|e| RunError::Calibration {
            recording: path.display().to_string(),
            source: e,
        })?;
        Ok(Self {
            frames: Some(plans.len()),
            stream: Box::new(RecordingStream::new(rec, plans, Some(calibration))),
            calibration: Some(calibration),
            pairing,
            frames_without_color,
            listing_warnings,
        })
    }

    /// A live source (a camera, a ROS 2 subscription): its own calibration unless `calibration` gives one.
    pub fn live(stream: Box<dyn FrameStream>, calibration: Option<RgbdCalibration>) -> Self {
        Self {
            stream,
            calibration,
            frames: None,
            pairing: PairingStats::default(),
            frames_without_color: 0,
            listing_warnings: Vec::new(),
        }
    }
}

/// Why a frame was not processed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Skip<'a> {
    /// The source could not decode it (the message says what and where).
    Undecodable(&'a str),
    /// It came before any calibration was known.
    NoCalibration,
}

/// What a sink learns when the run's pipeline is built.
pub struct RunStart<'a> {
    /// The source's name (a path, a device, topics).
    pub source: &'a str,
    /// Frames the source will deliver, where known.
    pub frames: Option<usize>,
    /// The rig calibration the pipeline runs with.
    pub calibration: &'a RgbdCalibration,
    /// The pipeline's spec (colour detection size resolved).
    pub spec: &'a PipelineSpec,
}

/// Receives a run's frames as they are processed: an output writer, a publisher, a viewer, a progress bar.
///
/// Every method but [`Sink::frame`] has a default that does nothing.
pub trait Sink {
    /// Once, when the pipeline has been built (before its first frame).
    fn start(&mut self, _run: &RunStart<'_>) -> Result<(), RunError> {
        Ok(())
    }
    /// Each processed frame, with the pipeline that processed it (for what it can compute on demand, such as
    /// the registered depth).
    fn frame(
        &mut self,
        frame: &Frame,
        result: &FrameResult,
        pipeline: &mut Pipeline,
    ) -> Result<(), RunError>;
    /// A frame (1-based) the source delivered but that could not be used, and why.
    fn skipped(&mut self, _frame: usize, _why: Skip<'_>) {}
    /// Once, at the end of the run, with its summary.
    fn finish(&mut self, _summary: &Summary) -> Result<(), RunError> {
        Ok(())
    }
}

/// What a run did (written as `summary.json` by [`crate::outputs::RunOutputs`]).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The source's name.
    pub recording: String,
    /// Which detectors ran.
    pub modality: ModalityChoice,
    /// The grid of `tracks.txt`.
    pub track_grid: TrackGrid,
    /// Frames the source was to deliver (live: those it delivered).
    pub frames_planned: usize,
    /// Frames processed.
    pub frames_processed: usize,
    /// Frames skipped (undecodable), with the reason in `skipped`.
    pub frames_skipped: usize,
    /// Why each skipped frame was skipped.
    pub skipped: Vec<String>,
    /// ToF frames not processed by a colour-only run because no colour image was paired with them.
    pub frames_without_color: usize,
    /// Frames delivered before a calibration was known (not processed).
    #[serde(skip_serializing_if = "is_zero")]
    pub frames_without_calibration: usize,
    /// Frame warnings by text, with how many frames had each.
    pub warnings: BTreeMap<String, usize>,
    /// How the recording's streams were paired.
    pub pairing: PairingStats,
    /// Detections, kept and rejected.
    pub detections: usize,
    /// Detections the depth filter kept.
    pub kept: usize,
    /// Rejected detections by reason.
    pub rejected: BTreeMap<String, usize>,
    /// Kept detections by modality (`ir`, `color`, `depth`).
    pub kept_by_modality: BTreeMap<String, usize>,
    /// Frames per depth detector status (`ok`, `no depth`, `saturated`, ...; empty when depth detection is off).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub depth_statuses: BTreeMap<String, usize>,
    /// Distinct confirmed tracks.
    pub tracks: usize,
    /// Frames per follow state.
    pub follow_states: BTreeMap<String, usize>,
    /// Frames per lighting condition (frames with colour).
    pub lighting_conditions: BTreeMap<String, usize>,
    /// Frames processed per second of wall time.
    pub processing_fps: f64,
    /// Mean processing time of a frame (ms).
    pub mean_frame_ms: f64,
    /// Mean wall time per stage (ms).
    pub mean_stage_ms: StageTimes,
    /// The source's own counters (a live subscription's received, dropped and incomplete frames).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub source_counters: BTreeMap<String, u64>,
    /// Whether the run was stopped (Ctrl-C, a frame or time limit) before its source ended.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub interrupted: bool,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

impl Summary {
    fn new(source: &Source, name: String, spec: &RunSpec) -> Self {
        Self {
            recording: name,
            modality: spec.pipeline.modality,
            track_grid: spec.pipeline.modality.track_grid(),
            frames_planned: source.frames.unwrap_or(0),
            frames_processed: 0,
            frames_skipped: 0,
            skipped: Vec::new(),
            frames_without_color: source.frames_without_color,
            frames_without_calibration: 0,
            warnings: BTreeMap::new(),
            pairing: source.pairing.clone(),
            detections: 0,
            kept: 0,
            rejected: BTreeMap::new(),
            kept_by_modality: BTreeMap::new(),
            depth_statuses: BTreeMap::new(),
            tracks: 0,
            follow_states: BTreeMap::new(),
            lighting_conditions: BTreeMap::new(),
            processing_fps: 0.0,
            mean_frame_ms: 0.0,
            mean_stage_ms: StageTimes::default(),
            source_counters: BTreeMap::new(),
            interrupted: false,
        }
    }

    fn count(&mut self, r: &FrameResult, track_ids: &mut BTreeSet<u64>) {
        self.frames_processed += 1;
        self.mean_stage_ms.add(&r.timings_ms);
        for w in &r.warnings {
            *self.warnings.entry(w.to_string()).or_default() += 1;
        }
        for d in &r.detections {
            self.detections += 1;
            if d.kept {
                self.kept += 1;
                *self
                    .kept_by_modality
                    .entry(d.modality.as_str().into())
                    .or_default() += 1;
            } else {
                *self
                    .rejected
                    .entry(d.reject_reason.map_or("rejected", |r| r.as_str()).into())
                    .or_default() += 1;
            }
        }
        if let Some(st) = r.depth_status {
            *self.depth_statuses.entry(st.name().into()).or_default() += 1;
        }
        track_ids.extend(r.tracks.iter().map(|t| t.id));
        *self
            .follow_states
            .entry(r.follow.status.as_str().into())
            .or_default() += 1;
        if let Some(l) = &r.lighting {
            *self
                .lighting_conditions
                .entry(l.condition.name().into())
                .or_default() += 1;
        }
    }
}

/// One frame as the loader hands it over: its position in the stream, the frame (or why not), and the
/// calibration the stream knew then.
struct Loaded {
    index: usize,
    frame: Result<Frame, String>,
    calibration: Option<RgbdCalibration>,
}

fn load_next(stream: &mut dyn FrameStream, index: usize) -> Option<(Loaded, bool)> {
    let (frame, end) = match stream.next_frame() {
        Ok(Some(f)) => (Ok(f), false),
        Ok(None) => return None,
        Err(e) => (Err(e.to_string()), e.ends_stream()),
    };
    Some((
        Loaded {
            index,
            frame,
            calibration: stream.calibration().copied(),
        },
        end,
    ))
}

/// Frames queued between the loader thread and the pipeline.
const PREFETCH: usize = 4;

/// Runs `source` through the pipeline `spec` describes, handing every frame to `sinks`; returns the summary
/// (also handed to each sink's [`Sink::finish`]).
///
/// Errors: a model that does not load, a calibration the pipeline cannot use, a sink that fails, or no frame
/// processed at all. Undecodable frames are skipped and counted.
pub fn run(
    source: Source,
    spec: &RunSpec,
    sinks: &mut [&mut dyn Sink],
) -> Result<Summary, RunError> {
    let model = sunlit_io::model::load_model(&spec.model)?;
    let name = source.stream.name().to_string();
    let mut summary = Summary::new(&source, name.clone(), spec);
    let fixed_calibration = source.calibration;
    let live_latest = source.stream.prefers_latest();
    let mut stream = source.stream;

    let mut pipeline: Option<Pipeline> = None;
    let mut track_ids = BTreeSet::new();
    let mut busy = Duration::ZERO;
    let t0 = Instant::now();
    let mut step = |loaded: Loaded,
                    pipeline: &mut Option<Pipeline>,
                    summary: &mut Summary,
                    sinks: &mut [&mut dyn Sink]|
     -> Result<(), RunError> {
        let frame = match loaded.frame {
            Ok(f) => f,
            Err(e) => {
                summary.frames_skipped += 1;
                summary
                    .skipped
                    .push(format!("frame {}: {e}", loaded.index + 1));
                for s in sinks.iter_mut() {
                    s.skipped(loaded.index + 1, Skip::Undecodable(&e));
                }
                return Ok(());
            }
        };
        if pipeline.is_none() {
            let Some(calib) = fixed_calibration.or(loaded.calibration) else {
                summary.frames_without_calibration += 1;
                for s in sinks.iter_mut() {
                    s.skipped(loaded.index + 1, Skip::NoCalibration);
                }
                return Ok(());
            };
            let p = Pipeline::new(calib, model.clone(), spec.pipeline.clone())?;
            let start = RunStart {
                source: &name,
                frames: source.frames,
                calibration: p.calibration(),
                spec: p.spec(),
            };
            for s in sinks.iter_mut() {
                s.start(&start)?;
            }
            *pipeline = Some(p);
        }
        let Some(p) = pipeline.as_mut() else {
            return Ok(());
        };
        let t = Instant::now();
        let r = p.process(&frame)?;
        busy += t.elapsed();
        summary.count(&r, &mut track_ids);
        for s in sinks.iter_mut() {
            s.frame(&frame, &r, p)?;
        }
        Ok(())
    };

    if live_latest {
        // the newest frame matters: read on this thread, so none waits in a queue
        let mut index = 0;
        while let Some((loaded, end)) = load_next(stream.as_mut(), index) {
            step(loaded, &mut pipeline, &mut summary, sinks)?;
            index += 1;
            if end {
                break;
            }
        }
    } else {
        // decode (or wait for the camera) on a second thread so IO overlaps detection
        let (tx, rx) = std::sync::mpsc::sync_channel::<Loaded>(PREFETCH);
        let loader = std::thread::spawn(move || {
            let mut index = 0;
            while let Some((loaded, end)) = load_next(stream.as_mut(), index) {
                if tx.send(loaded).is_err() || end {
                    break;
                }
                index += 1;
            }
            stream
        });
        for loaded in rx.iter() {
            // a failing step ends the run; dropping the receiver stops the loader
            step(loaded, &mut pipeline, &mut summary, sinks)?;
        }
        stream = loader.join().map_err(|_| RunError::Sink {
            sink: "frame loader",
            reason: "the loader thread panicked".into(),
        })?;
    }
    summary.source_counters = stream.counters();
    summary.interrupted = stream.interrupted();
    summary.tracks = track_ids.len();
    if source.frames.is_none() {
        summary.frames_planned =
            summary.frames_processed + summary.frames_skipped + summary.frames_without_calibration;
    }
    if summary.frames_processed == 0 {
        return Err(RunError::NoFrames {
            recording: name,
            reason: match (summary.skipped.first(), summary.frames_without_calibration) {
                (Some(s), _) => s.clone(),
                (None, n) if n > 0 => format!("{n} frames arrived before any calibration"),
                (None, _) => "it delivered none".into(),
            },
        });
    }
    summary.mean_stage_ms = summary.mean_stage_ms.mean(summary.frames_processed);
    summary.mean_frame_ms = busy.as_secs_f64() * 1e3 / summary.frames_processed as f64;
    summary.processing_fps = summary.frames_processed as f64 / t0.elapsed().as_secs_f64().max(1e-9);
    for s in sinks.iter_mut() {
        s.finish(&summary)?;
    }
    Ok(summary)
}
