//! A synthetic RGB-D scene renderer: planes, boxes and upright person-sized capsules at known poses, ray-cast per
//! pixel through each camera's lens distortion, so depth, IR and colour are exact in both cameras of any rig.
//!
//! Registration is checked against the colour camera's own rendering of the scene (ground truth), never against
//! itself.
//!
//! ```
//! use sunlit_camera::{CameraModel, Distortion, Intrinsics, RgbdCalibration, RigidTransform};
//! use sunlit_register::synth::{render_rig, Scene};
//! let calib = RgbdCalibration {
//!     color: CameraModel::new(Intrinsics::new(96, 54, 53.0, 53.0, 47.5, 26.5).unwrap(), Distortion::default()),
//!     depth: CameraModel::new(Intrinsics::new(64, 53, 45.6, 45.6, 31.5, 26.0).unwrap(), Distortion::default()),
//!     color_from_depth: RigidTransform::from_translation([-0.052, 0.0, 0.0]),
//!     depth_shift_mm: 0.0,
//! };
//! let scene = Scene::person_in_front_of_wall(2.0, 4.0);
//! let frame = render_rig(&scene, &calib, &RigidTransform::identity()).unwrap();
//! assert_eq!(frame.depth.size(), (64, 53));
//! // the person stands in the middle of both views, about 2 m away (its front is nearer than its axis)
//! let z = frame.color_view.depth.get(48, 27).unwrap();
//! assert!(z > 1.7 && z < 2.0, "{z}");
//! ```

use sunlit_camera::{CameraModel, RgbdCalibration, RigidTransform, Vec3};
use sunlit_core::{DepthM, DepthMm, Gray8, Image, Ir16, Rgb8};

use crate::{RegisterError, Result};

/// A surface of the scene, in world coordinates (metres; OpenCV camera axes when the world is the colour camera:
/// x right, y down, z forward, so "up" is −y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// An infinite plane through `point` with normal `normal` (any length > 0).
    Plane {
        /// Any point of the plane.
        point: Vec3,
        /// Its normal (any length > 0; the side it points to does not matter).
        normal: Vec3,
    },
    /// A box centred at `center` with half side lengths `half_size` (x, y, z before rotation), turned by `yaw`
    /// radians about the vertical axis.
    Box {
        /// Centre of the box.
        center: Vec3,
        /// Half side lengths along the box's own x, y, z.
        half_size: Vec3,
        /// Turn about the vertical axis, radians.
        yaw: f64,
    },
    /// An upright capsule standing on `foot` (the lowest point), `height` tall including both caps.
    Capsule {
        /// The lowest point.
        foot: Vec3,
        /// Total height, metres, caps included.
        height: f64,
        /// Radius of the cylinder and of its caps, metres.
        radius: f64,
    },
}

/// Surface pattern.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Texture {
    /// One colour and albedo over the whole surface.
    Flat,
    /// A 3D checkerboard of `square_m` cubes; the dark squares have 70 % brightness.
    Checker {
        /// Side of a checker cube, metres.
        square_m: f64,
    },
}

/// How a surface looks: colour (before shading), IR albedo (0..=1) and pattern.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// RGB colour before shading.
    pub color: [u8; 3],
    /// IR albedo, 0..=1.
    pub albedo: f64,
    /// Surface pattern.
    pub texture: Texture,
}

impl Material {
    /// A material of one colour and albedo.
    pub fn flat(color: [u8; 3], albedo: f64) -> Self {
        Self {
            color,
            albedo,
            texture: Texture::Flat,
        }
    }
    /// A checkerboard of `square_m` cubes of `color` and its 70 % darker squares.
    pub fn checker(color: [u8; 3], albedo: f64, square_m: f64) -> Self {
        Self {
            color,
            albedo,
            texture: Texture::Checker { square_m },
        }
    }
}

/// A set of objects. Object `i` has id `i + 1` in rendered id maps (0 = nothing hit).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    /// The objects, in id order.
    pub objects: Vec<(Shape, Material)>,
}

/// What one camera sees of a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    /// Depth along the optical axis (metres, exact f32), 0 where nothing is hit.
    pub depth: Image<DepthM>,
    /// Object id per pixel (0 = nothing).
    pub object: Vec<u16>,
    /// Lambert-shaded colour with the objects' patterns.
    pub color: Image<Rgb8>,
    /// Active-illumination amplitude as a ToF camera at this position would see it: albedo · cos / distance².
    pub ir: Image<Ir16>,
}

