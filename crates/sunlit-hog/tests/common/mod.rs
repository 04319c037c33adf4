//! Shared helpers for the integration tests: PNG loading and OpenCV's grey conversion.
#![allow(dead_code)]
use std::path::Path;

use sunlit_core::{Gray8, Image, Rgb8};

pub fn load_rgb(path: &Path) -> Image<Rgb8> {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    let (w, h) = img.dimensions();
    Image::from_vec(w as usize, h as usize, img.into_raw()).unwrap()
}

/// `cv2.cvtColor(bgr, COLOR_BGR2GRAY)`: OpenCV's 14-bit fixed-point BT.601 weights.
pub fn opencv_gray(rgb: &Image<Rgb8>) -> Image<Gray8> {
    let d: Vec<u8> = rgb
        .as_slice()
        .chunks_exact(3)
        .map(|p| {
            ((p[0] as u32 * 4899 + p[1] as u32 * 9617 + p[2] as u32 * 1868 + 8192) >> 14) as u8
        })
        .collect();
    Image::from_vec(rgb.width(), rgb.height(), d).unwrap()
}

pub fn crop_rgb(img: &Image<Rgb8>, x: usize, y: usize, w: usize, h: usize) -> Image<Rgb8> {
    let mut d = Vec::with_capacity(w * h * 3);
    for yy in y..y + h {
        let row = img.row(yy).unwrap();
        d.extend_from_slice(&row[x * 3..(x + w) * 3]);
    }
    Image::from_vec(w, h, d).unwrap()
}

pub fn read_f32le(path: &Path) -> Vec<f32> {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    b.chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

pub fn max_abs_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

/// Greedy one-to-one matching at IoU >= `min_iou`: (matched, ours, theirs).
pub fn match_boxes(ours: &[[f64; 4]], theirs: &[[f64; 4]], min_iou: f64) -> (usize, usize, usize) {
    use sunlit_core::BBox;
    let b = |r: &[f64; 4]| BBox::new(r[0], r[1], r[2], r[3]);
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, o) in ours.iter().enumerate() {
        for (j, t) in theirs.iter().enumerate() {
            let iou = b(o).iou(&b(t));
            if iou >= min_iou {
                pairs.push((iou, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (mut uo, mut ut) = (vec![false; ours.len()], vec![false; theirs.len()]);
    let mut m = 0;
    for (_, i, j) in pairs {
        if !uo[i] && !ut[j] {
            uo[i] = true;
            ut[j] = true;
            m += 1;
        }
    }
    (m, ours.len(), theirs.len())
}

/// Running totals for the parity criterion: >= 95 % of the peer's boxes matched, <= 5 % extra.
#[derive(Default)]
pub struct Tally {
    pub matched: usize,
    pub ours: usize,
    pub theirs: usize,
}

impl Tally {
    pub fn add(&mut self, (m, o, t): (usize, usize, usize)) {
        self.matched += m;
        self.ours += o;
        self.theirs += t;
    }
    /// NaN when the peer found nothing: every `recall() >= x` then fails, so comparing zero boxes proves nothing
    /// and passes nothing.
    pub fn recall(&self) -> f64 {
        self.matched as f64 / self.theirs as f64
    }
    /// NaN when the peer found nothing (see [`Tally::recall`]).
    pub fn extra(&self) -> f64 {
        (self.ours - self.matched) as f64 / self.theirs as f64
    }
}
