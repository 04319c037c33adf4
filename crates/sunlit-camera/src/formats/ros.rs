//! ROS `CameraInfo` calibration YAML, as `camera_calibration_parsers` (and `cameracalibrator`) read and write it.
//!
//! Keys: `image_width`, `image_height`, `camera_name`, `camera_matrix` / `distortion_coefficients` /
//! `rectification_matrix` / `projection_matrix` as `{rows, cols, data}` maps, `distortion_model` (`plumb_bob`;
//! `rational_polynomial` only with k4..k6 = 0, since Sunlit's model is k1, k2, p1, p2, k3). Read with the same small
//! reader as OpenCV's YAML (it is plain block YAML of the same shape).
//!
//! ```
//! use sunlit_camera::formats::ros::{parse_camera_info, write_camera_info};
//! use sunlit_camera::{CameraModel, Distortion, Intrinsics};
//! let cam = CameraModel::new(Intrinsics::new(640, 480, 525.0, 525.0, 319.5, 239.5).unwrap(),
//!                            Distortion { k1: 0.1, ..Distortion::default() });
//! let text = write_camera_info(&cam, "rgb_camera");
//! assert!(text.contains("distortion_model: plumb_bob"));
//! assert_eq!(parse_camera_info(&text).unwrap(), cam);
//! ```

use super::iai::{distortion_from_mat, intrinsics_from_k};
use super::opencv::{parse_yaml, real, FsMat, FsNode};
use crate::error::invalid;
use crate::{CameraError, CameraModel, Mat3, Result};

const ROLE: &str = "CameraInfo";

/// Everything a CameraInfo file says.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraInfo {
    /// `camera_name` of the file (may be empty).
    pub camera_name: String,
    /// Intrinsics (`K`, `image_width`, `image_height`) and `plumb_bob` distortion (`D`).
    pub model: CameraModel,
    /// Stereo rectification rotation (identity for a monocular camera).
    pub rectification: Mat3,
    /// Projection matrix `P` (3x4) of the rectified image.
    pub projection: [[f64; 4]; 3],
}

/// A CameraInfo YAML → the camera model.
pub fn parse_camera_info(yaml: &str) -> Result<CameraModel> {
    parse_camera_info_full(yaml).map(|c| c.model)
}

/// A CameraInfo YAML → all its fields. `rectification_matrix` / `projection_matrix` may be absent (identity and
/// `[K | 0]` then).
pub fn parse_camera_info_full(yaml: &str) -> Result<CameraInfo> {
    let root = match parse_yaml(yaml).map_err(|e| e.in_role(ROLE))? {
        m @ FsNode::Map(_) => m,
        other => {
            return Err(CameraError::Parse {
                format: ROLE,
                line: 1,
                reason: format!("expected a map of keys, found {}", other.kind()),
            })
        }
    };
    parse_root(&root).map_err(|e| e.in_role(ROLE))
}