/// A rig's frame rendered from a scene, with the ground truth that registration is measured against.
#[derive(Debug, Clone, PartialEq)]
pub struct RigFrame {
    /// What the depth sensor reports: round(z mm − depth_shift_mm), 0 where nothing is hit or out of u16 range.
    pub depth: Image<DepthMm>,
    /// IR on the depth grid.
    pub ir: Image<Ir16>,
    /// The colour image.
    pub color: Image<Rgb8>,
    /// Ground truth seen by the colour camera (exact depth, ids).
    pub color_view: View,
    /// Ground truth seen by the depth camera.
    pub depth_view: View,
    /// Colour pixels whose surface point the depth camera also sees (inside its grid and not hidden): 255, else 0.
    /// These are the pixels registration can give depth to.
    pub seen_by_depth: Image<Gray8>,
}

const UP: Vec3 = [0.0, -1.0, 0.0];

pub(crate) fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub(crate) fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub(crate) fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

/// A ray hit: parameter `t` along the ray, object index, unit normal.
#[derive(Debug, Clone, Copy)]
struct Hit {
    t: f64,
    object: usize,
    normal: Vec3,
}

pub(crate) const T_MIN: f64 = 1e-6;

fn hit_plane(o: Vec3, d: Vec3, point: Vec3, n: Vec3) -> Option<(f64, Vec3)> {
    let den = dot(n, d);
    if den.abs() < 1e-15 {
        return None;
    }
    let t = dot(n, sub(point, o)) / den;
    (t > T_MIN).then_some((t, n))
}

pub(crate) fn hit_box(o: Vec3, d: Vec3, center: Vec3, half: Vec3, yaw: f64) -> Option<(f64, Vec3)> {
    // Rotation about the vertical (y) axis; local = R^T (p - c).
    let (s, c) = yaw.sin_cos();
    let to_local = |v: Vec3| [c * v[0] - s * v[2], v[1], s * v[0] + c * v[2]];
    let to_world = |v: Vec3| [c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]];
    let lo = to_local(sub(o, center));
    let ld = to_local(d);
    let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut n0 = [0.0; 3];
    for k in 0..3 {
        if ld[k].abs() < 1e-15 {
            if lo[k].abs() > half[k] {
                return None;
            }
            continue;
        }
        let a = (-half[k] - lo[k]) / ld[k];
        let b = (half[k] - lo[k]) / ld[k];
        let (near, far, sign) = if a < b { (a, b, -1.0) } else { (b, a, 1.0) };
        if near > t0 {
            t0 = near;
            n0 = [0.0; 3];
            n0[k] = sign;
        }
        t1 = t1.min(far);
    }
    if t0 > t1 || t1 <= T_MIN {
        return None;
    }
    // A camera inside the box sees nothing of it.
    if t0 > T_MIN {
        Some((t0, to_world(n0)))
    } else {
        None
    }
}

fn hit_capsule(o: Vec3, d: Vec3, foot: Vec3, height: f64, r: f64) -> Option<(f64, Vec3)> {
    let a = add(foot, scale(UP, r));
    let b = add(foot, scale(UP, height - r));
    hit_segment_capsule(o, d, a, b, r)
}

/// The nearest front hit of a capsule around segment `a`–`b` (radius `r`) and its outward normal.
pub(crate) fn hit_segment_capsule(
    o: Vec3,
    d: Vec3,
    a: Vec3,
    b: Vec3,
    r: f64,
) -> Option<(f64, Vec3)> {
    let ba = sub(b, a);
    let oa = sub(o, a);
    let baba = dot(ba, ba);
    let bard = dot(ba, d);
    let baoa = dot(ba, oa);
    let rdoa = dot(d, oa);
    let oaoa = dot(oa, oa);
    let dd = dot(d, d);
    let qa = baba * dd - bard * bard;
    let qb = baba * rdoa - baoa * bard;
    let qc = baba * oaoa - baoa * baoa - r * r * baba;
    let mut best: Option<f64> = None;
    if qa.abs() > 1e-15 {
        let h = qb * qb - qa * qc;
        if h >= 0.0 {
            let t = (-qb - h.sqrt()) / qa;
            let y = baoa + t * bard;
            if t > T_MIN && y > 0.0 && y < baba {
                best = Some(t);
            }
        }
    }
    if best.is_none() {
        // The caps: spheres at both ends.
        for centre in [a, b] {
            let oc = sub(o, centre);
            let bq = dot(oc, d);
            let cq = dot(oc, oc) - r * r;
            let h = bq * bq - dd * cq;
            if h >= 0.0 {
                let t = (-bq - h.sqrt()) / dd;
                if t > T_MIN && best.is_none_or(|bt| t < bt) {
                    best = Some(t);
                }
            }
        }
    }
    let t = best?;
    let p = add(o, scale(d, t));
    let s = (dot(sub(p, a), ba) / baba).clamp(0.0, 1.0);
    let axis_pt = add(a, scale(ba, s));
    let n = sub(p, axis_pt);
    let l = norm(n);
    Some((t, if l > 0.0 { scale(n, 1.0 / l) } else { UP }))
}

