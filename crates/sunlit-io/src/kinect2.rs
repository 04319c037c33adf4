//! A live Kinect v2 through libfreenect2 (feature `freenect2`), as a [`FrameStream`].
//!
//! libfreenect2 is C++; `freenect2/shim.cpp` gives it a C API (built by `build.rs` only with this feature). The
//! shim hands out views of libfreenect2's frames; the conversions are here, in safe Rust:
//! - colour BGRX (or RGBX) 1920x1080 → [`Rgb8`];
//! - IR float 512x424 → [`Ir16`], rounded and clamped to 0..=65535 (NaN → 0);
//! - depth float millimetres 512x424 → [`DepthMm`], rounded; NaN, infinite, ≤ 0 or > 65535 → 0 (no measurement);
//! - timestamps: the device clock (32-bit, wraps every 6.2 days) unwrapped and anchored to the host's wall clock
//!   at the first frame, so they are nanoseconds since the UNIX epoch and never go back. A tick is 0.125 ms
//!   (libfreenect2's header says "roughly or exactly 0.1 millisecond"; measured against a stopwatch in its issue
//!   #849: 266/267 ticks between frames at 30 Hz). All three images of a set carry the ToF frame's time (colour is
//!   exposed a few ms apart).
//! - a frame libfreenect2 delivers marked failed (`Frame::status` ≠ 0: its OpenCL / CUDA pipelines do that when a
//!   packet does not decode) is an error for that frame set only; the stream goes on.
//!
//! Images are kept as libfreenect2 delivers them, mirrored left-right like its Protonect viewer (iai_kinect2's
//! bridge flips them), with factory parameters that match that orientation.
//!
//! Factory calibration ([`calibration_from_factory`]): the ToF camera is the IR parameters (pinhole + k1, k2, k3,
//! p1, p2: the same Brown–Conrady model as Sunlit's). The colour camera's factory parameters are a pinhole without
//! distortion plus libfreenect2's depth→colour mapping: a cubic polynomial from depth to colour coordinates at a
//! reference depth (`shift_d`, mm) and a horizontal disparity term `shift_m / z`. That is not a rigid pose; Sunlit
//! uses its pinhole part, an identity rotation and a translation of `shift_m` mm along x (the disparity term is
//! exactly that baseline), and ignores the polynomial (its rotation and lens terms; how far off that registers
//! has not been measured). Calibrate the rig (`sunlit calibrate stereo`) and pass `--calib` where that matters.
//!
//! Tested against Sunlit's stand-in for libfreenect2 (`freenect2/standin/`, `SUNLIT_FREENECT2_STANDIN=1`),
//! written from libfreenect2's API documentation — not against the real library or a device.

use crate::calib::SizeHint;
use crate::stream::FrameStream;
use crate::{IoError, Result};
use std::ffi::{c_char, c_int, CStr, CString};
use std::path::PathBuf;
use std::ptr::NonNull;
use std::time::{Duration, SystemTime, UNIX_EPOCH};
use sunlit_camera::{
    CameraError, CameraModel, Distortion, Intrinsics, RgbdCalibration, RigidTransform,
};
use sunlit_core::{DepthMm, Frame, Image, Ir16, Rgb8};

/// Whether this build links Sunlit's stand-in instead of libfreenect2 (`SUNLIT_FREENECT2_STANDIN=1`).
pub const BUILT_WITH_STANDIN: bool = cfg!(sunlit_freenect2_standin);

/// Kinect v2 colour size.
pub const COLOR_SIZE: (usize, usize) = (1920, 1080);
/// Kinect v2 ToF (depth and IR) size.
pub const TOF_SIZE: (usize, usize) = (512, 424);

mod ffi {
    use std::ffi::{c_char, c_int};

    pub const OK: c_int = 0;
    pub const PIPELINE_UNAVAILABLE: c_int = 3;
    pub const TIMEOUT: c_int = 5;

    /// Opaque device handle of the shim.
    #[repr(C)]
    pub struct Device {
        _private: [u8; 0],
    }

    #[repr(C)]
    #[derive(Clone, Copy)]
    pub struct Image {
        pub width: usize,
        pub height: usize,
        pub bytes_per_pixel: usize,
        pub data: *const u8,
        pub timestamp: u32,
        pub sequence: u32,
        pub status: u32,
        pub format: c_int,
    }

