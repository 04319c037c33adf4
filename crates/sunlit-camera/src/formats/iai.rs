//! iai_kinect2 calibration files (`kinect2_calibration` output, OpenCV FileStorage YAML).
//!
//! - `calib_color.yaml`, `calib_ir.yaml`: `cameraMatrix` (3x3), `distortionCoefficients` (1x5; 1x8 "rational" only
//!   if k4..k6 are zero), `rotation` (rectification, identity) and `projection` (4x4) — the last two are written, not
//!   needed for reading.
//! - `calib_pose.yaml`: `rotation`, `translation` map IR/depth-camera points into the colour camera (metres), so they
//!   are `color_from_depth`; `essential` / `fundamental` are written for OpenCV users, not read.
//! - `calib_depth.yaml`: `depthShift` (mm, added to raw depth). Optional: one real sensor has none → 0.
//!
//! The files carry no image size: colour is [`KINECT2_COLOR_SIZE`] (1920x1080) and IR [`KINECT2_IR_SIZE`] (512x424)
//! unless [`parse_kinect2_sized`] is told otherwise.
//!
//! ```
//! use sunlit_camera::formats::iai::{parse_calib_camera, write_calib_camera, KINECT2_IR_SIZE};
//! use sunlit_camera::{CameraModel, Distortion, Intrinsics};
//! let ir = CameraModel::new(Intrinsics::new(512, 424, 365.0, 365.5, 257.2, 210.8).unwrap(), Distortion::default());
//! let text = write_calib_camera(&ir);
//! assert_eq!(parse_calib_camera(&text, "calib_ir.yaml", KINECT2_IR_SIZE).unwrap(), ir);
//! ```

use super::opencv::{parse_yaml, write_yaml, FsMat, FsNode};
use crate::error::invalid;
use crate::transform::{mat_mul, transpose};
use crate::{
    CameraError, CameraModel, Distortion, Intrinsics, Mat3, Result, RgbdCalibration, RigidTransform,
};

/// Kinect v2 colour image size, used when a calibration file does not say.
pub const KINECT2_COLOR_SIZE: (usize, usize) = (1920, 1080);
/// Kinect v2 IR / depth image size.
pub const KINECT2_IR_SIZE: (usize, usize) = (512, 424);

/// The four iai_kinect2 files of one sensor → an [`RgbdCalibration`] at the Kinect v2 sizes.
/// `depth_yaml` is `calib_depth.yaml` if the sensor has one (`None` → depth shift 0).
pub fn parse_kinect2(
    color_yaml: &str,
    ir_yaml: &str,
    pose_yaml: &str,
    depth_yaml: Option<&str>,
) -> Result<RgbdCalibration> {
    parse_kinect2_sized(
        color_yaml,
        ir_yaml,
        pose_yaml,
        depth_yaml,
        KINECT2_COLOR_SIZE,
        KINECT2_IR_SIZE,
    )
}

/// [`parse_kinect2`] for other image sizes `(width, height)` (e.g. a calibration made at 960x540).
pub fn parse_kinect2_sized(
    color_yaml: &str,
    ir_yaml: &str,
    pose_yaml: &str,
    depth_yaml: Option<&str>,
    color_size: (usize, usize),
    ir_size: (usize, usize),
) -> Result<RgbdCalibration> {
    let color = parse_calib_camera(color_yaml, "calib_color.yaml", color_size)?;
    let depth = parse_calib_camera(ir_yaml, "calib_ir.yaml", ir_size)?;
    for (cam, role, kinect) in [
        (&color, "calib_color.yaml", KINECT2_COLOR_SIZE),
        (&depth, "calib_ir.yaml", KINECT2_IR_SIZE),
    ] {
        check_centred(cam, kinect).map_err(|e| e.in_role(role))?;
    }
    Ok(RgbdCalibration {
        color,
        depth,
        color_from_depth: parse_calib_pose(pose_yaml)?,
        depth_shift_mm: match depth_yaml {
            Some(t) => parse_calib_depth(t)?,
            None => 0.0,
        },
    })
}