impl Scene {
    /// An empty scene.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds an object (builder style).
    pub fn with(mut self, shape: Shape, material: Material) -> Self {
        self.objects.push((shape, material));
        self
    }

    /// A wall `wall_z` metres ahead, a floor 1.2 m below the camera, a person-sized capsule (1.75 m × 0.5 m) standing
    /// `person_z` metres ahead, slightly right of centre, and a box to the left. World = colour camera frame.
    pub fn person_in_front_of_wall(person_z: f64, wall_z: f64) -> Self {
        Scene::new()
            .with(
                Shape::Plane {
                    point: [0.0, 0.0, wall_z],
                    normal: [0.0, 0.0, -1.0],
                },
                Material::checker([150, 170, 205], 0.6, 0.3),
            )
            .with(
                Shape::Plane {
                    point: [0.0, 1.2, 0.0],
                    normal: [0.0, -1.0, 0.0],
                },
                Material::checker([140, 110, 70], 0.4, 0.5),
            )
            .with(
                Shape::Capsule {
                    foot: [0.1, 1.2, person_z],
                    height: 1.75,
                    radius: 0.25,
                },
                Material::flat([200, 40, 40], 0.8),
            )
            .with(
                Shape::Box {
                    center: [-0.9, 0.9, person_z + 0.7],
                    half_size: [0.3, 0.3, 0.25],
                    yaw: 0.5,
                },
                Material::flat([40, 160, 60], 0.5),
            )
    }

    /// Checks every object's geometry (finite values, positive sizes, non-zero normals).
    pub fn validate(&self) -> Result<()> {
        let bad = |index, field, reason: &str| {
            Err(RegisterError::InvalidScene {
                index,
                field,
                reason: reason.to_string(),
            })
        };
        for (i, (shape, mat)) in self.objects.iter().enumerate() {
            let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
            match *shape {
                Shape::Plane { point, normal } => {
                    if !finite(&point) || !finite(&normal) || norm(normal) < 1e-12 {
                        return bad(
                            i,
                            "plane",
                            "point and normal must be finite and the normal non-zero",
                        );
                    }
                }
                Shape::Box {
                    center,
                    half_size,
                    yaw,
                } => {
                    if !finite(&center)
                        || !yaw.is_finite()
                        || !half_size.iter().all(|&h| h.is_finite() && h > 0.0)
                    {
                        return bad(
                            i,
                            "box",
                            "centre and yaw must be finite, half sizes finite and > 0",
                        );
                    }
                }
                Shape::Capsule {
                    foot,
                    height,
                    radius,
                } => {
                    let sizes_ok = radius.is_finite()
                        && radius > 0.0
                        && height.is_finite()
                        && height >= 2.0 * radius;
                    if !finite(&foot) || !sizes_ok {
                        return bad(
                            i,
                            "capsule",
                            "radius must be > 0 and height at least twice the radius",
                        );
                    }
                }
            }
            if !(mat.albedo.is_finite() && (0.0..=1.0).contains(&mat.albedo)) {
                return bad(i, "albedo", "must be in 0..=1");
            }
            if let Texture::Checker { square_m } = mat.texture {
                if !(square_m.is_finite() && square_m > 0.0) {
                    return bad(i, "texture", "checker square must be finite and > 0");
                }
            }
        }
        Ok(())
    }

    /// The nearest hit along `o + t·d`, `t > 0`.
    fn cast(&self, o: Vec3, d: Vec3) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        for (i, (shape, _)) in self.objects.iter().enumerate() {
            let h = match *shape {
                Shape::Plane { point, normal } => {
                    hit_plane(o, d, point, scale(normal, 1.0 / norm(normal)))
                }
                Shape::Box {
                    center,
                    half_size,
                    yaw,
                } => hit_box(o, d, center, half_size, yaw),
                Shape::Capsule {
                    foot,
                    height,
                    radius,
                } => hit_capsule(o, d, foot, height, radius),
            };
            if let Some((t, n)) = h {
                if best.is_none_or(|b| t < b.t) {
                    best = Some(Hit {
                        t,
                        object: i,
                        normal: n,
                    });
                }
            }
        }
        best
    }
}

