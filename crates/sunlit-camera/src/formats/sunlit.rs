//! Sunlit's own calibration TOML: one file for a ToF + RGB rig, or one for a single camera.
//!
//! Units are in the key names where they are not pixels. Reals are written in their shortest round-trip form, so
//! `parse(write(x)) == x` exactly. Unknown keys are errors (a typo must not silently fall back to a default).
//!
//! A rig (`format = "sunlit-rgbd"`):
//! ```toml
//! format = "sunlit-rgbd"
//! version = 1
//! # Added to every raw depth value (iai_kinect2's depthShift).
//! depth_shift_mm = -23.75
//!
//! [color]
//! width = 1920
//! height = 1080
//! fx = 1066.45
//! fy = 1065.64
//! cx = 947.65
//! cy = 539.70
//! # Brown–Conrady in OpenCV's meaning; omitted = no distortion.
//! distortion = { k1 = 0.0774, k2 = -0.1446, p1 = 0.0022, p2 = -0.0001, k3 = 0.0659 }
//!
//! [depth]
//! width = 512
//! height = 424
//! fx = 365.0
//! fy = 365.5
//! cx = 257.2
//! cy = 210.8
//!
//! # p_color = rotation * p_depth + translation_m
//! [color_from_depth]
//! rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
//! translation_m = [-0.052, 0.0, 0.0]
//! ```
//! A single camera (`format = "sunlit-camera"`) has `format`, `version` and one `[camera]` table like `[color]`.
//!
//! ```
//! use sunlit_camera::formats::sunlit::{parse_rgbd_toml, write_rgbd_toml};
//! use sunlit_camera::{CameraModel, Distortion, Intrinsics, RgbdCalibration, RigidTransform};
//! let cam = |w, h, f| CameraModel::new(Intrinsics::new(w, h, f, f, w as f64 / 2.0, h as f64 / 2.0).unwrap(), Distortion::default());
//! let rig = RgbdCalibration { color: cam(1920, 1080, 1060.0), depth: cam(512, 424, 365.0),
//!     color_from_depth: RigidTransform::from_translation([-0.052, 0.0, 0.0]), depth_shift_mm: 0.0 };
//! assert_eq!(parse_rgbd_toml(&write_rgbd_toml(&rig)).unwrap(), rig);
//! ```

use toml::{Table, Value};

use crate::error::{invalid, missing};
use crate::{
    CameraError, CameraModel, Distortion, Intrinsics, Mat3, Result, RgbdCalibration, RigidTransform,
};

const FORMAT: &str = "Sunlit TOML";
const RIG: &str = "sunlit-rgbd";
const CAMERA: &str = "sunlit-camera";

fn parse_table(text: &str) -> Result<Table> {
    text.parse::<Table>().map_err(|e| {
        let line = e.span().map_or(0, |s| {
            text.as_bytes()[..s.start.min(text.len())]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
                + 1
        });
        CameraError::Parse {
            format: FORMAT,
            line,
            reason: e.message().to_string(),
        }
    })
}

/// Fails on keys of `t` not in `known`; `path` prefixes the field.
fn no_unknown(t: &Table, known: &[&str], path: &str) -> Result<()> {
    match t.keys().find(|k| !known.contains(&k.as_str())) {
        Some(k) => Err(invalid(
            join(path, k),
            format!("unknown key (expected one of: {})", known.join(", ")),
        )),
        None => Ok(()),
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

fn get<'a>(t: &'a Table, key: &str, path: &str) -> Result<&'a Value> {
    t.get(key).ok_or_else(|| missing(join(path, key)))
}

fn real(v: &Value, field: &str) -> Result<f64> {
    let x = match v {
        Value::Float(f) => *f,
        Value::Integer(i) => *i as f64,
        other => {
            return Err(invalid(
                field,
                format!("expected a number, found {}", other.type_str()),
            ))
        }
    };
    if !x.is_finite() {
        return Err(invalid(field, format!("must be finite, got {x}")));
    }
    Ok(x)
}