/// How far (share of the image side) the principal point of an iai_kinect2 camera may lie from the image centre.
/// Real lenses stay within a few percent; a calibration applied to images of another size lands far off.
pub const MAX_CENTRE_OFFSET: f64 = 0.15;

/// iai_kinect2 files carry no image size, so the size they are applied to is a claim: a principal point far from
/// that image's centre says the files were made for another size (a 1920x1080 calibration on 320x180 images).
fn check_centred(cam: &CameraModel, kinect: (usize, usize)) -> Result<()> {
    let k = &cam.intrinsics;
    let (dx, dy) = (
        (k.cx - (k.width as f64 - 1.0) / 2.0).abs() / k.width as f64,
        (k.cy - (k.height as f64 - 1.0) / 2.0).abs() / k.height as f64,
    );
    if dx > MAX_CENTRE_OFFSET || dy > MAX_CENTRE_OFFSET {
        return Err(invalid(
            "cameraMatrix",
            format!(
                "principal point ({}, {}) is far from the centre of the {}x{} images it is applied to: these files \
                 carry no image size and were made for another one (a Kinect v2 camera is {}x{}); use images of \
                 the calibrated size or scale the calibration explicitly",
                k.cx, k.cy, k.width, k.height, kinect.0, kinect.1
            ),
        ));
    }
    Ok(())
}

fn root(text: &str, role: &'static str) -> Result<FsNode> {
    match parse_yaml(text).map_err(|e| e.in_role(role))? {
        m @ FsNode::Map(_) => Ok(m),
        other => Err(CameraError::Parse {
            format: role,
            line: 1,
            reason: format!("expected a map of keys, found {}", other.kind()),
        }),
    }
}

/// One camera file (`calib_color.yaml` or `calib_ir.yaml`; `role` names it in errors) for an image of `size`.
pub fn parse_calib_camera(
    text: &str,
    role: &'static str,
    size: (usize, usize),
) -> Result<CameraModel> {
    let r = root(text, role)?;
    let k = r
        .mat("cameraMatrix")
        .and_then(|m| m.mat3("cameraMatrix"))
        .map_err(|e| e.in_role(role))?;
    let intrinsics = intrinsics_from_k(&k, size).map_err(|e| e.in_role(role))?;
    let dist = r
        .mat("distortionCoefficients")
        .map_err(|e| e.in_role(role))?;
    let distortion =
        distortion_from_mat(dist, "distortionCoefficients").map_err(|e| e.in_role(role))?;
    let cam = CameraModel::new(intrinsics, distortion);
    cam.check_plausible().map_err(|e| {
        let field = match &e {
            CameraError::InvalidParameter { field, .. }
                if field.starts_with('k') || field.starts_with('p') =>
            {
                "distortionCoefficients"
            }
            _ => "cameraMatrix",
        };
        e.under(field).in_role(role)
    })?;
    Ok(cam)
}

/// A 3x3 camera matrix (zero skew, last row 0 0 1) at `size` → intrinsics; errors name `cameraMatrix`.
pub(crate) fn intrinsics_from_k(k: &Mat3, size: (usize, usize)) -> Result<Intrinsics> {
    let field = "cameraMatrix";
    if k[0][1] != 0.0 {
        return Err(invalid(
            field,
            format!("skew K[0][1] = {} is not supported (must be 0)", k[0][1]),
        ));
    }
    if k[1][0] != 0.0 || k[2][0] != 0.0 || k[2][1] != 0.0 || k[2][2] != 1.0 {
        return Err(invalid(
            field,
            format!(
                "not a camera matrix: rows 2-3 are {:?} {:?}, expected [0, fy, cy] [0, 0, 1]",
                k[1], k[2]
            ),
        ));
    }
    Intrinsics::new(size.0, size.1, k[0][0], k[1][1], k[0][2], k[1][2]).map_err(|e| e.under(field))
}

