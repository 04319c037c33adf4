//! The frame-source interface shared by recordings and live cameras.
//!
//! A [`FrameStream`] hands out paired [`Frame`]s one at a time, in capture order. A recording walks its pairing
//! plan ([`RecordingStream`]); a live camera (feature `freenect2`: `crate::kinect2`) waits for the device; camera
//! topics (feature `ros2`: `crate::ros2::camera`) wait for their messages. [`Limited`] stops any of them early,
//! [`Retimed`] plays a recording at its own pace. The consumers (the run loop, `sunlit record`) see no difference.

use crate::calib::SizeHint;
use crate::recording::{FramePlan, Recording};
use crate::{IoError, Result};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use sunlit_camera::RgbdCalibration;
use sunlit_core::Frame;

/// A source of paired frames: a recording walked in order, or a live camera.
///
/// `next_frame` returns `Ok(None)` when the source has ended. An `Err` concerns one frame (an undecodable file);
/// the stream stays usable and the next call moves on — except [`IoError::Device`], after which a live source
/// cannot go on (see [`IoError::ends_stream`]).
pub trait FrameStream: Send {
    /// What the frames come from (a path, a device and its serial number), for messages.
    fn name(&self) -> &str;
    /// The rig's calibration the source carries (a recording's file, a device's factory parameters), if any.
    fn calibration(&self) -> Option<&RgbdCalibration>;
    /// Image sizes, where known before the first frame.
    fn sizes(&self) -> SizeHint;
    /// How many frames are left, where known (recordings); `None` for live sources.
    fn remaining(&self) -> Option<usize>;
    /// The next frame, in capture order.
    fn next_frame(&mut self) -> Result<Option<Frame>>;
    /// Whether a consumer should read this source on its processing thread rather than queue frames ahead: a
    /// live source that keeps only the newest frame (a ROS 2 subscription) says yes, so none waits in a queue.
    fn prefers_latest(&self) -> bool {
        false
    }
    /// The source's own counters (frames received, dropped, incomplete), for a run's summary.
    fn counters(&self) -> std::collections::BTreeMap<String, u64> {
        Default::default()
    }
    /// Whether the source ended early because it was told to stop (Ctrl-C, a frame or time limit) rather than
    /// because it ran out of frames.
    fn interrupted(&self) -> bool {
        false
    }
}

/// A recording as a [`FrameStream`]: the frames of a pairing plan, decoded one by one.
///
/// ```no_run
/// use sunlit_io::recording::{Recording, Stream};
/// use sunlit_io::stream::{FrameStream, RecordingStream};
/// # fn main() -> sunlit_io::Result<()> {
/// let rec = Recording::open(std::path::Path::new("rec"))?;
/// let (plans, _) = rec.pair(Stream::Depth, &[Stream::Ir, Stream::Color], 30_000_000)?;
/// let mut s = RecordingStream::new(rec, plans, None);
/// while let Some(frame) = s.next_frame()? {
///     println!("{}", frame.timestamp_ns);
/// }
/// # Ok(()) }
/// ```
#[derive(Debug, Clone)]
pub struct RecordingStream {
    rec: Recording,
    plans: Vec<FramePlan>,
    next: usize,
    calibration: Option<RgbdCalibration>,
    name: String,
}

impl RecordingStream {
    /// Streams `plans` (from [`Recording::pair`], possibly filtered) of `rec`, with the calibration to report.
    pub fn new(
        rec: Recording,
        plans: Vec<FramePlan>,
        calibration: Option<RgbdCalibration>,
    ) -> Self {
        let name = rec.root.display().to_string();
        Self {
            rec,
            plans,
            next: 0,
            calibration,
            name,
        }
    }

    /// The recording streamed.
    pub fn recording(&self) -> &Recording {
        &self.rec
    }
}

impl FrameStream for RecordingStream {
    fn name(&self) -> &str {
        &self.name
    }
    fn calibration(&self) -> Option<&RgbdCalibration> {
        self.calibration.as_ref()
    }
    fn sizes(&self) -> SizeHint {
        SizeHint::default()
    }
    fn remaining(&self) -> Option<usize> {
        Some(self.plans.len() - self.next)
    }
    fn next_frame(&mut self) -> Result<Option<Frame>> {
        let Some(plan) = self.plans.get(self.next) else {
            return Ok(None);
        };
        // Advance first: a frame that fails to decode is skipped, not retried.
        self.next += 1;
        self.rec.load(plan).map(Some)
    }
}

/// A stream that ends after a number of frames, a duration (counted from its first frame request), or when `stop`
/// is set (e.g. by Ctrl-C), whichever comes first; then [`FrameStream::interrupted`] says so.
pub struct Limited {
    inner: Box<dyn FrameStream>,
    frames_left: Option<usize>,
    seconds: Option<f64>,
    deadline: Option<Instant>,
    stop: Arc<AtomicBool>,
    interrupted: bool,
}

