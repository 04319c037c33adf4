//! The real person-free RGB-D frames in ../shared/data/rgbd-no-people (PCL's Kinect v1 grabber TIFFs).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use sunlit_camera::{CameraModel, Distortion, Intrinsics};
use sunlit_core::{DepthMm, Image, Rgb8};

pub struct RealFrame {
    pub name: String,
    pub depth: Image<DepthMm>,
    pub color: Image<Rgb8>,
    pub camera: CameraModel,
}

fn xml_value(text: &str, section: &str, key: &str) -> f64 {
    let s = text.find(&format!("<{section}>")).expect(section);
    let e = text[s..].find(&format!("</{section}>")).expect(section) + s;
    let body = &text[s..e];
    let a = body
        .find(&format!("<{key}>"))
        .unwrap_or_else(|| panic!("{section}/{key}"))
        + key.len()
        + 2;
    let b = body[a..].find('<').expect(key) + a;
    body[a..b]
        .trim()
        .parse()
        .unwrap_or_else(|_| panic!("{section}/{key}: {}", &body[a..b]))
}

/// Every frame (sorted by name), or `None` when the shared data is missing.
pub fn frames() -> Option<Vec<RealFrame>> {
    let dir = sunlit_testdata::shared("data/rgbd-no-people/grabber_sequences/tiff")?;
    let mut names: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "xml"))
        .collect();
    names.sort();
    Some(names.iter().map(|x| load(x)).collect())
}

fn load(xml: &Path) -> RealFrame {
    let text = std::fs::read_to_string(xml).unwrap();
    let stem = xml.file_stem().unwrap().to_string_lossy().to_string();
    let dir = xml.parent().unwrap();
    let scale = xml_value(&text, "depth", "z_multiplication_factor");
    let d = image::open(dir.join(format!("{stem}_depth.tiff")))
        .unwrap()
        .into_luma16();
    let (w, h) = (d.width() as usize, d.height() as usize);
    let depth = Image::<DepthMm>::from_vec(
        w,
        h,
        d.into_raw()
            .into_iter()
            .map(|v| (v as f64 * scale * 1000.0).round().min(65534.0) as u16)
            .collect(),
    )
    .unwrap();
    let c = image::open(dir.join(format!("{stem}_rgb.tiff")))
        .unwrap()
        .into_rgb8();
    let color =
        Image::<Rgb8>::from_vec(c.width() as usize, c.height() as usize, c.into_raw()).unwrap();
    let k = Intrinsics::new(
        w,
        h,
        xml_value(&text, "depth", "focal_length_x"),
        xml_value(&text, "depth", "focal_length_y"),
        xml_value(&text, "depth", "principal_point_x"),
        xml_value(&text, "depth", "principal_point_y"),
    )
    .unwrap();
    RealFrame {
        name: stem,
        depth,
        color,
        camera: CameraModel::new(k, Distortion::default()),
    }
}
