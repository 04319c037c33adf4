//! Calibration files by path: the format is recognised from the path, every error names the file.
//!
//! | path | format |
//! |---|---|
//! | a folder with `calib_color.yaml`, `calib_ir.yaml`, `calib_pose.yaml` (+ optional `calib_depth.yaml`) | iai_kinect2 |
//! | a folder with `calibration.toml` | Sunlit TOML |
//! | a folder with `calibration.json`, or a `.json` file | Azure Kinect factory calibration (needs the image sizes) |
//! | a `.toml` file | Sunlit TOML |
//! | a folder with none of these but a `calib/` folder (a recording's) | whatever `calib/` holds |
//!
//! Image sizes: iai_kinect2 files carry none (Kinect v2 sizes are assumed unless [`SizeHint`] says otherwise);
//! Azure Kinect files hold every sensor mode and need both sizes to pick one. Files that state their sizes (Sunlit
//! TOML) are not checked against the hint here: the caller checks each image against the calibration, so the error
//! can name the image file.

use crate::{IoError, Result};
use std::path::{Path, PathBuf};
use sunlit_camera::formats::{azure, iai, sunlit as sunlit_toml};
use sunlit_camera::RgbdCalibration;

/// Image sizes `(width, height)` the calibration must be for, when known (e.g. from the first frames of a recording).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SizeHint {
    /// The colour images' size.
    pub color: Option<(usize, usize)>,
    /// The depth (and IR) images' size.
    pub depth: Option<(usize, usize)>,
}

fn read(path: &Path) -> Result<String> {
    crate::files::read_text(path)
}

fn camera_err(path: &Path) -> impl FnOnce(sunlit_camera::CameraError) -> IoError + '_ {
    move |source| IoError::Camera {
        path: path.to_path_buf(),
        source,
    }
}

/// Loads a rig calibration from a file or folder (see the table above).
pub fn load_calibration(path: &Path, hint: SizeHint) -> Result<RgbdCalibration> {
    let meta = std::fs::metadata(path).map_err(|e| IoError::fs(path, e))?;
    if meta.is_dir() {
        let color = path.join("calib_color.yaml");
        if color.exists() {
            return load_iai(path, hint);
        }
        for name in ["calibration.toml", "calibration.json"] {
            let p = path.join(name);
            if p.exists() {
                return load_calibration(&p, hint);
            }
        }
        // a recording keeps its calibration in `calib/` (any of the above inside it)
        let sub = path.join("calib");
        if sub.is_dir() {
            return load_calibration(&sub, hint);
        }
        return Err(IoError::Invalid {
            path: path.to_path_buf(),
            reason: "no calibration here: expected calib_color.yaml + calib_ir.yaml + calib_pose.yaml (iai_kinect2), calibration.toml (Sunlit), calibration.json (Azure Kinect), or a calib/ folder holding one".into(),
        });
    }
    match path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref() {
        Some("toml") => sunlit_toml::parse_rgbd_toml(&read(path)?).map_err(camera_err(path)),
        Some("json") => {
            let (Some(color), Some(depth)) = (hint.color, hint.depth) else {
                return Err(IoError::Invalid {
                    path: path.to_path_buf(),
                    reason: "an Azure Kinect calibration holds every sensor mode; the colour and depth image sizes are needed to pick one".into(),
                });
            };
            azure::parse_azure_kinect(&read(path)?, color, depth).map_err(camera_err(path))
        }
        _ => Err(IoError::Invalid {
            path: path.to_path_buf(),
            reason: "unknown calibration file type: use an iai_kinect2 folder, a Sunlit .toml or an Azure Kinect .json".into(),
        }),
    }
}