fn table<'a>(t: &'a Table, key: &str, path: &str) -> Result<&'a Table> {
    let field = join(path, key);
    get(t, key, path)?
        .as_table()
        .ok_or_else(|| invalid(field, "expected a table"))
}

fn reals(v: &Value, n: usize, field: &str) -> Result<Vec<f64>> {
    let a = v
        .as_array()
        .ok_or_else(|| invalid(field, format!("expected an array of {n} numbers")))?;
    if a.len() != n {
        return Err(invalid(field, format!("{} values, expected {n}", a.len())));
    }
    a.iter()
        .enumerate()
        .map(|(i, x)| real(x, &format!("{field}[{i}]")))
        .collect()
}

fn header(t: &Table, want: &str) -> Result<()> {
    let format = get(t, "format", "")?
        .as_str()
        .ok_or_else(|| invalid("format", "expected a string"))?;
    if format != want {
        return Err(invalid("format", format!("`{format}`, expected `{want}`")));
    }
    match get(t, "version", "")?.as_integer() {
        Some(1) => Ok(()),
        _ => Err(invalid("version", "only version 1 is known")),
    }
}

fn camera(t: &Table, path: &str) -> Result<CameraModel> {
    no_unknown(
        t,
        &["width", "height", "fx", "fy", "cx", "cy", "distortion"],
        path,
    )?;
    let size = |key: &str| -> Result<usize> {
        let field = join(path, key);
        get(t, key, path)?
            .as_integer()
            .and_then(|v| usize::try_from(v).ok())
            .filter(|&v| v > 0 && v < 1 << 20)
            .ok_or_else(|| invalid(field, "expected a positive integer"))
    };
    let r = |key: &str| -> Result<f64> { real(get(t, key, path)?, &join(path, key)) };
    let intrinsics = Intrinsics::new(
        size("width")?,
        size("height")?,
        r("fx")?,
        r("fy")?,
        r("cx")?,
        r("cy")?,
    )
    .map_err(|e| match e {
        CameraError::InvalidParameter { field, reason } if !field.contains('.') => {
            CameraError::InvalidParameter {
                field: join(path, &field),
                reason,
            }
        }
        other => other,
    })?;
    let distortion = match t.get("distortion") {
        None => Distortion::default(),
        Some(v) => {
            let dpath = join(path, "distortion");
            let d = v
                .as_table()
                .ok_or_else(|| invalid(&dpath, "expected a table { k1, k2, p1, p2, k3 }"))?;
            let names = ["k1", "k2", "p1", "p2", "k3"];
            no_unknown(d, &names, &dpath)?;
            let mut c = [0.0; 5];
            for (ci, name) in c.iter_mut().zip(names) {
                if let Some(v) = d.get(name) {
                    *ci = real(v, &join(&dpath, name))?;
                }
            }
            Distortion::from_coeffs(&c, &dpath)?
        }
    };
    Ok(CameraModel::new(intrinsics, distortion))
}

