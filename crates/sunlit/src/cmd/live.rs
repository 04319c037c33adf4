//! Live frame sources for `sunlit run --device` and `sunlit record`: the device options, the synthetic camera
//! (the demo scene streamed in real time), limits (frames, seconds, Ctrl-C) and opening a device by name.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use sunlit_camera::RgbdCalibration;
use sunlit_core::Frame;
use sunlit_io::calib::SizeHint;
use sunlit_io::stream::FrameStream;
use sunlit_io::IoError;
use sunlit_pipeline::demo;

/// A live camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DeviceKind {
    /// Kinect v2 through libfreenect2 (build with `--features freenect2`).
    Kinect2,
    /// The demo's greenhouse scene rendered in real time at 15 fps, as if it were a camera.
    Synthetic,
}

/// libfreenect2's depth decoding pipeline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PipelineArg {
    Cpu,
    Opengl,
    Opencl,
    Cuda,
}

/// Which live camera, and how to open it.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct DeviceArgs {
    /// A live camera instead of a recording.
    #[arg(long, value_enum)]
    pub device: Option<DeviceKind>,
    /// Serial number of the Kinect v2 to open (default: the first one found).
    #[arg(long, requires = "device")]
    pub serial: Option<String>,
    /// libfreenect2's depth pipeline (those libfreenect2 was built with).
    #[arg(long, value_enum, requires = "device")]
    pub pipeline: Option<PipelineArg>,
    /// A live camera that delivers no frame for this long has stopped (milliseconds).
    #[arg(long, default_value_t = 3000)]
    pub device_timeout_ms: u64,
}

/// When a stream stops early.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct LimitArgs {
    /// Stop after this many frames.
    #[arg(long)]
    pub frames: Option<usize>,
    /// Stop after this many seconds.
    #[arg(long)]
    pub seconds: Option<f64>,
}

/// Opens the live camera `args` names.
pub fn open_device(kind: DeviceKind, args: &DeviceArgs) -> anyhow::Result<Box<dyn FrameStream>> {
    match kind {
        DeviceKind::Synthetic => {
            anyhow::ensure!(
                args.serial.is_none() && args.pipeline.is_none(),
                "--serial and --pipeline are options of --device kinect2"
            );
            Ok(Box::new(SyntheticCamera::new(15.0, (960, 540))))
        }
        DeviceKind::Kinect2 => open_kinect2(args),
    }
}

#[cfg(feature = "freenect2")]
fn open_kinect2(args: &DeviceArgs) -> anyhow::Result<Box<dyn FrameStream>> {
    use sunlit_io::kinect2::{Kinect2, Kinect2Options, Pipeline};
    if sunlit_io::kinect2::BUILT_WITH_STANDIN {
        eprintln!(
            "warning: built against Sunlit's libfreenect2 stand-in (SUNLIT_FREENECT2_STANDIN): synthetic frames, no device"
        );
    }
    let opts = Kinect2Options {
        serial: args.serial.clone(),
        pipeline: match args.pipeline.unwrap_or(PipelineArg::Cpu) {
            PipelineArg::Cpu => Pipeline::Cpu,
            PipelineArg::Opengl => Pipeline::OpenGl,
            PipelineArg::Opencl => Pipeline::OpenCl,
            PipelineArg::Cuda => Pipeline::Cuda,
        },
        timeout: Duration::from_millis(args.device_timeout_ms.max(1)),
    };
    Ok(Box::new(Kinect2::open(&opts)?))
}

#[cfg(not(feature = "freenect2"))]
fn open_kinect2(_: &DeviceArgs) -> anyhow::Result<Box<dyn FrameStream>> {
    anyhow::bail!(
        "--device kinect2: this sunlit was built without Kinect v2 support; install libfreenect2 and rebuild with \
         `--features freenect2` (README, \"Live Kinect v2\")"
    )
}

/// Set by SIGINT (Ctrl-C); checked between frames so a stop never leaves half a frame.
static STOP: AtomicBool = AtomicBool::new(false);

#[cfg(unix)]
extern "C" fn on_sigint(_: libc::c_int) {
    STOP.store(true, Ordering::SeqCst);
    // A second Ctrl-C kills as usual. signal() and atomic stores are async-signal-safe.
    // SAFETY: restores the default disposition of SIGINT; no Rust state is touched.
    unsafe {
        libc::signal(libc::SIGINT, libc::SIG_DFL);
    }
}

