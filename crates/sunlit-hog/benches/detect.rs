//! Speed of the whole detectMultiScale-equivalent (default model, scale 1.05, stride 8, no padding) and of
//! its stages. Inputs: `shared/data/opencv-reference/basketball1.png` (640x480 colour), a 3x3 tiling of it
//! cropped to 1920x1080, its grey crop 512x424; without ../shared a deterministic texture of the same sizes.
//! `benches/compare.sh` times OpenCV on the very same images in the same run.
use std::sync::OnceLock;

use sunlit_core::{Gray8, Image, Rgb8};
use sunlit_hog::{Detector, DetectorSpec, Model};

fn main() {
    divan::main();
}

fn texture(w: usize, h: usize) -> Image<Rgb8> {
    let mut d = Vec::with_capacity(w * h * 3);
    for y in 0..h as u64 {
        for x in 0..w as u64 {
            for c in 0..3u64 {
                d.push((((x * x + 3 * y * y) / 7 + x * y / 3 + c * 40) % 256) as u8);
            }
        }
    }
    Image::from_vec(w, h, d).unwrap()
}

fn base() -> Option<Image<Rgb8>> {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/opencv-reference/basketball1.png");
    let p = std::env::var_os("SUNLIT_SHARED")
        .map(|s| std::path::PathBuf::from(s).join("data/opencv-reference/basketball1.png"))
        .unwrap_or(p);
    let img = image::open(p).ok()?.to_rgb8();
    let (w, h) = img.dimensions();
    Image::from_vec(w as usize, h as usize, img.into_raw()).ok()
}

/// Tiles `img` to `w x h` (wrapping), or the texture when there is no image.
fn sized(w: usize, h: usize) -> Image<Rgb8> {
    let Some(b) = base() else {
        return texture(w, h);
    };
    let mut d = Vec::with_capacity(w * h * 3);
    for y in 0..h {
        for x in 0..w {
            d.extend_from_slice(b.pixel(x % b.width(), y % b.height()).unwrap());
        }
    }
    Image::from_vec(w, h, d).unwrap()
}

fn gray(rgb: &Image<Rgb8>) -> Image<Gray8> {
    let d = rgb
        .as_slice()
        .chunks_exact(3)
        .map(|p| {
            ((p[0] as u32 * 4899 + p[1] as u32 * 9617 + p[2] as u32 * 1868 + 8192) >> 14) as u8
        })
        .collect();
    Image::from_vec(rgb.width(), rgb.height(), d).unwrap()
}

fn detector() -> &'static Detector {
    static D: OnceLock<Detector> = OnceLock::new();
    D.get_or_init(|| {
        Detector::new(
            Model::builtin("opencv-default").unwrap(),
            DetectorSpec::default(),
        )
        .unwrap()
    })
}

#[divan::bench(sample_count = 30)]
fn detect_rgb_640x480(b: divan::Bencher) {
    let img = sized(640, 480);
    b.bench(|| detector().detect_rgb(divan::black_box(&img)).unwrap());
}

#[divan::bench(sample_count = 30)]
fn detect_gray_640x480(b: divan::Bencher) {
    let img = gray(&sized(640, 480));
    b.bench(|| detector().detect_gray(divan::black_box(&img)).unwrap());
}

#[divan::bench(sample_count = 10)]
fn detect_rgb_1920x1080(b: divan::Bencher) {
    let img = sized(1920, 1080);
    b.bench(|| detector().detect_rgb(divan::black_box(&img)).unwrap());
}

#[divan::bench(sample_count = 30)]
fn detect_gray_512x424(b: divan::Bencher) {
    let img = gray(&sized(512, 424));
    b.bench(|| detector().detect_gray(divan::black_box(&img)).unwrap());
}

#[divan::bench(sample_count = 30)]
fn level0_scores_rgb_640x480(b: divan::Bencher) {
    let img = sized(640, 480);
    b.bench(|| {
        detector()
            .level_scores_rgb(divan::black_box(&img), 0)
            .unwrap()
    });
}

#[divan::bench(sample_count = 30)]
fn block_map_rgb_640x480(b: divan::Bencher) {
    let img = sized(640, 480);
    let spec = sunlit_hog::HogParams::default().validate().unwrap();
    b.bench(|| {
        spec.block_map_rgb(divan::black_box(&img), (0, 0), (8, 8))
            .unwrap()
    });
}