/// [`load_calibration`] for images that are a resized copy of the calibrated ones: the calibration is read at
/// its own size (iai_kinect2 files: the Kinect v2 sizes) and each camera scaled to the size in `hint` — asked for
/// explicitly, because applying a calibration to images of another size is otherwise an error. The aspect ratio
/// must agree within 1 % (scaling cannot turn 16:9 into 4:3).
pub fn load_calibration_scaled(path: &Path, hint: SizeHint) -> Result<RgbdCalibration> {
    let iai = path.is_dir() && path.join("calib_color.yaml").exists();
    let mut c = if iai {
        load_calibration(path, SizeHint::default())?
    } else {
        load_calibration(path, hint)?
    };
    for (cam, size, what) in [
        (&mut c.color, hint.color, "colour"),
        (&mut c.depth, hint.depth, "depth"),
    ] {
        let Some((w, h)) = size else { continue };
        let k = cam.intrinsics;
        if (w, h) == (k.width, k.height) {
            continue;
        }
        let (a0, a1) = (k.width as f64 / k.height as f64, w as f64 / h as f64);
        if (a0 / a1 - 1.0).abs() > 0.01 {
            return Err(IoError::Invalid {
                path: path.to_path_buf(),
                reason: format!(
                    "the {what} calibration is for {}x{} and cannot be scaled to {w}x{h} images (another aspect ratio)",
                    k.width, k.height
                ),
            });
        }
        cam.intrinsics = k.scaled_to(w, h).map_err(camera_err(path))?;
    }
    c.validate().map_err(camera_err(path))?;
    Ok(c)
}

fn load_iai(dir: &Path, hint: SizeHint) -> Result<RgbdCalibration> {
    let p = |n: &str| -> PathBuf { dir.join(n) };
    let color = read(&p("calib_color.yaml"))?;
    let ir = read(&p("calib_ir.yaml"))?;
    let pose = read(&p("calib_pose.yaml"))?;
    let depth_path = p("calib_depth.yaml");
    let depth = if depth_path.exists() {
        Some(read(&depth_path)?)
    } else {
        None
    };
    iai::parse_kinect2_sized(
        &color,
        &ir,
        &pose,
        depth.as_deref(),
        hint.color.unwrap_or(iai::KINECT2_COLOR_SIZE),
        hint.depth.unwrap_or(iai::KINECT2_IR_SIZE),
    )
    .map_err(camera_err(dir))
}

/// Writes a rig calibration as Sunlit TOML, atomically.
pub fn write_calibration_toml(path: &Path, c: &RgbdCalibration) -> Result<()> {
    crate::image_io::write_atomic(path, sunlit_toml::write_rgbd_toml(c).as_bytes())
}