/// A rig TOML → [`RgbdCalibration`].
pub fn parse_rgbd_toml(text: &str) -> Result<RgbdCalibration> {
    let t = parse_table(text)?;
    header(&t, RIG)?;
    no_unknown(
        &t,
        &[
            "format",
            "version",
            "depth_shift_mm",
            "color",
            "depth",
            "color_from_depth",
        ],
        "",
    )?;
    let pose = table(&t, "color_from_depth", "")?;
    no_unknown(pose, &["rotation", "translation_m"], "color_from_depth")?;
    let rot_v = get(pose, "rotation", "color_from_depth")?;
    let rows = rot_v
        .as_array()
        .filter(|a| a.len() == 3)
        .ok_or_else(|| invalid("color_from_depth.rotation", "expected 3 rows of 3 numbers"))?;
    let mut rotation: Mat3 = [[0.0; 3]; 3];
    for (i, row) in rows.iter().enumerate() {
        let v = reals(row, 3, &format!("color_from_depth.rotation[{i}]"))?;
        rotation[i].copy_from_slice(&v);
    }
    let tr = reals(
        get(pose, "translation_m", "color_from_depth")?,
        3,
        "color_from_depth.translation_m",
    )?;
    let color_from_depth =
        RigidTransform::new(rotation, [tr[0], tr[1], tr[2]], "color_from_depth.rotation")?;
    let depth_shift_mm = match t.get("depth_shift_mm") {
        None => 0.0,
        Some(v) => real(v, "depth_shift_mm")?,
    };
    let rig = RgbdCalibration {
        color: camera(table(&t, "color", "")?, "color")?,
        depth: camera(table(&t, "depth", "")?, "depth")?,
        color_from_depth,
        depth_shift_mm,
    };
    rig.validate().map_err(|e| match e {
        CameraError::InvalidParameter { field, reason } => CameraError::InvalidParameter {
            field: field.replace(
                "color_from_depth.translation",
                "color_from_depth.translation_m",
            ),
            reason,
        },
        other => other,
    })?;
    Ok(rig)
}

/// A single-camera TOML → [`CameraModel`].
pub fn parse_camera_toml(text: &str) -> Result<CameraModel> {
    let t = parse_table(text)?;
    header(&t, CAMERA)?;
    no_unknown(&t, &["format", "version", "camera"], "")?;
    let cam = camera(table(&t, "camera", "")?, "camera")?;
    cam.check_plausible().map_err(|e| e.under_dot("camera"))?;
    Ok(cam)
}

/// Shortest round-trip real that TOML reads as a float (`1.0`, `1e-5`).
fn f(x: f64) -> String {
    format!("{x:?}")
}

fn write_camera_table(out: &mut String, name: &str, c: &CameraModel) {
    let k = &c.intrinsics;
    out.push_str(&format!(
        "[{name}]\nwidth = {}\nheight = {}\nfx = {}\nfy = {}\ncx = {}\ncy = {}\n",
        k.width,
        k.height,
        f(k.fx),
        f(k.fy),
        f(k.cx),
        f(k.cy)
    ));
    let d = &c.distortion;
    out.push_str(
        "# Brown–Conrady (k1, k2, p1, p2, k3) in OpenCV's meaning; omitted = no distortion.\n",
    );
    out.push_str(&format!(
        "distortion = {{ k1 = {}, k2 = {}, p1 = {}, p2 = {}, k3 = {} }}\n",
        f(d.k1),
        f(d.k2),
        f(d.p1),
        f(d.p2),
        f(d.k3)
    ));
}

/// [`RgbdCalibration`] → rig TOML.
pub fn write_rgbd_toml(c: &RgbdCalibration) -> String {
    let mut out = format!("# Sunlit RGB-D calibration\nformat = \"{RIG}\"\nversion = 1\n");
    out.push_str(&format!(
        "# Added to every raw depth value (iai_kinect2's depthShift).\ndepth_shift_mm = {}\n\n",
        f(c.depth_shift_mm)
    ));
    write_camera_table(&mut out, "color", &c.color);
    out.push('\n');
    write_camera_table(&mut out, "depth", &c.depth);
    let r = c.color_from_depth.rotation();
    let t = c.color_from_depth.translation();
    let row = |i: usize| format!("[{}, {}, {}]", f(r[i][0]), f(r[i][1]), f(r[i][2]));
    out.push_str(&format!(
        "\n# p_color = rotation * p_depth + translation_m\n[color_from_depth]\nrotation = [{}, {}, {}]\ntranslation_m = [{}, {}, {}]\n",
        row(0),
        row(1),
        row(2),
        f(t[0]),
        f(t[1]),
        f(t[2])
    ));
    out
}

