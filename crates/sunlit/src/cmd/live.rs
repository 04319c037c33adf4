//! Live frame sources for `sunlit run --device` and `sunlit record`: the device options, opening a device by name
//! (a Kinect v2, or the demo scene as a synthetic camera), and the limits that end a live stream (frames, seconds,
//! Ctrl-C; `sunlit_io::stream::Limited`).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use sunlit_io::stream::{FrameStream, Limited};
use sunlit_pipeline::demo::SyntheticCamera;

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
        timeout: std::time::Duration::from_millis(args.device_timeout_ms.max(1)),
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
static STOP: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();

fn stop_flag() -> Arc<AtomicBool> {
    STOP.get_or_init(|| Arc::new(AtomicBool::new(false)))
        .clone()
}

#[cfg(unix)]
extern "C" fn on_sigint(_: libc::c_int) {
    if let Some(s) = STOP.get() {
        s.store(true, Ordering::SeqCst);
    }
    // A second Ctrl-C kills as usual. signal() and atomic stores are async-signal-safe.
    // SAFETY: restores the default disposition of SIGINT; no Rust state is touched.
    unsafe {
        libc::signal(libc::SIGINT, libc::SIG_DFL);
    }
}

/// `inner`, ended cleanly at a frame boundary by the first Ctrl-C (which this installs).
pub fn stoppable(inner: Box<dyn FrameStream>) -> anyhow::Result<Limited> {
    stop_on_ctrl_c();
    Ok(Limited::new(inner, None, None, stop_flag())?)
}

/// Makes the first Ctrl-C stop [`Limited`] streams cleanly (at a frame boundary) instead of killing the process.
pub fn stop_on_ctrl_c() {
    stop_flag();
    #[cfg(unix)]
    // SAFETY: `on_sigint` only stores to an atomic (created above, before the handler is installed) and calls
    // signal(), both async-signal-safe.
    unsafe {
        libc::signal(
            libc::SIGINT,
            on_sigint as extern "C" fn(libc::c_int) as libc::sighandler_t,
        );
    }
}

/// Whether Ctrl-C was pressed.
pub fn stopped() -> bool {
    stop_flag().load(Ordering::SeqCst)
}

impl LimitArgs {
    /// Checks the limits before anything opens.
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

    /// `inner`, ended by these limits or Ctrl-C.
    pub fn apply(&self, inner: Box<dyn FrameStream>) -> anyhow::Result<Limited> {
        self.validate()?;
        Ok(Limited::new(inner, self.frames, self.seconds, stop_flag())?)
    }
}