/// Writes a rig calibration as an iai_kinect2 folder (`calib_color.yaml`, `calib_ir.yaml`, `calib_pose.yaml`,
/// `calib_depth.yaml`), each file atomically.
pub fn write_calibration_iai(dir: &Path, c: &RgbdCalibration) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| IoError::fs(dir, e))?;
    let w = crate::image_io::write_atomic;
    w(
        &dir.join("calib_color.yaml"),
        iai::write_calib_camera(&c.color).as_bytes(),
    )?;
    w(
        &dir.join("calib_ir.yaml"),
        iai::write_calib_camera(&c.depth).as_bytes(),
    )?;
    w(
        &dir.join("calib_pose.yaml"),
        iai::write_calib_pose_full(c).as_bytes(),
    )?;
    w(
        &dir.join("calib_depth.yaml"),
        iai::write_calib_depth(c.depth_shift_mm).as_bytes(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use sunlit_testdata::{shared, TempDir};

    #[test]
    fn all_nine_kinect2_sensors_and_azure_load_by_path() {
        let Some(root) = shared("data/kinect2-calib") else {
            return;
        };
        let mut n = 0;
        for e in std::fs::read_dir(&root).unwrap() {
            let d = e.unwrap().path();
            if d.join("calib_color.yaml").exists() {
                let c = load_calibration(&d, SizeHint::default()).unwrap();
                assert_eq!(c.depth.width(), 512);
                assert!((c.color_from_depth.translation()[0] + 0.055).abs() < 0.015);
                n += 1;
            }
        }
        assert_eq!(n, 9);
        let Some(az) = shared("data/azure-kinect/calibration.json") else {
            return;
        };
        let e = load_calibration(&az, SizeHint::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("calibration.json") && e.contains("sizes"), "{e}");
        let c = load_calibration(
            &az,
            SizeHint {
                color: Some((1280, 720)),
                depth: Some((640, 576)),
            },
        )
        .unwrap();
        assert_eq!(c.color.width(), 1280);
    }

    #[test]
    fn a_calibration_for_other_sizes_is_refused_unless_scaled_explicitly() {
        let Some(root) = shared("data/kinect2-calib") else {
            return;
        };
        let first = std::fs::read_dir(&root)
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|d| d.join("calib_color.yaml").exists())
            .unwrap();
        let small = SizeHint {
            color: Some((320, 180)),
            depth: Some((512, 424)),
        };
        let e = load_calibration(&first, small).unwrap_err().to_string();
        assert!(
            e.contains("calib_color.yaml") && e.contains("320x180") && e.contains("scale"),
            "{e}"
        );
        let full = load_calibration(&first, SizeHint::default()).unwrap();
        let c = load_calibration_scaled(&first, small).unwrap();
        assert_eq!((c.color.width(), c.color.height()), (320, 180));
        let s = 320.0 / 1920.0;
        assert!((c.color.intrinsics.fx - full.color.intrinsics.fx * s).abs() < 1e-9);
        assert_eq!(c.depth, full.depth);
        let four_three = SizeHint {
            color: Some((640, 480)),
            depth: None,
        };
        let e = load_calibration_scaled(&first, four_three)
            .unwrap_err()
            .to_string();
        assert!(e.contains("aspect ratio"), "{e}");
        // a file that states its size is scaled from it
        let dir = TempDir::new("calib-scale");
        let t = dir.path().join("rig.toml");
        write_calibration_toml(&t, &full).unwrap();
        assert_eq!(load_calibration_scaled(&t, small).unwrap().color, c.color);
    }

    #[test]
    fn toml_and_iai_round_trip_and_errors_name_the_file() {
        let Some(root) = shared("data/kinect2-calib") else {
            return;
        };
        let first = std::fs::read_dir(&root)
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|d| d.join("calib_color.yaml").exists())
            .unwrap();
        let c = load_calibration(&first, SizeHint::default()).unwrap();
        let dir = TempDir::new("calib");
        let t = dir.path().join("rig.toml");
        write_calibration_toml(&t, &c).unwrap();
        assert_eq!(load_calibration(&t, SizeHint::default()).unwrap(), c);
        // a TOML states its sizes; the hint does not override them (callers check images against them)
        let same = load_calibration(
            &t,
            SizeHint {
                color: Some((640, 480)),
                depth: None,
            },
        )
        .unwrap();
        assert_eq!(same.color.width(), c.color.width());
        write_calibration_iai(&dir.path().join("iai"), &c).unwrap();
        let back = load_calibration(&dir.path().join("iai"), SizeHint::default()).unwrap();
        assert!((back.color.intrinsics.fx - c.color.intrinsics.fx).abs() < 1e-9);
        // a broken key in one of the files names that file
        let bad = dir.path().join("bad");
        write_calibration_iai(&bad, &c).unwrap();
        let text = std::fs::read_to_string(bad.join("calib_ir.yaml"))
            .unwrap()
            .replace("cameraMatrix", "cameraMatrx");
        std::fs::write(bad.join("calib_ir.yaml"), text).unwrap();
        let e = load_calibration(&bad, SizeHint::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("calib_ir.yaml") && e.contains("cameraMatrix"),
            "{e}"
        );
        assert!(load_calibration(&dir.path().join("nothing"), SizeHint::default()).is_err());
        // a recording's calib/ folder is found from the recording
        let rec = dir.path().join("rec");
        write_calibration_iai(&rec.join("calib"), &c).unwrap();
        let found = load_calibration(&rec, SizeHint::default()).unwrap();
        assert_eq!(found.depth.intrinsics, back.depth.intrinsics);
        std::fs::create_dir_all(dir.path().join("empty")).unwrap();
        assert!(
            load_calibration(&dir.path().join("empty"), SizeHint::default())
                .unwrap_err()
                .to_string()
                .contains("no calibration")
        );
    }
}
