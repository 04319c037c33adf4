//! The rig calibration a ROS camera publishes: each camera's `CameraInfo` and the depth camera's pose on TF.
//! Shared by bags (`crate::bag`) and the live node (`sunlit node run` without `--calib`), so both build the same
//! calibration from the same messages.

use super::convert::{camera_info_from_msg, check_info_size};
use super::msgs::{CameraInfoMsg, TfMessage, TransformStampedMsg};
use crate::calib::SizeHint;
use crate::IoError;
use sunlit_camera::{RgbdCalibration, RigidTransform};

/// One camera of the rig as ROS describes it.
#[derive(Debug, Clone, Copy)]
pub struct RigCamera<'a> {
    /// The camera's `CameraInfo`.
    pub info: &'a CameraInfoMsg,
    /// Frame id of the camera's images (the TF frame its pose is looked up for).
    pub frame_id: &'a str,
    /// Where the `CameraInfo` came from, for errors (a topic; a bag and topic).
    pub origin: &'a str,
}

/// The rig calibration from the depth grid's camera and (optionally) the colour camera, each `CameraInfo` checked
/// against the image sizes in `hint`. `color_from_depth(colour frame, depth frame)` is asked only when the frame
/// ids differ. Without a colour camera the colour camera is taken to be the depth camera (an IR + depth rig).
pub fn rig_calibration(
    depth: RigCamera,
    color: Option<RigCamera>,
    hint: SizeHint,
    color_from_depth: impl FnOnce(&str, &str) -> Result<RigidTransform, IoError>,
) -> Result<RgbdCalibration, IoError> {
    if let Some(size) = hint.depth {
        check_info_size(depth.info, "depth", size).map_err(|e| e.at(depth.origin))?;
    }
    let depth_model = camera_info_from_msg(depth.info)
        .map_err(|e| e.at(depth.origin))?
        .model;
    let Some(c) = color else {
        return Ok(RgbdCalibration {
            color: depth_model,
            depth: depth_model,
            color_from_depth: RigidTransform::identity(),
            depth_shift_mm: 0.0,
        });
    };
    if let Some(size) = hint.color {
        check_info_size(c.info, "colour", size).map_err(|e| e.at(c.origin))?;
    }
    let color_model = camera_info_from_msg(c.info)
        .map_err(|e| e.at(c.origin))?
        .model;
    let color_from_depth = if c.frame_id == depth.frame_id {
        RigidTransform::identity()
    } else {
        color_from_depth(c.frame_id, depth.frame_id)?
    };
    let rig = RgbdCalibration {
        color: color_model,
        depth: depth_model,
        color_from_depth,
        depth_shift_mm: 0.0,
    };
    // the cameras were checked one by one above; what is left is the transform between them
    rig.validate().map_err(|e| IoError::Message {
        origin: format!("transform {} -> {}", depth.frame_id, c.frame_id),
        msg_type: "tf2_msgs/TFMessage".into(),
        field: "transforms".into(),
        reason: e.to_string(),
    })?;
    Ok(rig)
}

/// `parent_from_child` among `transforms` (one hop, either direction; leading `/` ignored), if there.
pub fn find_transform<'a>(
    transforms: impl IntoIterator<Item = &'a TransformStampedMsg>,
    parent: &str,
    child: &str,
) -> Result<Option<RigidTransform>, IoError> {
    let norm = |s: &str| s.trim_start_matches('/').to_string();
    let (parent, child) = (norm(parent), norm(child));
    for t in transforms {
        let (p, ch) = (norm(&t.header.frame_id), norm(&t.child_frame_id));
        let forward = p == parent && ch == child;
        if forward || (p == child && ch == parent) {
            let x = transform_from_tf(t)?;
            return Ok(Some(if forward { x } else { x.inverse() }));
        }
    }
    Ok(None)
}

fn transform_from_tf(t: &TransformStampedMsg) -> Result<RigidTransform, IoError> {
    let [x, y, z, w] = t.rotation;
    let n = (x * x + y * y + z * z + w * w).sqrt();
    let bad =
        |reason: String| super::wire::msg_error(TfMessage::TYPE, "transform.rotation", reason);
    if !(n.is_finite() && (n - 1.0).abs() < 1e-3) {
        return Err(bad(format!(
            "quaternion {:?} is not a unit quaternion",
            t.rotation
        )));
    }
    let (x, y, z, w) = (x / n, y / n, z / n, w / n);
    let r = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - z * w),
            2.0 * (x * z + y * w),
        ],
        [
            2.0 * (x * y + z * w),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - x * w),
        ],
        [
            2.0 * (x * z - y * w),
            2.0 * (y * z + x * w),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    RigidTransform::new(r, t.translation, "transform").map_err(|e| bad(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::{camera_info_msg, Header};
    use sunlit_camera::{CameraModel, Distortion, Intrinsics};

    fn cam(w: usize, h: usize, f: f64) -> CameraModel {
        CameraModel::new(
            Intrinsics::new(w, h, f, f, w as f64 / 2.0, h as f64 / 2.0).unwrap(),
            Distortion::default(),
        )
    }

    #[test]
    fn rig_from_camera_infos_and_tf() {
        let h = |f: &str| Header {
            frame_id: f.into(),
            ..Default::default()
        };
        let di = camera_info_msg(&cam(512, 424, 365.0), h("ir"));
        let ci = camera_info_msg(&cam(480, 270, 260.0), h("rgb"));
        let tf = TransformStampedMsg {
            header: h("/rgb"),
            child_frame_id: "ir".into(),
            translation: [0.05, 0.0, 0.0],
            rotation: [0.0, 0.0, 0.0, 1.0],
        };
        let d = RigCamera {
            info: &di,
            frame_id: "ir",
            origin: "/sd/camera_info",
        };
        let c = RigCamera {
            info: &ci,
            frame_id: "rgb",
            origin: "/hd/camera_info",
        };
        let hint = SizeHint {
            depth: Some((512, 424)),
            color: Some((480, 270)),
        };
        let look = |p: &str, ch: &str| {
            find_transform([&tf], p, ch)?
                .ok_or_else(|| super::super::wire::msg_error("tf", "transforms", "none"))
        };
        let r = rig_calibration(d, Some(c), hint, look).unwrap();
        assert_eq!(r.depth, cam(512, 424, 365.0));
        assert_eq!(r.color, cam(480, 270, 260.0));
        assert_eq!(r.color_from_depth.translation(), &[0.05, 0.0, 0.0]);
        // the inverse direction is found too
        let back = find_transform([&tf], "ir", "rgb").unwrap().unwrap();
        assert_eq!(back.translation(), &[-0.05, 0.0, 0.0]);
        // depth only: the colour camera is the depth camera
        let r = rig_calibration(d, None, hint, look).unwrap();
        assert_eq!(r.color, r.depth);
        // a CameraInfo that disagrees with the images is an error naming its topic, not a panic
        let bad = SizeHint {
            depth: Some((640, 480)),
            color: None,
        };
        let e = rig_calibration(d, None, bad, look).unwrap_err().to_string();
        assert!(
            e.contains("/sd/camera_info") && e.contains("640x480"),
            "{e}"
        );
    }
}
