//! The PCL peer's frame format and runner, and a debug picture of a depth frame with its candidates.
//!
//! Frame file (little-endian): `b"SLRGBD01"`, u32 width, u32 height, f64 fx, fy, cx, cy (pinhole intrinsics of
//! the image, for PCL's HOG boxes), f64 a, b, c, d (the ground as PCL wants it: a·x + b·y + c·z + d = 0 with
//! (a, b, c) pointing down, d = −camera height), then width·height points as f32 x, y, z in metres (NaN where
//! there is no depth; through Sunlit's lens model, so the geometry is exact), then width·height·3 bytes RGB.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use sunlit_camera::CameraModel;
use sunlit_core::{DepthMm, Image, Rgb8};
use sunlit_depth::DepthCandidate;
use sunlit_people::GroundPlane;
use sunlit_register::tof::Visibility;

use crate::eval::Det;

pub fn encode_frame(
    depth: &Image<DepthMm>,
    color: &Image<Rgb8>,
    cam: &CameraModel,
    plane: &GroundPlane,
) -> Vec<u8> {
    let (w, h) = depth.size();
    let mut b = Vec::with_capacity(64 + w * h * 15);
    b.extend_from_slice(b"SLRGBD01");
    b.extend_from_slice(&(w as u32).to_le_bytes());
    b.extend_from_slice(&(h as u32).to_le_bytes());
    let k = cam.intrinsics;
    let n = plane.normal();
    for v in [
        k.fx,
        k.fy,
        k.cx,
        k.cy,
        -n[0],
        -n[1],
        -n[2],
        -plane.camera_height_m(),
    ] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    for y in 0..h {
        for x in 0..w {
            let d = depth.get(x, y).unwrap_or(0);
            let p = if d == 0 {
                [f32::NAN; 3]
            } else {
                let q = cam.unproject(x as f64, y as f64, d as f64 / 1000.0);
                [q[0] as f32, q[1] as f32, q[2] as f32]
            };
            for v in p {
                b.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    b.extend_from_slice(color.as_slice());
    b
}

/// Runs the peer on `files` (one process), returning per file its compute time (ms) and every cluster it reports
/// (score = its HOG confidence; the caller applies PCL's −1.5).
pub fn run_pcl(peer: &Path, files: &[PathBuf]) -> Vec<(f64, Vec<Det>)> {
    let svm =
        sunlit_testdata::shared("data/pcl-people/trainedLinearSVMForPeopleDetectionWithHOG.yaml")
            .expect("../shared/data/pcl-people");
    let out = std::process::Command::new(peer)
        .arg(&svm)
        .args(files)
        .output()
        .unwrap_or_else(|e| panic!("running {}: {e}", peer.display()));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let mut res: Vec<(f64, Vec<Det>)> = Vec::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        match f.first().copied() {
            Some("frame") => res.push((f[2].parse().unwrap(), Vec::new())),
            Some("person") => {
                let v: Vec<f64> = f[1..].iter().map(|s| s.parse().unwrap()).collect();
                // top xyz, bottom xyz, centre xyz, confidence, height, top_v, bottom_v (pixels), image height
                let visibility = if v[11] < 0.0 {
                    Visibility::HeadOut
                } else if v[12] > v[13] - 1.0 {
                    Visibility::LegsOut
                } else {
                    Visibility::Whole
                };
                res.last_mut().expect("frame line first").1.push(Det {
                    camera_m: [v[6], v[7], v[8]],
                    visibility,
                    score: v[9],
                });
            }
            _ => {}
        }
    }
    assert_eq!(res.len(), files.len(), "peer output:\n{text}");
    res
}

/// Depth as grey (near bright) with each candidate's visible box (green) and body box (red).
pub fn write_depth_png(
    path: &Path,
    depth: &Image<DepthMm>,
    cands: &[DepthCandidate],
    marks: &[[f64; 2]],
) {
    let (w, h) = depth.size();
    let mut img = image::RgbImage::new(w as u32, h as u32);
    for y in 0..h {
        for x in 0..w {
            let d = depth.get(x, y).unwrap_or(0);
            let g = if d == 0 {
                0
            } else {
                (255.0 - (d as f64 / 9000.0).min(1.0) * 215.0) as u8
            };
            img.put_pixel(x as u32, y as u32, image::Rgb([g, g, g]));
        }
    }
    let mut rect = |b: &sunlit_core::BBox, c: [u8; 3]| {
        let (x0, y0) = (b.x.max(0.0) as i64, b.y.max(0.0) as i64);
        let (x1, y1) = (
            (b.right().min(w as f64 - 1.0)) as i64,
            (b.bottom().min(h as f64 - 1.0)) as i64,
        );
        for x in x0..=x1 {
            for y in [y0, y1] {
                if x >= 0 && y >= 0 && x < w as i64 && y < h as i64 {
                    img.put_pixel(x as u32, y as u32, image::Rgb(c));
                }
            }
        }
        for y in y0..=y1 {
            for x in [x0, x1] {
                if x >= 0 && y >= 0 && x < w as i64 && y < h as i64 {
                    img.put_pixel(x as u32, y as u32, image::Rgb(c));
                }
            }
        }
    };
    for c in cands {
        rect(&c.body_box, [230, 40, 40]);
        rect(&c.visible_box, [40, 220, 40]);
    }
    for m in marks {
        rect(
            &sunlit_core::BBox::new(m[0] - 4.0, m[1] - 4.0, 8.0, 8.0),
            [40, 80, 255],
        );
    }
    img.save(path).unwrap();
}