    #[repr(C)]
    pub struct FrameSet {
        pub color: Image,
        pub ir: Image,
        pub depth: Image,
    }

    pub use super::{ColorParams, IrParams};

    extern "C" {
        pub fn sl_fn2_open(
            serial: *const c_char,
            pipeline: c_int,
            quiet: c_int,
            out: *mut *mut Device,
            err: *mut c_char,
            err_len: usize,
        ) -> c_int;
        pub fn sl_fn2_serial(d: *const Device, buf: *mut c_char, len: usize) -> c_int;
        pub fn sl_fn2_params(d: *mut Device, ir: *mut IrParams, color: *mut ColorParams) -> c_int;
        pub fn sl_fn2_wait(
            d: *mut Device,
            timeout_ms: c_int,
            out: *mut FrameSet,
            err: *mut c_char,
            err_len: usize,
        ) -> c_int;
        pub fn sl_fn2_release(d: *mut Device);
        pub fn sl_fn2_close(d: *mut Device);
    }
}

/// libfreenect2's depth decoding pipeline (which exist depends on how libfreenect2 was built).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Pipeline {
    /// `CpuPacketPipeline` (always built).
    #[default]
    Cpu,
    /// `OpenGLPacketPipeline`.
    OpenGl,
    /// `OpenCLPacketPipeline`.
    OpenCl,
    /// `CudaPacketPipeline`.
    Cuda,
}

impl Pipeline {
    /// Lowercase name, as the CLI takes it (`cpu`, `opengl`, `opencl`, `cuda`).
    pub fn name(&self) -> &'static str {
        match self {
            Pipeline::Cpu => "cpu",
            Pipeline::OpenGl => "opengl",
            Pipeline::OpenCl => "opencl",
            Pipeline::Cuda => "cuda",
        }
    }
}

/// How to open a Kinect v2.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Kinect2Options {
    /// Serial number; `None`: the first device found.
    pub serial: Option<String>,
    /// The depth decoding pipeline.
    pub pipeline: Pipeline,
    /// A device that delivers no frame set for this long has stopped ([`IoError::Device`]).
    pub timeout: Duration,
}

impl Default for Kinect2Options {
    fn default() -> Self {
        Self {
            serial: None,
            pipeline: Pipeline::Cpu,
            timeout: Duration::from_secs(3),
        }
    }
}

/// The IR (ToF) camera's factory parameters (`Freenect2Device::IrCameraParams`). `repr(C)`: the shim fills it.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct IrParams {
    /// Focal length x, pixels (512x424 image).
    pub fx: f32,
    /// Focal length y, pixels.
    pub fy: f32,
    /// Principal point x, pixels.
    pub cx: f32,
    /// Principal point y, pixels.
    pub cy: f32,
    /// Radial distortion `k1`.
    pub k1: f32,
    /// Radial distortion `k2`.
    pub k2: f32,
    /// Radial distortion `k3`.
    pub k3: f32,
    /// Tangential distortion `p1`.
    pub p1: f32,
    /// Tangential distortion `p2`.
    pub p2: f32,
}

/// The colour camera's factory parameters (`Freenect2Device::ColorCameraParams`): pinhole, and the depth→colour
/// mapping polynomial's coefficients in libfreenect2's order (x3y0, x0y3, x2y1, x1y2, x2y0, x0y2, x1y1, x1y0, x0y1,
/// x0y0). `repr(C)`: the shim fills it.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ColorParams {
    /// Focal length x, pixels (1920x1080 image).
    pub fx: f32,
    /// Focal length y, pixels.
    pub fy: f32,
    /// Principal point x, pixels.
    pub cx: f32,
    /// Principal point y, pixels.
    pub cy: f32,
    /// Reference depth of the mapping polynomial, mm.
    pub shift_d: f32,
    /// Disparity numerator: colour x moves by `shift_m / z`; Sunlit reads it as the baseline, mm.
    pub shift_m: f32,
    /// Mapping polynomial for colour x, in the order above.
    pub mx: [f32; 10],
    /// Mapping polynomial for colour y, in the order above.
    pub my: [f32; 10],
}