/// Renders what `camera`, placed at `world_from_camera`, sees: one ray per pixel centre through the lens
/// distortion (exact undistortion of the pixel), so the depth at pixel (u, v) is the scene's depth along that ray.
pub fn render(
    scene: &Scene,
    camera: &CameraModel,
    world_from_camera: &RigidTransform,
) -> Result<View> {
    scene.validate()?;
    let (w, h) = (camera.width(), camera.height());
    let n = w
        .checked_mul(h)
        .ok_or_else(|| crate::error::option("camera size", "overflows"))?;
    let mut depth = vec![0.0f32; n];
    let mut object = vec![0u16; n];
    let mut color = vec![0u8; 3 * n];
    let mut ir = vec![0u16; n];
    let origin = *world_from_camera.translation();
    let light = {
        let l: Vec3 = [-0.3, -1.0, -0.6];
        scale(l, 1.0 / norm(l))
    };
    use rayon::prelude::*;
    depth
        .par_chunks_mut(w)
        .zip(object.par_chunks_mut(w))
        .zip(color.par_chunks_mut(3 * w))
        .zip(ir.par_chunks_mut(w))
        .enumerate()
        .for_each(|(v, (((drow, orow), crow), irow))| {
            for u in 0..w {
                let (x, y) = camera.ray(u as f64, v as f64);
                let d = world_from_camera.rotate([x, y, 1.0]);
                let Some(hit) = scene.cast(origin, d) else {
                    continue;
                };
                // The ray's camera-frame direction has z = 1, so t is the depth along the optical axis.
                drow[u] = hit.t as f32;
                orow[u] = (hit.object + 1).min(u16::MAX as usize) as u16;
                let mut nrm = hit.normal;
                if dot(nrm, d) > 0.0 {
                    nrm = scale(nrm, -1.0);
                }
                let (_, mat) = &scene.objects[hit.object];
                let p = add(origin, scale(d, hit.t));
                let pattern = match mat.texture {
                    Texture::Flat => 1.0,
                    Texture::Checker { square_m } => {
                        let s: i64 = p.iter().map(|c| (c / square_m).floor() as i64).sum();
                        if s.rem_euclid(2) == 0 {
                            1.0
                        } else {
                            0.7
                        }
                    }
                };
                let shade = (0.45 + 0.55 * dot(nrm, light).max(0.0)) * pattern;
                for k in 0..3 {
                    crow[3 * u + k] = (mat.color[k] as f64 * shade).round().clamp(0.0, 255.0) as u8;
                }
                let dist = hit.t * norm(d);
                let cos = (-dot(nrm, d) / norm(d)).max(0.0);
                irow[u] = (mat.albedo * pattern * cos * 30000.0 / (dist * dist).max(1e-6))
                    .round()
                    .clamp(0.0, 65535.0) as u16;
            }
        });
    Ok(View {
        depth: Image::from_vec(w, h, depth)?,
        object,
        color: Image::from_vec(w, h, color)?,
        ir: Image::from_vec(w, h, ir)?,
    })
}

