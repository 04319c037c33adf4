//! Writes the benchmark's 20 synthetic 1920x1080 board views as PNGs (for the OpenCV timing in benches/compare.sh).
//! Usage: cargo run --release -p sunlit-calib --example write_synthetic -- OUT_DIR
#[path = "../benches/support/mod.rs"]
mod common;

fn main() {
    let Some(dir) = std::env::args().nth(1) else {
        eprintln!("usage: write_synthetic OUT_DIR");
        std::process::exit(2);
    };
    std::fs::create_dir_all(&dir).unwrap();
    for (i, v) in common::views(20).iter().enumerate() {
        let img =
            image::GrayImage::from_raw(v.width() as u32, v.height() as u32, v.as_slice().to_vec())
                .unwrap();
        img.save(format!("{dir}/synthetic_{i:02}.png")).unwrap();
    }
}