/// Sunlit's calibration from a Kinect v2's factory parameters (see the module docs for what is approximated).
///
/// ```
/// use sunlit_io::kinect2::{calibration_from_factory, ColorParams, IrParams};
/// let ir = IrParams { fx: 365.0, fy: 365.0, cx: 256.0, cy: 212.0, k1: 0.09, k2: -0.27, k3: 0.09, p1: 0.0, p2: 0.0 };
/// let color = ColorParams { fx: 1081.4, fy: 1081.4, cx: 959.5, cy: 539.5, shift_d: 863.0, shift_m: 52.0,
///                           mx: [0.0; 10], my: [0.0; 10] };
/// let c = calibration_from_factory(&ir, &color).unwrap();
/// assert_eq!((c.depth.width(), c.color.width()), (512, 1920));
/// assert!((c.color_from_depth.translation()[0] - 0.052).abs() < 1e-9);
/// ```
pub fn calibration_from_factory(
    ir: &IrParams,
    color: &ColorParams,
) -> std::result::Result<RgbdCalibration, CameraError> {
    // the shortest decimal of each f32 (365.456, not 365.45599365234375): what the device stores, readably
    let f = |v: f32| v.to_string().parse::<f64>().unwrap_or(v as f64);
    let depth = CameraModel::new(
        Intrinsics::new(
            TOF_SIZE.0,
            TOF_SIZE.1,
            f(ir.fx),
            f(ir.fy),
            f(ir.cx),
            f(ir.cy),
        )?,
        Distortion::from_coeffs(
            &[f(ir.k1), f(ir.k2), f(ir.p1), f(ir.p2), f(ir.k3)],
            "IR distortion",
        )?,
    );
    let color_model = CameraModel::new(
        Intrinsics::new(
            COLOR_SIZE.0,
            COLOR_SIZE.1,
            f(color.fx),
            f(color.fy),
            f(color.cx),
            f(color.cy),
        )?,
        Distortion::default(),
    );
    let baseline_m = f(color.shift_m) / 1000.0;
    if !baseline_m.is_finite() || baseline_m.abs() > 1.0 {
        return Err(CameraError::InvalidParameter {
            field: "shift_m".into(),
            reason: format!(
                "depth-to-colour shift {} mm is not plausible",
                color.shift_m
            ),
        });
    }
    Ok(RgbdCalibration {
        color: color_model,
        depth,
        color_from_depth: RigidTransform::from_translation([baseline_m, 0.0, 0.0]),
        depth_shift_mm: 0.0,
    })
}

fn f32_at(bytes: &[u8], i: usize) -> f32 {
    let mut b = [0u8; 4];
    b.copy_from_slice(&bytes[4 * i..4 * i + 4]);
    f32::from_ne_bytes(b)
}

/// libfreenect2 depth (float millimetres, native-endian bytes) → [`DepthMm`]; anything not a measurement is 0.
pub fn depth_from_float(
    width: usize,
    height: usize,
    bytes: &[u8],
) -> std::result::Result<Image<DepthMm>, sunlit_core::CoreError> {
    let n = (bytes.len() / 4).min(width.saturating_mul(height));
    let v = (0..n)
        .map(|i| {
            let d = f32_at(bytes, i);
            if d.is_finite() && d > 0.0 && d <= 65535.0 {
                d.round() as u16
            } else {
                0
            }
        })
        .collect();
    Image::from_vec(width, height, v)
}

/// libfreenect2 IR (float amplitude, native-endian bytes) → [`Ir16`], clamped to 0..=65535 (NaN → 0).
pub fn ir_from_float(
    width: usize,
    height: usize,
    bytes: &[u8],
) -> std::result::Result<Image<Ir16>, sunlit_core::CoreError> {
    let n = (bytes.len() / 4).min(width.saturating_mul(height));
    // `as` saturates and maps NaN to 0
    let v = (0..n)
        .map(|i| f32_at(bytes, i).round().clamp(0.0, 65535.0) as u16)
        .collect();
    Image::from_vec(width, height, v)
}

