//! Shared helpers for the integration tests: a seeded RNG and a Kinect-v2-like IR/depth camera.
#![allow(dead_code)]

use sunlit_camera::{CameraModel, Distortion, Intrinsics};

/// SplitMix64 with uniform and normal draws (seeded: every run sees the same scenes).
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn f(&mut self) -> f64 {
        (self.u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f()
    }
    pub fn normal(&mut self) -> f64 {
        // Box–Muller.
        let u1 = self.f().max(1e-300);
        let u2 = self.f();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
    pub fn chance(&mut self, p: f64) -> bool {
        self.f() < p
    }
}

/// Kinect v2 IR/depth camera (512x424, f ≈ 365 px).
pub fn ir_camera() -> CameraModel {
    CameraModel::new(
        Intrinsics::new(512, 424, 365.0, 365.0, 255.5, 211.5).unwrap(),
        Distortion::default(),
    )
}