pub(crate) fn distortion_from_mat(m: &FsMat, field: &str) -> Result<Distortion> {
    if m.rows != 1 && m.cols != 1 {
        return Err(invalid(
            field,
            format!("expected a vector, got a {}x{} matrix", m.rows, m.cols),
        ));
    }
    let n = m.rows * m.cols;
    if !matches!(n, 4 | 5 | 8 | 12 | 14) || m.data.len() != n {
        return Err(invalid(
            field,
            format!("{n} coefficients; OpenCV writes 4, 5, 8, 12 or 14"),
        ));
    }
    Distortion::from_coeffs(&m.data, field)
}

/// `calib_pose.yaml` → `color_from_depth`.
pub fn parse_calib_pose(text: &str) -> Result<RigidTransform> {
    const ROLE: &str = "calib_pose.yaml";
    let r = root(text, ROLE)?;
    let rot = r
        .mat("rotation")
        .and_then(|m| m.mat3("rotation"))
        .map_err(|e| e.in_role(ROLE))?;
    let t = r
        .mat("translation")
        .and_then(|m| m.vector(3, "translation"))
        .map_err(|e| e.in_role(ROLE))?;
    crate::model::check_baseline(&[t[0], t[1], t[2]], "translation")
        .map_err(|e| e.in_role(ROLE))?;
    RigidTransform::new(rot, [t[0], t[1], t[2]], "rotation").map_err(|e| e.in_role(ROLE))
}

/// `calib_depth.yaml` → the depth shift in millimetres.
pub fn parse_calib_depth(text: &str) -> Result<f64> {
    const ROLE: &str = "calib_depth.yaml";
    let r = root(text, ROLE)?;
    let v = r.f64("depthShift").map_err(|e| e.in_role(ROLE))?;
    crate::model::check_depth_shift(v, "depthShift").map_err(|e| e.in_role(ROLE))?;
    Ok(v)
}

fn mat(rows: usize, cols: usize, data: Vec<f64>) -> FsNode {
    FsNode::Mat(FsMat {
        rows,
        cols,
        dt: "d".into(),
        data,
    })
}

fn k_rows(k: &Intrinsics) -> Mat3 {
    [[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]]
}

/// `calib_color.yaml` / `calib_ir.yaml` content for `camera` (rotation = identity, projection = [K 0; 0 1] as
/// kinect2_calibration writes them).
pub fn write_calib_camera(camera: &CameraModel) -> String {
    let k = &camera.intrinsics;
    let km = k_rows(k);
    let mut p = vec![0.0; 16];
    for (i, row) in km.iter().enumerate() {
        p[i * 4..i * 4 + 3].copy_from_slice(row);
    }
    p[15] = 1.0;
    write_yaml(&FsNode::Map(vec![
        (
            "cameraMatrix".into(),
            mat(3, 3, km.iter().flatten().copied().collect()),
        ),
        (
            "distortionCoefficients".into(),
            mat(1, 5, camera.distortion.coeffs().to_vec()),
        ),
        (
            "rotation".into(),
            mat(3, 3, vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]),
        ),
        ("projection".into(), mat(4, 4, p)),
    ]))
}

fn essential(color_from_depth: &RigidTransform) -> Mat3 {
    let t = color_from_depth.translation();
    let tx = [[0.0, -t[2], t[1]], [t[2], 0.0, -t[0]], [-t[1], t[0], 0.0]];
    mat_mul(&tx, color_from_depth.rotation())
}

/// `calib_pose.yaml` content: `rotation`, `translation` and the essential matrix `[t]x R` (no fundamental matrix:
/// that needs the intrinsics, see [`write_calib_pose_full`]).
pub fn write_calib_pose(color_from_depth: &RigidTransform) -> String {
    write_yaml(&FsNode::Map(pose_entries(color_from_depth)))
}