/// 4-byte colour pixels (BGRX, or RGBX when `rgbx`) → [`Rgb8`].
pub fn rgb_from_x4(
    width: usize,
    height: usize,
    bytes: &[u8],
    rgbx: bool,
) -> std::result::Result<Image<Rgb8>, sunlit_core::CoreError> {
    let n = (bytes.len() / 4).min(width.saturating_mul(height));
    let mut v = Vec::with_capacity(3 * n);
    for p in bytes[..4 * n].chunks_exact(4) {
        if rgbx {
            v.extend_from_slice(&p[..3]);
        } else {
            v.extend_from_slice(&[p[2], p[1], p[0]]);
        }
    }
    Image::from_vec(width, height, v)
}

/// The device clock (32-bit, 0.125 ms units) unwrapped and anchored to the host's clock at the first frame.
#[derive(Debug, Clone, Default)]
pub struct DeviceClock {
    first: Option<(u64, u64)>,
    last_raw: u32,
    wraps: u64,
    last_ns: u64,
}

impl DeviceClock {
    /// Nanoseconds for device timestamp `raw`, given the host's time now (ns since the epoch); never decreasing.
    pub fn to_ns(&mut self, raw: u32, host_ns: u64) -> u64 {
        const TICK_NS: u64 = 125_000;
        if self.first.is_some() && raw < self.last_raw && self.last_raw - raw > u32::MAX / 2 {
            self.wraps += 1;
        }
        self.last_raw = raw;
        let ticks = self.wraps * (u32::MAX as u64 + 1) + raw as u64;
        let (t0, h0) = *self.first.get_or_insert((ticks, host_ns));
        let ns = h0 + ticks.saturating_sub(t0) * TICK_NS;
        // a set delivered out of order must not step back in time
        self.last_ns = self.last_ns.max(ns);
        self.last_ns
    }
}

fn message(buf: &[c_char]) -> String {
    let bytes: Vec<u8> = buf.iter().map(|&c| c as u8).collect();
    CStr::from_bytes_until_nul(&bytes)
        .map(|c| c.to_string_lossy().into_owned())
        .unwrap_or_else(|_| String::from_utf8_lossy(&bytes).into_owned())
}

/// An open Kinect v2, streaming colour, IR and depth.
///
/// ```no_run
/// use sunlit_io::kinect2::{Kinect2, Kinect2Options};
/// use sunlit_io::stream::FrameStream;
/// # fn main() -> sunlit_io::Result<()> {
/// let mut k = Kinect2::open(&Kinect2Options::default())?;
/// let frame = k.next_frame()?.expect("a device stream does not end");
/// assert_eq!(frame.depth_mm.map(|d| d.size()), Some((512, 424)));
/// # Ok(()) }
/// ```
pub struct Kinect2 {
    dev: NonNull<ffi::Device>,
    name: String,
    serial: String,
    ir: IrParams,
    color: ColorParams,
    calibration: RgbdCalibration,
    timeout_ms: c_int,
    clock: DeviceClock,
    index: usize,
}

// SAFETY: the device handle is used through `&mut self` only (one thread at a time); libfreenect2's listener
// synchronises with its own USB and decoding threads.
unsafe impl Send for Kinect2 {}