/// Makes the first Ctrl-C stop [`Limited`] streams cleanly (at a frame boundary) instead of killing the process.
pub fn stop_on_ctrl_c() {
    #[cfg(unix)]
    // SAFETY: `on_sigint` only stores to an atomic and calls signal(), both async-signal-safe.
    unsafe {
        libc::signal(
            libc::SIGINT,
            on_sigint as extern "C" fn(libc::c_int) as libc::sighandler_t,
        );
    }
}

/// Whether Ctrl-C was pressed.
pub fn stopped() -> bool {
    STOP.load(Ordering::SeqCst)
}

/// A stream that ends after a number of frames, a duration, or Ctrl-C, whichever comes first.
pub struct Limited {
    inner: Box<dyn FrameStream>,
    frames_left: Option<usize>,
    deadline: Option<Instant>,
    seconds: Option<f64>,
}

impl LimitArgs {
    pub fn validate(&self) -> anyhow::Result<()> {
        if let Some(s) = self.seconds {
            anyhow::ensure!(
                s.is_finite() && s > 0.0 && s < 1e9,
                "--seconds must be a positive number, got {s}"
            );
        }
        anyhow::ensure!(self.frames != Some(0), "--frames must be at least 1");
        Ok(())
    }
}

impl Limited {
    pub fn new(inner: Box<dyn FrameStream>, limits: &LimitArgs) -> anyhow::Result<Self> {
        limits.validate()?;
        Ok(Self {
            inner,
            frames_left: limits.frames,
            deadline: None,
            seconds: limits.seconds,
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
    fn next_frame(&mut self) -> sunlit_io::Result<Option<Frame>> {
        // the clock starts at the first request, after opening (a device may take seconds to open)
        let deadline = *self.deadline.get_or_insert_with(|| {
            Instant::now() + Duration::from_secs_f64(self.seconds.unwrap_or(1e9))
        });
        if stopped() || self.frames_left == Some(0) || Instant::now() >= deadline {
            return Ok(None);
        }
        let r = self.inner.next_frame();
        if let (Ok(Some(_)), Some(n)) = (&r, self.frames_left.as_mut()) {
            *n -= 1;
        }
        r
    }
}

/// The demo scene as a live camera: frames rendered in real time at `fps` (colour with every frame), stamped with
/// the wall clock; the 6-second scene repeats.
pub struct SyntheticCamera {
    calib: RgbdCalibration,
    fps: f64,
    index: usize,
    start: Option<(Instant, u64)>,
}

impl SyntheticCamera {
    pub fn new(fps: f64, color_size: (usize, usize)) -> Self {
        Self {
            calib: demo::calibration(color_size.0, color_size.1),
            fps,
            index: 0,
            start: None,
        }
    }
}

fn unix_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

impl FrameStream for SyntheticCamera {
    fn name(&self) -> &str {
        "synthetic camera"
    }
    fn calibration(&self) -> Option<&RgbdCalibration> {
        Some(&self.calib)
    }
    fn sizes(&self) -> SizeHint {
        SizeHint {
            color: Some((self.calib.color.width(), self.calib.color.height())),
            depth: Some((self.calib.depth.width(), self.calib.depth.height())),
        }
    }
    fn remaining(&self) -> Option<usize> {
        None
    }
    fn next_frame(&mut self) -> sunlit_io::Result<Option<Frame>> {
        let (t0, ns0) = *self
            .start
            .get_or_insert_with(|| (Instant::now(), unix_ns()));
        let offset = Duration::from_secs_f64(self.index as f64 / self.fps);
        // a camera does not deliver early: wait for the frame's time
        if let Some(wait) = (t0 + offset).checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        let scene_t = offset.as_secs_f64() % demo::DURATION_S;
        let f = demo::render_frame(&self.calib, self.index, scene_t, true).map_err(|e| {
            IoError::Device {
                device: self.name().into(),
                reason: e.to_string(),
            }
        })?;
        let mut frame = f.frame;
        frame.timestamp_ns = ns0 + offset.as_nanos() as u64;
        self.index += 1;
        Ok(Some(frame))
    }
}