fn pose_entries(color_from_depth: &RigidTransform) -> Vec<(String, FsNode)> {
    vec![
        (
            "rotation".into(),
            mat(
                3,
                3,
                color_from_depth
                    .rotation()
                    .iter()
                    .flatten()
                    .copied()
                    .collect(),
            ),
        ),
        (
            "translation".into(),
            mat(3, 1, color_from_depth.translation().to_vec()),
        ),
        (
            "essential".into(),
            mat(
                3,
                3,
                essential(color_from_depth)
                    .iter()
                    .flatten()
                    .copied()
                    .collect(),
            ),
        ),
    ]
}

/// `calib_pose.yaml` as kinect2_calibration writes it, with the fundamental matrix
/// `F = K_color^-T E K_ir^-1` scaled to `F[2][2] = 1` (OpenCV's `stereoCalibrate` convention).
pub fn write_calib_pose_full(calibration: &RgbdCalibration) -> String {
    let mut entries = pose_entries(&calibration.color_from_depth);
    let inv_k = |k: &Intrinsics| {
        [
            [1.0 / k.fx, 0.0, -k.cx / k.fx],
            [0.0, 1.0 / k.fy, -k.cy / k.fy],
            [0.0, 0.0, 1.0],
        ]
    };
    let e = essential(&calibration.color_from_depth);
    let mut f = mat_mul(
        &mat_mul(&transpose(&inv_k(&calibration.color.intrinsics)), &e),
        &inv_k(&calibration.depth.intrinsics),
    );
    let s = f[2][2];
    if s != 0.0 && s.is_finite() {
        f.iter_mut().flatten().for_each(|v| *v /= s);
    }
    entries.push((
        "fundamental".into(),
        mat(3, 3, f.iter().flatten().copied().collect()),
    ));
    write_yaml(&FsNode::Map(entries))
}

/// `calib_depth.yaml` content.
pub fn write_calib_depth(depth_shift_mm: f64) -> String {
    write_yaml(&FsNode::Map(vec![(
        "depthShift".into(),
        FsNode::Real(depth_shift_mm),
    )]))
}

#[cfg(test)]
#[allow(clippy::excessive_precision)] // values copied from real files
mod tests {
    use super::*;

    const COLOR: &str = "%YAML:1.0\n---\ncameraMatrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1.0664507059299046e+03, 0., 9.4765346542766179e+02, 0.,\n       1.0656402050280681e+03, 5.3970300703286716e+02, 0., 0., 1. ]\ndistortionCoefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 7.7355828816755193e-02, -1.4462082685672481e-01,\n       2.1641752178492200e-03, -5.8784624693274097e-05,\n       6.5928658920441113e-02 ]\n";

    #[test]
    fn reads_a_real_colour_file() {
        let c = parse_calib_camera(COLOR, "calib_color.yaml", KINECT2_COLOR_SIZE).unwrap();
        assert_eq!(c.intrinsics.fx, 1.0664507059299046e+03);
        assert_eq!(c.intrinsics.cy, 5.3970300703286716e+02);
        assert_eq!(c.distortion.p2, -5.8784624693274097e-05);
        assert_eq!((c.width(), c.height()), (1920, 1080));
        assert_eq!(
            parse_calib_camera(
                &write_calib_camera(&c),
                "calib_color.yaml",
                KINECT2_COLOR_SIZE
            )
            .unwrap(),
            c
        );
    }