impl Kinect2 {
    /// Opens and starts a device. No device, an unknown serial, a pipeline libfreenect2 lacks, or a device that will
    /// not start is an [`IoError::Device`] saying which.
    pub fn open(opts: &Kinect2Options) -> Result<Self> {
        let label = match &opts.serial {
            Some(s) => format!("Kinect v2 {s}"),
            None => "libfreenect2".to_string(),
        };
        let dev_err = |reason: String| IoError::Device {
            device: label.clone(),
            reason,
        };
        let serial = opts
            .serial
            .as_deref()
            .map(CString::new)
            .transpose()
            .map_err(|_| dev_err("serial number contains a NUL byte".into()))?;
        let pipeline = match opts.pipeline {
            Pipeline::Cpu => 0,
            Pipeline::OpenGl => 1,
            Pipeline::OpenCl => 2,
            Pipeline::Cuda => 3,
        };
        let timeout_ms = opts.timeout.as_millis().clamp(1, i32::MAX as u128) as c_int;
        let mut err = [0 as c_char; 512];
        let mut dev = std::ptr::null_mut();
        // SAFETY: `serial` outlives the call; `err` is writable for len - 1 bytes (the last stays NUL).
        let rc = unsafe {
            ffi::sl_fn2_open(
                serial.as_ref().map_or(std::ptr::null(), |s| s.as_ptr()),
                pipeline,
                1,
                &mut dev,
                err.as_mut_ptr(),
                err.len() - 1,
            )
        };
        let dev = match (rc, NonNull::new(dev)) {
            (ffi::OK, Some(d)) => d,
            (ffi::OK, None) => return Err(dev_err("libfreenect2 returned no device".into())),
            _ => {
                let mut m = message(&err);
                if rc == ffi::PIPELINE_UNAVAILABLE {
                    m = format!("{m} ({}; try cpu)", opts.pipeline.name());
                }
                return Err(dev_err(m));
            }
        };
        let mut sbuf = [0 as c_char; 128];
        let (mut ir, mut color) = (IrParams::default(), ColorParams::default());
        // SAFETY: `dev` is a live handle from sl_fn2_open; the buffers are writable for the lengths given.
        let (rs, rp) = unsafe {
            (
                ffi::sl_fn2_serial(dev.as_ptr(), sbuf.as_mut_ptr(), sbuf.len() - 1),
                ffi::sl_fn2_params(dev.as_ptr(), &mut ir, &mut color),
            )
        };
        let serial = if rs == ffi::OK {
            message(&sbuf)
        } else {
            String::new()
        };
        let name = format!("Kinect v2 {serial}");
        let close_with = |reason: String| {
            // SAFETY: closes the handle opened above, once.
            unsafe { ffi::sl_fn2_close(dev.as_ptr()) };
            IoError::Device {
                device: name.clone(),
                reason,
            }
        };
        if rp != ffi::OK {
            return Err(close_with("cannot read the factory parameters".into()));
        }
        let calibration = calibration_from_factory(&ir, &color)
            .map_err(|e| close_with(format!("factory parameters: {e}")))?;
        Ok(Self {
            dev,
            name,
            serial,
            ir,
            color,
            calibration,
            timeout_ms,
            clock: DeviceClock::default(),
            index: 0,
        })
    }

    /// The device's serial number (empty when libfreenect2 could not read it).
    pub fn serial(&self) -> &str {
        &self.serial
    }

    /// The factory parameters as read from the device.
    pub fn factory_params(&self) -> (IrParams, ColorParams) {
        (self.ir, self.color)
    }

    fn convert(&self, set: &ffi::FrameSet) -> Result<Frame> {
        let bad = |what: &str, found: String| IoError::Format {
            path: PathBuf::from(&self.name),
            expected: format!("a {what} frame as libfreenect2 documents it"),
            found,
        };
        // format codes of libfreenect2::Frame::Format
        const FLOAT: c_int = 2;
        const BGRX: c_int = 4;
        const RGBX: c_int = 5;
        let bytes = |what: &str, v: &ffi::Image, formats: &[c_int]| -> Result<&[u8]> {
            if v.data.is_null() {
                return Err(bad(what, "no frame".into()));
            }
            if v.status != 0 {
                return Err(bad(
                    what,
                    format!(
                        "a frame libfreenect2 marked failed (status {}: its pipeline could not decode the packet)",
                        v.status
                    ),
                ));
            }
            let len = v
                .width
                .checked_mul(v.height)
                .and_then(|n| n.checked_mul(4))
                .filter(|_| v.bytes_per_pixel == 4 && formats.contains(&v.format))
                .ok_or_else(|| {
                    bad(
                        what,
                        format!(
                            "{}x{}, {} bytes per pixel, format {}",
                            v.width, v.height, v.bytes_per_pixel, v.format
                        ),
                    )
                })?;
            // SAFETY: libfreenect2 frames hold width * height * bytes_per_pixel bytes at `data`, valid until
            // sl_fn2_release, which runs only after this slice is dropped (next_frame).
            Ok(unsafe { std::slice::from_raw_parts(v.data, len) })
        };
        let core = |e: sunlit_core::CoreError| IoError::Core {
            path: PathBuf::from(&self.name),
            source: e,
        };
        let c = &set.color;
        let color = rgb_from_x4(
            c.width,
            c.height,
            bytes("colour", c, &[BGRX, RGBX])?,
            c.format == RGBX,
        )
        .map_err(core)?;
        let ir = ir_from_float(set.ir.width, set.ir.height, bytes("IR", &set.ir, &[FLOAT])?)
            .map_err(core)?;
        let depth = depth_from_float(
            set.depth.width,
            set.depth.height,
            bytes("depth", &set.depth, &[FLOAT])?,
        )
        .map_err(core)?;
        Ok(Frame {
            index: self.index,
            timestamp_ns: 0,
            color: Some(color),
            depth_mm: Some(depth),
            ir: Some(ir),
        })
    }
}

