#![allow(dead_code)]
use std::path::PathBuf;

use sunlit_calib::{find_chessboard, BoardSpec, ChessSpec};

pub struct Reference {
    pub json: serde_json::Value,
    pub dir: PathBuf,
}

pub fn reference() -> Option<Reference> {
    let Some(path) = sunlit_testdata::shared(
        "data/opencv-reference/opencv_chessboard_calibration_reference.json",
    ) else {
        eprintln!("skipping: ../shared/data/opencv-reference not found");
        return None;
    };
    let dir = sunlit_testdata::shared("data/opencv-samples")?;
    let json = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    Some(Reference { json, dir })
}

pub fn board() -> BoardSpec {
    BoardSpec::chessboard(9, 6, 0.025).unwrap()
}

pub fn detect(dir: &std::path::Path, name: &str) -> sunlit_calib::Result<Vec<[f64; 2]>> {
    let img = read_gray8(&dir.join(name));
    find_chessboard(&img, &ChessSpec::new(board(), 11).unwrap())
}

pub fn mat3(v: &serde_json::Value) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = v[i][j].as_f64().unwrap();
        }
    }
    m
}

/// Decodes like `sunlit_io::image_io::read_gray8` (kept off sunlit-io so this crate's tests build on their own).
pub fn read_gray8(path: &std::path::Path) -> sunlit_core::Image<sunlit_core::Gray8> {
    let g = image::open(path).unwrap().to_luma8();
    let (w, h) = g.dimensions();
    sunlit_core::Image::from_vec(w as usize, h as usize, g.into_raw()).unwrap()
}