/// [`CameraModel`] → single-camera TOML.
pub fn write_camera_toml(c: &CameraModel) -> String {
    let mut out = format!("# Sunlit camera calibration\nformat = \"{CAMERA}\"\nversion = 1\n\n");
    write_camera_table(&mut out, "camera", c);
    out
}

#[cfg(test)]
#[allow(clippy::excessive_precision)] // values copied from real files
mod tests {
    use super::*;

    fn rig() -> RgbdCalibration {
        let cam = |w, h, fx: f64, d| {
            CameraModel::new(
                Intrinsics::new(w, h, fx, fx * 1.0007, 0.51 * w as f64, 0.49 * h as f64).unwrap(),
                d,
            )
        };
        RgbdCalibration {
            color: cam(
                1920,
                1080,
                1066.4507059299046,
                Distortion {
                    k1: 0.077,
                    k2: -0.1446,
                    p1: 2.16e-3,
                    p2: -5.87e-5,
                    k3: 0.0659,
                },
            ),
            depth: cam(512, 424, 364.96731702267442, Distortion::default()),
            color_from_depth: RigidTransform::from_rodrigues(
                [0.0004, 0.0031, 0.0071],
                [-0.050322817050817453, 6.7e-4, -7.4e-3],
            ),
            depth_shift_mm: -23.750166734104035,
        }
    }

    #[test]
    fn round_trips_exactly() {
        let r = rig();
        assert_eq!(parse_rgbd_toml(&write_rgbd_toml(&r)).unwrap(), r);
        assert_eq!(
            parse_camera_toml(&write_camera_toml(&r.color)).unwrap(),
            r.color
        );
    }

    #[test]
    fn bad_files_name_the_field() {
        let text = write_rgbd_toml(&rig());
        let e =
            parse_rgbd_toml(&text.replacen("fx = 1066.4507059299046", "fx = 0.0", 1)).unwrap_err();
        assert!(
            matches!(&e, CameraError::InvalidParameter { field, .. } if field == "color.fx"),
            "{e}"
        );
        let e = parse_rgbd_toml(&text.replacen("fx = 1066.4507059299046\n", "", 1)).unwrap_err();
        assert_eq!(
            e,
            CameraError::MissingField {
                field: "color.fx".into()
            }
        );
        let e =
            parse_rgbd_toml(&text.replacen("fx = 1066.4507059299046", "fx = nan", 1)).unwrap_err();
        assert!(e.to_string().contains("color.fx"), "{e}");
        let e = parse_rgbd_toml(&text.replacen("fx = 1066", "fxx = 1066", 1)).unwrap_err();
        assert!(e.to_string().contains("color.fxx"), "{e}");
        let e =
            parse_rgbd_toml(&text.replacen("rotation = [[0.9", "rotation = [[1.9", 1)).unwrap_err();
        assert!(
            matches!(&e, CameraError::InvalidParameter { field, .. } if field == "color_from_depth.rotation"),
            "{e}"
        );
        let e =
            parse_rgbd_toml(&text.replacen("rotation = [[", "rotation = [[1.3, ", 1)).unwrap_err();
        assert!(
            e.to_string().contains("color_from_depth.rotation[0]"),
            "{e}"
        );
        let e = parse_rgbd_toml(&text[..text.len() / 2]).unwrap_err();
        assert!(
            matches!(
                e,
                CameraError::Parse {
                    format: "Sunlit TOML",
                    ..
                } | CameraError::MissingField { .. }
            ),
            "{e}"
        );
        let e = parse_rgbd_toml("format = \"sunlit-camera\"\nversion = 1\n").unwrap_err();
        assert!(e.to_string().contains("`format`"), "{e}");
        let e = parse_rgbd_toml("this is = not [toml").unwrap_err();
        assert!(matches!(e, CameraError::Parse { line: 1, .. }), "{e}");
    }
}
