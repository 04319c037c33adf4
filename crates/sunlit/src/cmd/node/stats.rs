//! `sunlit node run --stats FILE`: the node's counters as JSON, rewritten every second by a thread of its own
//! (so the file stays current while no frame arrives). The same thread asks DDS about refused matches (an
//! incompatible QoS): a node that never receives a frame is exactly the one that must say why.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{channel, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use sunlit_core::Frame;
use sunlit_io::ros2::camera::CameraCounters;
use sunlit_io::ros2::MatchProblem;
use sunlit_pipeline::{FrameResult, Pipeline, RunError, Sink, Skip};

/// User + system CPU seconds of this process (Linux `/proc/self/stat`; 0 elsewhere).
fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // fields after the `(comm)`: state is field 3; utime 14, stime 15 (1-based)
    let rest = s.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = 100.0; // USER_HZ on Linux
    let g = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (g(11) + g(12)) / tick
}

/// What the run loop tells the stats.
#[derive(Default)]
struct RunCounts {
    frames_processed: usize,
    frames_without_calibration: usize,
    decode_errors: usize,
    /// Processing time of each frame (ms): the sum of its pipeline stages.
    times_ms: Vec<f64>,
}

#[derive(serde::Serialize)]
struct NodeStats<'a> {
    images_received: &'a BTreeMap<String, usize>,
    decode_errors: usize,
    take_errors: usize,
    frames_processed: usize,
    /// Complete frames not processed because a newer one was waiting (the node keeps up with the camera).
    frames_dropped_behind: usize,
    /// Frames skipped because the calibration (`camera_info`, `/tf_static`) was not complete yet.
    frames_without_calibration: usize,
    /// `CameraInfo` messages rejected (size disagreeing with the images, unusable model); each is waited past.
    camera_info_rejected: usize,
    /// Frames whose registered depth / cloud were not published: the previous ones were still being sent.
    extras_skipped_busy: usize,
    /// Remote endpoints DDS refused to match with ours, per topic (an incompatible QoS policy or message type;
    /// each is warned about once).
    qos_incompatible: &'a BTreeMap<String, usize>,
    /// `--calib FILE`, or the topics the calibration was built from.
    calibration: &'a str,
    mean_process_ms: f64,
    median_process_ms: f64,
    /// Depth image stamp → received by this node's DDS reader (the transport, before any queueing in the node),
    /// over the latest depth images.
    median_receive_ms: f64,
    p95_receive_ms: f64,
    cpu_percent: f64,
    wall_s: f64,
}

/// The stats sink: counts what the run loop reports; its thread writes the file.
pub struct Stats {
    run: Arc<Mutex<RunCounts>>,
    /// Dropped when the sink is: the writer thread then ends.
    _stop: Sender<()>,
    /// Depth detector warnings already told.
    warned: sunlit_pipeline::WarnOnce,
}

impl Stats {
    /// Every second: `check_matching` (which warns), then `path` rewritten (when given).
    pub fn start(
        path: Option<PathBuf>,
        calibration: String,
        camera: Arc<Mutex<CameraCounters>>,
        extras_skipped: Arc<AtomicUsize>,
        mut check_matching: Box<dyn FnMut() -> Vec<MatchProblem> + Send>,
    ) -> Self {
        let run = Arc::new(Mutex::new(RunCounts::default()));
        let (tx, rx) = channel::<()>();
        let (r, e) = (run.clone(), extras_skipped.clone());
        let (t0, cpu0) = (Instant::now(), cpu_seconds());
        std::thread::spawn(move || {
            let mut warned = false;
            let mut incompatible: BTreeMap<String, usize> = BTreeMap::new();
            loop {
                match rx.recv_timeout(Duration::from_secs(1)) {
                    Err(RecvTimeoutError::Timeout) => {}
                    _ => return,
                }
                for p in check_matching() {
                    *incompatible.entry(p.topic).or_default() += 1;
                }
                let Some(path) = &path else { continue };
                let json = {
                    let (Ok(run), Ok(cam)) = (r.lock(), camera.lock()) else {
                        return;
                    };
                    let sorted = |v: &mut Vec<f64>| v.sort_by(|a, b| a.total_cmp(b));
                    let mut t = run.times_ms.clone();
                    sorted(&mut t);
                    let mut rx_ms: Vec<f64> = cam.receive_ms.iter().copied().collect();
                    sorted(&mut rx_ms);
                    let wall_s = t0.elapsed().as_secs_f64();
                    serde_json::to_string_pretty(&NodeStats {
                        images_received: &cam.images_received,
                        decode_errors: run.decode_errors,
                        take_errors: cam.take_errors,
                        frames_processed: run.frames_processed,
                        frames_dropped_behind: cam.frames_dropped_behind,
                        frames_without_calibration: run.frames_without_calibration,
                        camera_info_rejected: cam.camera_info_rejected,
                        extras_skipped_busy: e.load(Ordering::Relaxed),
                        qos_incompatible: &incompatible,
                        calibration: &calibration,
                        mean_process_ms: t.iter().sum::<f64>() / t.len().max(1) as f64,
                        median_process_ms: t.get(t.len() / 2).copied().unwrap_or(0.0),
                        median_receive_ms: rx_ms.get(rx_ms.len() / 2).copied().unwrap_or(0.0),
                        p95_receive_ms: rx_ms.get(rx_ms.len() * 95 / 100).copied().unwrap_or(0.0),
                        cpu_percent: 100.0 * (cpu_seconds() - cpu0) / wall_s.max(1e-9),
                        wall_s,
                    })
                };
                let written = json.map_err(|e| e.to_string()).and_then(|j| {
                    sunlit_io::image_io::write_atomic(path, j.as_bytes()).map_err(|e| e.to_string())
                });
                if let Err(e) = written {
                    if !warned {
                        eprintln!("warning: --stats {}: {e}", path.display());
                        warned = true;
                    }
                }
            }
        });
        Self {
            run,
            _stop: tx,
            warned: Default::default(),
        }
    }

    fn count(&self, f: impl FnOnce(&mut RunCounts)) {
        if let Ok(mut r) = self.run.lock() {
            f(&mut r);
        }
    }
}

impl Sink for Stats {
    fn frame(&mut self, _: &Frame, r: &FrameResult, _: &mut Pipeline) -> Result<(), RunError> {
        let ms = r.timings_ms.total();
        for w in self.warned.new_depth_warnings(r) {
            eprintln!("warning: frame {}: {w} (counted in --stats)", r.frame);
        }
        self.count(|c| {
            c.frames_processed += 1;
            c.times_ms.push(ms);
        });
        Ok(())
    }

    fn skipped(&mut self, _: usize, why: Skip<'_>) {
        match why {
            Skip::NoCalibration => self.count(|c| c.frames_without_calibration += 1),
            Skip::Undecodable(e) => {
                eprintln!("warning: frame skipped: {e}");
                self.count(|c| c.decode_errors += 1)
            }
        }
    }
}
