//! Small float-plane helpers shared by the detectors.
use sunlit_core::{Gray8, Image};

/// A single-channel f32 plane, row-major.
#[derive(Debug, Clone)]
pub(crate) struct Plane {
    pub w: usize,
    pub h: usize,
    pub d: Vec<f32>,
}

impl Plane {
    pub fn from_gray(img: &Image<Gray8>) -> Self {
        Self {
            w: img.width(),
            h: img.height(),
            d: img.as_slice().iter().map(|&v| v as f32).collect(),
        }
    }

    #[inline]
    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.d[y * self.w + x]
    }

    /// Bilinear sample with border clamping (pixel centres at integers).
    #[inline]
    pub fn bilinear(&self, x: f64, y: f64) -> f64 {
        let xm = (self.w - 1) as f64;
        let ym = (self.h - 1) as f64;
        let x = x.clamp(0.0, xm);
        let y = y.clamp(0.0, ym);
        let x0 = (x.floor() as usize).min(self.w.saturating_sub(2));
        let y0 = (y.floor() as usize).min(self.h.saturating_sub(2));
        let fx = x - x0 as f64;
        let fy = y - y0 as f64;
        let x1 = (x0 + 1).min(self.w - 1);
        let y1 = (y0 + 1).min(self.h - 1);
        let a = self.at(x0, y0) as f64;
        let b = self.at(x1, y0) as f64;
        let c = self.at(x0, y1) as f64;
        let d = self.at(x1, y1) as f64;
        (a * (1.0 - fx) + b * fx) * (1.0 - fy) + (c * (1.0 - fx) + d * fx) * fy
    }

    /// 2x2 box downsampling (pixel `i` covers full-resolution pixels `2i, 2i + 1`).
    pub fn half(&self) -> Self {
        let (w, h) = (self.w / 2, self.h / 2);
        let mut d = Vec::with_capacity(w * h);
        for y in 0..h {
            let r0 = &self.d[2 * y * self.w..];
            let r1 = &self.d[(2 * y + 1) * self.w..];
            for x in 0..w {
                d.push((r0[2 * x] + r0[2 * x + 1] + r1[2 * x] + r1[2 * x + 1]) * 0.25);
            }
        }
        Self { w, h, d }
    }

    /// Separable Gaussian blur (border replicated).
    pub fn blur(&self, sigma: f64) -> Self {
        let r = (3.0 * sigma).ceil().max(1.0) as isize;
        let k: Vec<f32> = (-r..=r)
            .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp() as f32)
            .collect();
        let sum: f32 = k.iter().sum();
        let k: Vec<f32> = k.iter().map(|v| v / sum).collect();
        let (w, h) = (self.w as isize, self.h as isize);
        let mut tmp = vec![0f32; self.d.len()];
        for y in 0..h {
            let row = &self.d[(y * w) as usize..((y + 1) * w) as usize];
            let out = &mut tmp[(y * w) as usize..((y + 1) * w) as usize];
            for x in 0..w {
                let mut s = 0f32;
                if x >= r && x + r < w {
                    let base = (x - r) as usize;
                    s = row[base..base + k.len()]
                        .iter()
                        .zip(&k)
                        .map(|(a, b)| a * b)
                        .sum();
                } else {
                    for (i, kv) in k.iter().enumerate() {
                        let xx = (x + i as isize - r).clamp(0, w - 1) as usize;
                        s += kv * row[xx];
                    }
                }
                out[x as usize] = s;
            }
        }
        let mut d = vec![0f32; self.d.len()];
        for y in 0..h {
            let out = &mut d[(y * w) as usize..((y + 1) * w) as usize];
            for (i, kv) in k.iter().enumerate() {
                let yy = (y + i as isize - r).clamp(0, h - 1) as usize;
                let src = &tmp[yy * self.w..(yy + 1) * self.w];
                for (o, s) in out.iter_mut().zip(src) {
                    *o += kv * s;
                }
            }
        }
        Self {
            w: self.w,
            h: self.h,
            d,
        }
    }
}
