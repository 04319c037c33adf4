//! The demo scene as a live camera.

use super::{calibration, render_frame, DURATION_S};
use std::time::{Duration, Instant};
use sunlit_camera::RgbdCalibration;
use sunlit_core::Frame;
use sunlit_io::calib::SizeHint;
use sunlit_io::stream::{unix_ns, FrameStream};
use sunlit_io::IoError;

/// The demo scene as a live camera: frames rendered in real time at `fps` (colour with every frame), stamped with
/// the wall clock; the scene repeats.
pub struct SyntheticCamera {
    calib: RgbdCalibration,
    fps: f64,
    index: usize,
    start: Option<(Instant, u64)>,
}

impl SyntheticCamera {
    /// A camera at `fps` frames per second with colour of `color_size`.
    pub fn new(fps: f64, color_size: (usize, usize)) -> Self {
        Self {
            calib: calibration(color_size.0, color_size.1),
            fps,
            index: 0,
            start: None,
        }
    }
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
        let scene_t = offset.as_secs_f64() % DURATION_S;
        let f =
            render_frame(&self.calib, self.index, scene_t, true).map_err(|e| IoError::Device {
                device: "synthetic camera".into(),
                reason: e.to_string(),
            })?;
        let mut frame = f.frame;
        frame.timestamp_ns = ns0 + offset.as_nanos() as u64;
        self.index += 1;
        Ok(Some(frame))
    }
}