    #[test]
    fn bad_camera_files_name_role_and_key() {
        let role = "calib_color.yaml";
        let e = parse_calib_camera(
            &COLOR.replace("1.0664507059299046e+03", "0."),
            role,
            KINECT2_COLOR_SIZE,
        )
        .unwrap_err();
        assert!(
            matches!(&e, CameraError::InvalidParameter { field, .. } if field == "calib_color.yaml: cameraMatrix (fx)"),
            "{e}"
        );
        let e = parse_calib_camera(
            &COLOR.replace("1.0664507059299046e+03", ".Nan"),
            role,
            KINECT2_COLOR_SIZE,
        )
        .unwrap_err();
        assert!(
            matches!(&e, CameraError::InvalidParameter { field, .. } if field == "calib_color.yaml: cameraMatrix"),
            "{e}"
        );
        let e = parse_calib_camera(
            &COLOR.replace("cameraMatrix", "cameraMatrx"),
            role,
            KINECT2_COLOR_SIZE,
        )
        .unwrap_err();
        assert_eq!(
            e,
            CameraError::MissingField {
                field: "calib_color.yaml: cameraMatrix".into()
            }
        );
        let e = parse_calib_camera(
            &COLOR
                .replacen("rows: 3", "rows: 2", 1)
                .replacen(", 0., 0., 1. ]", " ]", 1),
            role,
            KINECT2_COLOR_SIZE,
        );
        assert!(e
            .unwrap_err()
            .to_string()
            .contains("calib_color.yaml: cameraMatrix"));
        let e = parse_calib_camera(
            &COLOR.replacen("0., 0., 1. ]", "0., 0. ]", 1),
            role,
            KINECT2_COLOR_SIZE,
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .contains("calib_color.yaml at line 3: `cameraMatrix`"),
            "{e}"
        );
        let three = "distortionCoefficients: !!opencv-matrix\n   rows: 1\n   cols: 3\n   dt: d\n   data: [ 0.1, 0.2, 0.3 ]\n";
        let e = parse_calib_camera(
            &format!("{}{three}", &COLOR[..COLOR.find("distortion").unwrap()]),
            role,
            KINECT2_COLOR_SIZE,
        )
        .unwrap_err();
        assert!(e.to_string().contains("distortionCoefficients"), "{e}");
        let e =
            parse_calib_camera(&COLOR[..COLOR.len() / 2], role, KINECT2_COLOR_SIZE).unwrap_err();
        assert!(
            matches!(
                e,
                CameraError::Parse {
                    format: "calib_color.yaml",
                    ..
                }
            ),
            "{e}"
        );
        let e = parse_calib_camera("garbage ]] text", role, KINECT2_COLOR_SIZE).unwrap_err();
        assert!(
            matches!(
                e,
                CameraError::Parse {
                    format: "calib_color.yaml",
                    ..
                }
            ),
            "{e}"
        );
        let e = parse_calib_camera(COLOR, role, (0, 1080)).unwrap_err();
        assert!(e.to_string().contains("calib_color.yaml"), "{e}");
    }

    #[test]
    fn pose_and_depth_round_trip_and_validate() {
        let pose =
            RigidTransform::from_rodrigues([0.001, -0.003, 0.007], [-0.0503, 0.00068, -0.0074]);
        assert_eq!(parse_calib_pose(&write_calib_pose(&pose)).unwrap(), pose);
        assert_eq!(
            parse_calib_depth(&write_calib_depth(-23.750166734104035)).unwrap(),
            -23.750166734104035
        );
        let bent = "%YAML:1.0\n---\nrotation: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0.1, 0., 0., 1., 0., 0., 0., 1. ]\ntranslation: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ -0.05, 0., 0. ]\n";
        let e = parse_calib_pose(bent).unwrap_err();
        assert!(
            matches!(&e, CameraError::InvalidParameter { field, .. } if field == "calib_pose.yaml: rotation"),
            "{e}"
        );
        let e = parse_calib_pose("%YAML:1.0\nrotation: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n").unwrap_err();
        assert_eq!(
            e,
            CameraError::MissingField {
                field: "calib_pose.yaml: translation".into()
            }
        );
        let e = parse_calib_depth("%YAML:1.0\ndepthShift: abc\n").unwrap_err();
        assert!(
            e.to_string().contains("calib_depth.yaml: depthShift"),
            "{e}"
        );
        let e = parse_calib_depth("%YAML:1.0\ndepthShift: .Inf\n").unwrap_err();
        assert!(
            e.to_string().contains("calib_depth.yaml: depthShift"),
            "{e}"
        );
    }
}