impl Limited {
    /// `inner`, stopped after `frames` frames or `seconds` seconds, or when `stop` is set. A limit of zero frames
    /// or a duration that is not a positive number of seconds is refused.
    pub fn new(
        inner: Box<dyn FrameStream>,
        frames: Option<usize>,
        seconds: Option<f64>,
        stop: Arc<AtomicBool>,
    ) -> Result<Self> {
        if frames == Some(0) {
            return Err(IoError::Invalid {
                path: inner.name().into(),
                reason: "a frame limit must be at least 1".into(),
            });
        }
        if let Some(s) = seconds {
            if !(s.is_finite() && s > 0.0 && s < 1e9) {
                return Err(IoError::Invalid {
                    path: inner.name().into(),
                    reason: format!("a time limit must be a positive number of seconds, got {s}"),
                });
            }
        }
        Ok(Self {
            inner,
            frames_left: frames,
            seconds,
            deadline: None,
            stop,
            interrupted: false,
        })
    }
}

impl FrameStream for Limited {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn calibration(&self) -> Option<&RgbdCalibration> {
        self.inner.calibration()
    }
    fn sizes(&self) -> SizeHint {
        self.inner.sizes()
    }
    fn remaining(&self) -> Option<usize> {
        match (self.inner.remaining(), self.frames_left) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }
    fn prefers_latest(&self) -> bool {
        self.inner.prefers_latest()
    }
    fn counters(&self) -> BTreeMap<String, u64> {
        self.inner.counters()
    }
    fn interrupted(&self) -> bool {
        self.interrupted || self.inner.interrupted()
    }
    fn next_frame(&mut self) -> Result<Option<Frame>> {
        // the clock starts at the first request, after opening (a device may take seconds to open)
        let seconds = self.seconds;
        let deadline = *self.deadline.get_or_insert_with(|| {
            Instant::now() + Duration::from_secs_f64(seconds.unwrap_or(1e9))
        });
        if self.stop.load(Ordering::SeqCst)
            || self.frames_left == Some(0)
            || Instant::now() >= deadline
        {
            self.interrupted = true;
            return Ok(None);
        }
        let r = self.inner.next_frame();
        if let (Ok(Some(_)), Some(n)) = (&r, self.frames_left.as_mut()) {
            *n -= 1;
        }
        r
    }
}

/// A recording played at its own pace, stamped with the wall clock from its first frame on: a recording as if it
/// were a live camera.
pub struct Retimed {
    inner: Box<dyn FrameStream>,
    first: Option<(u64, Instant, u64)>,
}

impl Retimed {
    /// `inner`, retimed.
    pub fn new(inner: Box<dyn FrameStream>) -> Self {
        Self { inner, first: None }
    }
}

impl FrameStream for Retimed {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn calibration(&self) -> Option<&RgbdCalibration> {
        self.inner.calibration()
    }
    fn sizes(&self) -> SizeHint {
        self.inner.sizes()
    }
    fn remaining(&self) -> Option<usize> {
        self.inner.remaining()
    }
    fn counters(&self) -> BTreeMap<String, u64> {
        self.inner.counters()
    }
    fn next_frame(&mut self) -> Result<Option<Frame>> {
        let Some(mut f) = self.inner.next_frame()? else {
            return Ok(None);
        };
        let (t0, start, wall0) = *self
            .first
            .get_or_insert_with(|| (f.timestamp_ns, Instant::now(), unix_ns()));
        let offset = f.timestamp_ns.saturating_sub(t0);
        if let Some(wait) =
            (start + Duration::from_nanos(offset)).checked_duration_since(Instant::now())
        {
            std::thread::sleep(wait);
        }
        f.timestamp_ns = wall0 + offset;
        Ok(Some(f))
    }
}

/// The wall clock (ns since the Unix epoch; 0 before it).
pub fn unix_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

impl IoError {
    /// Whether a [`FrameStream`] cannot go on after this error (a device that stopped delivering).
    pub fn ends_stream(&self) -> bool {
        matches!(self, IoError::Device { .. })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::{RecordingWriter, Stream};
    use sunlit_core::{DepthMm, Image};
    use sunlit_testdata::TempDir;

    #[test]
    fn a_recording_streams_its_plan_and_skips_a_bad_frame() {
        let dir = TempDir::new("stream");
        let mut w = RecordingWriter::create(dir.path()).unwrap();
        for k in 0..3u64 {
            let d = Image::<DepthMm>::filled(4, 3, 100 + k as u16);
            w.write_stream(Stream::Depth, 10 + k, Some(&d)).unwrap();
        }
        std::fs::write(dir.path().join("depth").join("11.png"), b"not a png").unwrap();
        let rec = Recording::open(dir.path()).unwrap();
        let (plans, _) = rec.pair(Stream::Depth, &[], 0).unwrap();
        let mut s = RecordingStream::new(rec, plans, None);
        assert_eq!(s.remaining(), Some(3));
        assert_eq!(s.next_frame().unwrap().unwrap().timestamp_ns, 10);
        let e = s.next_frame().unwrap_err();
        assert!(e.to_string().contains("11.png") && !e.ends_stream(), "{e}");
        let f = s.next_frame().unwrap().unwrap();
        assert_eq!((f.index, f.depth_mm.unwrap().get(0, 0)), (2, Some(102)));
        assert!(s.next_frame().unwrap().is_none());
        assert_eq!(s.remaining(), Some(0));
    }
}