impl FrameStream for Kinect2 {
    fn name(&self) -> &str {
        &self.name
    }
    fn calibration(&self) -> Option<&RgbdCalibration> {
        Some(&self.calibration)
    }
    fn sizes(&self) -> SizeHint {
        SizeHint {
            color: Some(COLOR_SIZE),
            depth: Some(TOF_SIZE),
        }
    }
    fn remaining(&self) -> Option<usize> {
        None
    }
    /// Waits for the next frame set. No set within the timeout is an [`IoError::Device`] (the stream ends); a set
    /// with an unexpected format is an error for that frame only.
    fn next_frame(&mut self) -> Result<Option<Frame>> {
        let mut set = ffi::FrameSet {
            color: empty_image(),
            ir: empty_image(),
            depth: empty_image(),
        };
        let mut err = [0 as c_char; 256];
        // SAFETY: `self.dev` is live until Drop; the shim fills `set` and at most len - 1 bytes of `err`.
        let rc = unsafe {
            ffi::sl_fn2_wait(
                self.dev.as_ptr(),
                self.timeout_ms,
                &mut set,
                err.as_mut_ptr(),
                err.len() - 1,
            )
        };
        if rc != ffi::OK {
            let m = message(&err);
            return Err(IoError::Device {
                device: self.name.clone(),
                reason: if rc == ffi::TIMEOUT {
                    format!("{m}: the device stopped delivering (unplugged, or USB 3 bandwidth)")
                } else {
                    m
                },
            });
        }
        let host_ns = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(0);
        let converted = self.convert(&set);
        let stamp = set.depth.timestamp;
        // SAFETY: the views in `set` are not used past this point.
        unsafe { ffi::sl_fn2_release(self.dev.as_ptr()) };
        let mut frame = converted?;
        frame.timestamp_ns = self.clock.to_ns(stamp, host_ns);
        self.index += 1;
        Ok(Some(frame))
    }
}

fn empty_image() -> ffi::Image {
    ffi::Image {
        width: 0,
        height: 0,
        bytes_per_pixel: 0,
        data: std::ptr::null(),
        timestamp: 0,
        sequence: 0,
        status: 0,
        format: 0,
    }
}