fn parse_root(root: &FsNode) -> Result<CameraInfo> {
    let size = |key: &str| -> Result<usize> {
        let v = root.i64(key)?;
        usize::try_from(v)
            .ok()
            .filter(|&v| v > 0 && v < 1 << 20)
            .ok_or_else(|| invalid(key, format!("{v} is not a valid image size")))
    };
    let (w, h) = (size("image_width")?, size("image_height")?);
    let camera_name = match root.get("camera_name") {
        Some(FsNode::Str(s)) => s.clone(),
        Some(FsNode::Int(i)) => i.to_string(),
        _ => String::new(),
    };
    let k = matrix(root, "camera_matrix")?.mat3("camera_matrix")?;
    let intrinsics = intrinsics_from_k(&k, (w, h)).map_err(|e| match e {
        CameraError::InvalidParameter { field, reason } => CameraError::InvalidParameter {
            field: field.replace("cameraMatrix", "camera_matrix"),
            reason,
        },
        other => other,
    })?;
    let model_name = match root.get("distortion_model") {
        Some(FsNode::Str(s)) => s.as_str(),
        None | Some(FsNode::None) => "plumb_bob",
        Some(other) => {
            return Err(invalid(
                "distortion_model",
                format!("expected a name, found {}", other.kind()),
            ))
        }
    };
    let dist = matrix(root, "distortion_coefficients")?;
    let n = dist.data.len();
    let distortion = match (model_name, n) {
        ("plumb_bob", 0 | 4 | 5) | ("rational_polynomial", 0 | 5 | 8) => {
            if n == 0 {
                crate::Distortion::default()
            } else {
                distortion_from_mat(&dist, "distortion_coefficients")?
            }
        }
        ("plumb_bob" | "rational_polynomial", n) => {
            return Err(invalid(
                "distortion_coefficients",
                format!("{n} coefficients for distortion model `{model_name}`"),
            ))
        }
        (other, _) => {
            return Err(invalid(
                "distortion_model",
                format!("`{other}` is not supported (plumb_bob, rational_polynomial)"),
            ))
        }
    };
    let rectification = match root.get("rectification_matrix") {
        None => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        Some(_) => matrix(root, "rectification_matrix")?.mat3("rectification_matrix")?,
    };
    let projection = match root.get("projection_matrix") {
        None => [
            [k[0][0], 0.0, k[0][2], 0.0],
            [0.0, k[1][1], k[1][2], 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ],
        Some(_) => {
            let p = matrix(root, "projection_matrix")?;
            let d = p.values(3, 4, "projection_matrix")?;
            [
                [d[0], d[1], d[2], d[3]],
                [d[4], d[5], d[6], d[7]],
                [d[8], d[9], d[10], d[11]],
            ]
        }
    };
    let model = crate::CameraModel::new(intrinsics, distortion);
    model.check_plausible().map_err(|e| match &e {
        CameraError::InvalidParameter { field, .. }
            if field.starts_with('k') || field.starts_with('p') =>
        {
            e.under("distortion_coefficients")
        }
        _ => e.under("camera_matrix"),
    })?;
    Ok(CameraInfo {
        camera_name,
        model,
        rectification,
        projection,
    })
}

/// A `{rows, cols, data}` map as a matrix.
fn matrix(root: &FsNode, key: &str) -> Result<FsMat> {
    let m = root.map(key)?;
    let dim = |k: &str| -> Result<usize> {
        let v = m.i64(k).map_err(|e| e.under(key))?;
        usize::try_from(v)
            .ok()
            .filter(|&v| v <= 16)
            .ok_or_else(|| invalid(format!("{key} ({k})"), format!("{v} is not a valid size")))
    };
    let (rows, cols) = (dim("rows")?, dim("cols")?);
    let data = match m.get("data") {
        Some(FsNode::Seq(items)) if items.is_empty() => Vec::new(),
        _ => m.f64_vec("data").map_err(|e| e.under(key))?,
    };
    if data.len() != rows * cols {
        return Err(invalid(
            key,
            format!("{} values for a {rows}x{cols} matrix", data.len()),
        ));
    }
    Ok(FsMat {
        rows,
        cols,
        dt: "d".into(),
        data,
    })
}

/// The CameraInfo YAML of a monocular camera (rectification = identity, projection = `[K | 0]`), in
/// camera_calibration_parsers' layout.
pub fn write_camera_info(camera: &CameraModel, camera_name: &str) -> String {
    let k = &camera.intrinsics;
    let list = |v: &[f64]| v.iter().map(|x| real(*x)).collect::<Vec<_>>().join(", ");
    let block = |name: &str, rows: usize, cols: usize, v: &[f64]| {
        format!(
            "{name}:\n  rows: {rows}\n  cols: {cols}\n  data: [{}]\n",
            list(v)
        )
    };
    let name = match parse_yaml(&format!("n: {camera_name}\n"))
        .ok()
        .and_then(|r| r.get("n").cloned())
    {
        Some(FsNode::Str(s)) if s == camera_name => camera_name.to_string(),
        _ => format!(
            "\"{}\"",
            camera_name.replace('\\', "\\\\").replace('"', "\\\"")
        ),
    };
    let mut out = format!(
        "image_width: {}\nimage_height: {}\ncamera_name: {name}\n",
        k.width, k.height
    );
    out += &block(
        "camera_matrix",
        3,
        3,
        &[k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0],
    );
    out += "distortion_model: plumb_bob\n";
    out += &block("distortion_coefficients", 1, 5, &camera.distortion.coeffs());
    out += &block(
        "rectification_matrix",
        3,
        3,
        &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
    );
    out += &block(
        "projection_matrix",
        3,
        4,
        &[
            k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
        ],
    );
    out
}

#[cfg(test)]
#[allow(clippy::excessive_precision)] // values copied from real files
mod tests {
    use super::*;

    // camera_calibration_parsers' own test file layout.
    const ROS: &str = "image_width: 640\nimage_height: 480\ncamera_name: narrow_stereo\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [430.15433, 0, 311.71379, 0, 430.60476, 221.06337, 0, 0, 1]\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [-0.363528858080088, 0.16117037733986861, -8.1109585007538829e-05, -0.00044776712298447841, 0]\nrectification_matrix:\n  rows: 3\n  cols: 3\n  data: [0.99806, 0.00148, 0.06213, -0.00139, 1, -0.00016, -0.06213, 7e-05, 0.99807]\nprojection_matrix:\n  rows: 3\n  cols: 4\n  data: [295.53402, 0, 285.55281, 0, 0, 295.53402, 223.29239, 0, 0, 0, 1, 0]\n";

    #[test]
    fn reads_and_writes() {
        let info = parse_camera_info_full(ROS).unwrap();
        assert_eq!(info.camera_name, "narrow_stereo");
        assert_eq!((info.model.width(), info.model.height()), (640, 480));
        assert_eq!(info.model.intrinsics.fx, 430.15433);
        assert_eq!(info.model.distortion.k1, -0.363528858080088);
        assert_eq!(info.rectification[2][1], 7e-05);
        assert_eq!(info.projection[1][2], 223.29239);
        assert_eq!(
            parse_camera_info(&write_camera_info(&info.model, "narrow_stereo")).unwrap(),
            info.model
        );
        let flow = "image_width: 4\nimage_height: 3\ncamera_matrix: {rows: 3, cols: 3, data: [2, 0, 1.5, 0, 2, 1, 0, 0, 1]}\ndistortion_coefficients: {rows: 1, cols: 0, data: []}\n";
        assert_eq!(parse_camera_info(flow).unwrap().intrinsics.cx, 1.5);
        let odd_name = write_camera_info(&info.model, "a: \"b\"");
        assert_eq!(
            parse_camera_info_full(&odd_name).unwrap().camera_name,
            "a: \"b\""
        );
    }

    #[test]
    fn bad_files_name_the_key() {
        let e = parse_camera_info(&ROS.replace("image_width: 640\n", "")).unwrap_err();
        assert_eq!(
            e,
            CameraError::MissingField {
                field: "CameraInfo: image_width".into()
            }
        );
        let e = parse_camera_info(&ROS.replace("430.15433", "0")).unwrap_err();
        assert!(
            e.to_string().contains("CameraInfo: camera_matrix (fx)"),
            "{e}"
        );
        let e = parse_camera_info(&ROS.replace("plumb_bob", "equidistant")).unwrap_err();
        assert!(
            e.to_string().contains("CameraInfo: distortion_model"),
            "{e}"
        );
        let e = parse_camera_info(&ROS.replace("  cols: 4\n", "  cols: 3\n")).unwrap_err();
        assert!(
            e.to_string().contains("CameraInfo: projection_matrix"),
            "{e}"
        );
        let e = parse_camera_info(&ROS[..200]).unwrap_err();
        assert!(
            matches!(
                e,
                CameraError::Parse {
                    format: "CameraInfo",
                    ..
                }
            ),
            "{e}"
        );
        let e =
            parse_camera_info(&ROS.replace("image_height: 480", "image_height: -4")).unwrap_err();
        assert!(e.to_string().contains("CameraInfo: image_height"), "{e}");
    }
}
