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