impl Drop for Kinect2 {
    fn drop(&mut self) {
        // SAFETY: the handle is live and closed exactly once, here.
        unsafe { ffi::sl_fn2_close(self.dev.as_ptr()) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floats(v: &[f32]) -> Vec<u8> {
        v.iter().flat_map(|f| f.to_ne_bytes()).collect()
    }

    #[test]
    fn conversions_clamp_and_reject_what_is_not_a_measurement() {
        let d = floats(&[
            f32::NAN,
            f32::INFINITY,
            -5.0,
            70000.0,
            0.4,
            1234.6,
            65535.0,
            0.0,
        ]);
        let img = depth_from_float(4, 2, &d).unwrap();
        assert_eq!(img.as_slice(), &[0, 0, 0, 0, 0, 1235, 65535, 0]);
        let ir = floats(&[
            -3.0,
            f32::NAN,
            1e6,
            65535.4,
            0.6,
            100.2,
            f32::NEG_INFINITY,
            7.5,
        ]);
        let img = ir_from_float(4, 2, &ir).unwrap();
        assert_eq!(img.as_slice(), &[0, 0, 65535, 65535, 1, 100, 0, 8]);
        let c = rgb_from_x4(2, 1, &[1, 2, 3, 255, 4, 5, 6, 255], false).unwrap();
        assert_eq!(c.as_slice(), &[3, 2, 1, 6, 5, 4]);
        let c = rgb_from_x4(2, 1, &[1, 2, 3, 255, 4, 5, 6, 255], true).unwrap();
        assert_eq!(c.as_slice(), &[1, 2, 3, 4, 5, 6]);
        // a short buffer is an error, not a panic
        assert!(depth_from_float(4, 2, &d[..12]).is_err());
        assert!(rgb_from_x4(3, 1, &[0; 5], false).is_err());
    }

    #[test]
    fn device_clock_unwraps_and_never_goes_back() {
        let mut c = DeviceClock::default();
        let h = 1_700_000_000_000_000_000;
        assert_eq!(c.to_ns(u32::MAX - 100, h), h);
        assert_eq!(c.to_ns(u32::MAX, h + 5), h + 100 * 125_000);
        // wrap: 0 is one tick after u32::MAX
        assert_eq!(c.to_ns(166, h), h + 267 * 125_000);
        // a late, older stamp does not step back
        assert_eq!(c.to_ns(100, h), h + 267 * 125_000);
    }

    #[test]
    fn factory_parameters_map_to_sunlit_cameras() {
        let ir = IrParams {
            fx: 365.456,
            fy: 365.456,
            cx: 254.878,
            cy: 205.395,
            k1: 0.0905474,
            k2: -0.26819,
            k3: 0.0950862,
            p1: 0.001,
            p2: -0.002,
        };
        let color = ColorParams {
            fx: 1081.37,
            fy: 1081.37,
            cx: 959.5,
            cy: 539.5,
            shift_d: 863.0,
            shift_m: 52.0,
            mx: [0.0; 10],
            my: [0.0; 10],
        };
        let c = calibration_from_factory(&ir, &color).unwrap();
        let d = c.depth.distortion;
        assert_eq!(
            [d.k1, d.k2, d.p1, d.p2, d.k3],
            [0.0905474, -0.26819, 0.001, -0.002, 0.0950862]
        );
        assert_eq!(c.depth.intrinsics.cx, 254.878);
        assert!(c.color.distortion.is_zero());
        assert_eq!(c.color.intrinsics.fx, 1081.37);
        // the disparity term shift_m / z: a point 2 m ahead lands 1081.37 * 0.052 / 2 px right of centre
        let u = c
            .color
            .project(c.color_from_depth.apply([0.0, 0.0, 2.0]))
            .unwrap()[0];
        assert!((u - (959.5 + 1081.37 * 0.052 / 2.0)).abs() < 1e-3, "{u}");
        let bad = IrParams { fx: f32::NAN, ..ir };
        assert!(calibration_from_factory(&bad, &color).is_err());
        let bad = ColorParams {
            shift_m: f32::INFINITY,
            ..color
        };
        assert!(calibration_from_factory(&ir, &bad).is_err());
    }

    #[cfg(sunlit_freenect2_standin)]
    mod standin {
        use super::super::*;

        fn open(serial: Option<&str>) -> Result<Kinect2> {
            Kinect2::open(&Kinect2Options {
                serial: serial.map(str::to_string),
                timeout: Duration::from_millis(300),
                ..Default::default()
            })
        }

        #[test]
        fn streams_converted_frames_through_the_ffi() {
            let mut k = open(None).unwrap();
            assert_eq!(k.serial(), "STANDIN00001");
            assert_eq!(k.name(), "Kinect v2 STANDIN00001");
            let (ir, color) = k.factory_params();
            assert_eq!((ir.fx, ir.k3, ir.p1), (365.456, 0.0950862, 0.0));
            assert_eq!((color.shift_d, color.shift_m), (863.0, 52.0));
            assert_eq!((color.mx[7], color.my[8]), (0.633, 0.6318));
            let cal = k.calibration().unwrap();
            assert_eq!(cal.depth.intrinsics.cy, 205.395);
            assert!((cal.color_from_depth.translation()[0] - 0.052).abs() < 1e-9);
            let mut last = 0;
            let mut first_seq = None;
            for i in 0..5 {
                let f = k.next_frame().unwrap().unwrap();
                assert_eq!(f.index, i);
                // stamps start 400 ticks before the device clock wraps: monotonic across the wrap
                assert!(f.timestamp_ns > last, "frame {i}");
                if i > 0 {
                    let step = f.timestamp_ns - last;
                    assert_eq!(step % 125_000, 0);
                    assert!(step >= 267 * 125_000, "{step}");
                }
                last = f.timestamp_ns;
                let d = f.depth_mm.unwrap();
                let ir = f.ir.unwrap();
                let c = f.color.unwrap();
                assert_eq!(
                    (d.size(), ir.size(), c.size()),
                    ((512, 424), (512, 424), (1920, 1080))
                );
                // the stand-in's pattern (freenect2/standin/standin.cpp): recover the sequence from one pixel
                let seq = d.get(10, 0).unwrap() as u32 - 510;
                assert!(first_seq.is_none_or(|s| seq > s));
                first_seq.get_or_insert(seq);
                assert_eq!(d.get(20, 7), Some((500 + 20 + 14 + seq) as u16));
                assert_eq!(&[0, 1, 2, 3].map(|x| d.get(x, 5).unwrap()), &[0, 0, 0, 0]);
                assert_eq!(ir.get(10, 3), Some(128 * 10 + 3 + 1));
                assert_eq!(
                    &[0, 1, 2, 3].map(|x| ir.get(x, 5).unwrap()),
                    &[0, 0, 65535, 65535]
                );
                assert_eq!(ir.get(511, 423), Some(65535));
                // BGRX → RGB (colour may be a set newer than depth when the reader lags, as with libfreenect2)
                let (p, q) = (c.pixel(300, 200).unwrap(), c.pixel(301, 200).unwrap());
                assert_eq!((p[1], p[2]), (200, (300 % 256) as u8));
                assert_eq!(q[0], p[0].wrapping_add(1));
            }
        }

        #[test]
        fn a_stalled_device_times_out_with_a_clear_error() {
            let mut k = open(Some("STANDIN00002")).unwrap();
            let mut got = 0;
            let e = loop {
                match k.next_frame() {
                    Ok(Some(_)) => got += 1,
                    Ok(None) => panic!("a device stream does not end"),
                    Err(e) => break e,
                }
                assert!(got <= 3);
            };
            assert!((1..=3).contains(&got), "{got}");
            assert!(e.ends_stream());
            let m = e.to_string();
            assert!(m.contains("STANDIN00002") && m.contains("300 ms"), "{m}");
        }

        /// libfreenect2 delivers frames it failed to decode with `status` set: those sets are errors that name the
        /// frame, the others of the same device stream on.
        #[test]
        fn a_frame_marked_failed_is_an_error_for_that_set_only() {
            let mut k = open(Some("STANDIN00003")).unwrap();
            let (mut ok, mut failed) = (0, 0);
            for _ in 0..6 {
                match k.next_frame() {
                    Ok(Some(f)) => {
                        // the stand-in fails odd sequences: the good ones are even
                        let seq = f.depth_mm.unwrap().get(10, 0).unwrap() as u32 - 510;
                        assert_eq!(seq % 2, 0, "{seq}");
                        ok += 1;
                    }
                    Ok(None) => panic!("a device stream does not end"),
                    Err(e) => {
                        assert!(!e.ends_stream(), "{e}");
                        let m = e.to_string();
                        assert!(m.contains("STANDIN00003") && m.contains("status 1"), "{m}");
                        failed += 1;
                    }
                }
            }
            assert!(ok >= 1 && failed >= 1, "{ok} good, {failed} failed");
        }

        #[test]
        fn unknown_serial_and_missing_pipeline_are_errors_naming_them() {
            let e = open(Some("NOPE")).err().unwrap().to_string();
            assert!(e.contains("NOPE") && e.contains("cannot open"), "{e}");
            let e = Kinect2::open(&Kinect2Options {
                pipeline: Pipeline::Cuda,
                ..Default::default()
            })
            .err()
            .unwrap()
            .to_string();
            assert!(
                e.contains("without that depth pipeline") && e.contains("cuda"),
                "{e}"
            );
            assert!(open(Some("bad\0serial")).is_err());
        }
    }
}