/// Renders both cameras of a rig whose colour camera sits at `world_from_color`, plus the ground-truth mask of
/// colour pixels the depth camera can see.
pub fn render_rig(
    scene: &Scene,
    calib: &RgbdCalibration,
    world_from_color: &RigidTransform,
) -> Result<RigFrame> {
    crate::registration::validate_calibration(calib)?;
    let world_from_depth = world_from_color.then(&calib.color_from_depth);
    let color_view = render(scene, &calib.color, world_from_color)?;
    let depth_view = render(scene, &calib.depth, &world_from_depth)?;
    let shift = calib.depth_shift_mm;
    let raw: Vec<u16> = depth_view
        .depth
        .as_slice()
        .iter()
        .map(|&z| {
            let mm = (z as f64 * 1000.0 - shift).round();
            if z > 0.0 && (1.0..=65535.0).contains(&mm) {
                mm as u16
            } else {
                0
            }
        })
        .collect();
    let (cw, ch) = (calib.color.width(), calib.color.height());
    let (dw, dh) = (calib.depth.width(), calib.depth.height());
    let depth_from_color = calib.color_from_depth.inverse();
    let depth_origin = *world_from_depth.translation();
    let mut seen = vec![0u8; cw * ch];
    use rayon::prelude::*;
    seen.par_chunks_mut(cw).enumerate().for_each(|(v, row)| {
        for (u, s) in row.iter_mut().enumerate() {
            let z = color_view.depth.as_slice()[v * cw + u] as f64;
            if z <= 0.0 {
                continue;
            }
            let (x, y) = calib.color.ray(u as f64, v as f64);
            let pd = depth_from_color.apply([x * z, y * z, z]);
            let Some([ud, vd]) = calib.depth.project(pd) else {
                continue;
            };
            if !(ud >= 0.0 && vd >= 0.0 && ud <= (dw - 1) as f64 && vd <= (dh - 1) as f64) {
                continue;
            }
            // Visible from the depth camera if nothing is hit before the point.
            let dir = world_from_depth.rotate([pd[0] / pd[2], pd[1] / pd[2], 1.0]);
            match scene.cast(depth_origin, dir) {
                Some(hit) if hit.t < pd[2] * (1.0 - 1e-6) - 1e-6 => {}
                _ => *s = 255,
            }
        }
    });
    Ok(RigFrame {
        depth: Image::from_vec(dw, dh, raw)?,
        ir: depth_view.ir.clone(),
        color: color_view.color.clone(),
        seen_by_depth: Image::from_vec(cw, ch, seen)?,
        color_view,
        depth_view,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use sunlit_camera::{Distortion, Intrinsics};

    fn cam(w: usize, h: usize, f: f64, dist: Distortion) -> CameraModel {
        CameraModel::new(
            Intrinsics::new(w, h, f, f, (w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0).unwrap(),
            dist,
        )
    }

    #[test]
    fn plane_depth_is_exact_through_distortion() {
        let scene = Scene::new().with(
            Shape::Plane {
                point: [0.0, 0.0, 3.0],
                normal: [0.0, 0.0, 1.0],
            },
            Material::flat([9, 9, 9], 0.5),
        );
        let c = cam(
            64,
            48,
            50.0,
            Distortion {
                k1: 0.1,
                k2: -0.2,
                p1: 0.001,
                p2: -0.001,
                k3: 0.05,
            },
        );
        let v = render(&scene, &c, &RigidTransform::identity()).unwrap();
        assert!(v.depth.as_slice().iter().all(|&z| (z - 3.0).abs() < 1e-6));
        assert!(v.object.iter().all(|&o| o == 1));
    }

    #[test]
    fn capsule_and_box_hits() {
        let scene = Scene::new()
            .with(
                Shape::Capsule {
                    foot: [0.0, 1.0, 2.0],
                    height: 2.0,
                    radius: 0.25,
                },
                Material::flat([1, 2, 3], 0.5),
            )
            .with(
                Shape::Box {
                    center: [0.0, 0.0, 5.0],
                    half_size: [0.5, 0.5, 0.5],
                    yaw: 0.0,
                },
                Material::flat([1, 2, 3], 0.5),
            );
        let o = [0.0, 0.0, 0.0];
        let h = scene.cast(o, [0.0, 0.0, 1.0]).unwrap();
        assert_eq!(h.object, 0);
        assert!((h.t - 1.75).abs() < 1e-12, "{}", h.t);
        // Beside the capsule the ray hits the box's front face at z = 4.5.
        let h = scene.cast([2.0, 0.0, 0.0], [-0.4, 0.0, 1.0]).unwrap();
        assert!((h.t - 4.5).abs() < 1e-12 && h.object == 1, "{h:?}");
        // The top cap: a ray at the capsule's axis top from above.
        let h = scene.cast([0.0, -3.0, 2.0], [0.0, 1.0, 0.0]).unwrap();
        assert!((h.t - 2.0).abs() < 1e-12, "{}", h.t);
    }

    #[test]
    fn bad_objects_are_errors() {
        let s = Scene::new().with(
            Shape::Capsule {
                foot: [0.0; 3],
                height: 0.1,
                radius: 0.25,
            },
            Material::flat([0; 3], 0.5),
        );
        assert!(matches!(
            s.validate(),
            Err(RegisterError::InvalidScene { index: 0, .. })
        ));
        let s = Scene::new().with(
            Shape::Plane {
                point: [0.0; 3],
                normal: [0.0; 3],
            },
            Material::flat([0; 3], 0.5),
        );
        assert!(s.validate().is_err());
    }
}
