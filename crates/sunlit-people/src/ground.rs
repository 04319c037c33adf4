//! People in 3D: the torso point in the camera frame, its place on the ground, and how sure we are of both.
//!
//! Camera frame: OpenCV's (x right, y down, z forward), metres. Ground coordinates `[x, z]`: metres on the ground
//! plane, origin straight below the camera, `x` along the camera's x axis projected onto the ground, `z` forward.
//!
//! Depth noise model (ToF): `σ_z(z) = a + b·z²` per pixel, defaults a = 4 mm, b = 2.5 mm/m² — about the spread of a
//! Kinect v2 in shade (≈ 1.5 mm at 1 m indoors in the literature) widened for sunlight, which adds shot noise;
//! measure your sensor and set it. The lateral position adds `σ_px` pixels of box-centre jitter (default 3 px).
//! First-order propagation: `p = z·(x_n, y_n, 1)` so `∂p/∂z = (x_n, y_n, 1)`, `∂p/∂u = (z/f_x, 0, 0)`,
//! `∂p/∂v = (0, z/f_y, 0)`; the ground covariance is the camera covariance seen through the ground axes.

use crate::error::{check_image, check_range, input, spec};
use crate::rng::SplitMix64;
use crate::{FilterOutcome, PeopleError};
use serde::{Deserialize, Serialize};
use sunlit_camera::{CameraModel, Vec3};
use sunlit_core::{DepthMm, Image};

/// Per-pixel ToF depth noise `σ_z = a + b·z²` and box-centre jitter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DepthNoise {
    a_m: f64,
    b_per_m: f64,
    pixel_sigma: f64,
}

impl Default for DepthNoise {
    fn default() -> Self {
        Self {
            a_m: 0.004,
            b_per_m: 0.0025,
            pixel_sigma: 3.0,
        }
    }
}

impl DepthNoise {
    /// `a_m` (metres), `b_per_m` (1/metre), `pixel_sigma` (pixels); all finite and ≥ 0.
    pub fn new(a_m: f64, b_per_m: f64, pixel_sigma: f64) -> Result<Self, PeopleError> {
        check_range("depth noise a", a_m, 0.0, 1.0)?;
        check_range("depth noise b", b_per_m, 0.0, 1.0)?;
        check_range("pixel sigma", pixel_sigma, 0.0, 100.0)?;
        Ok(Self {
            a_m,
            b_per_m,
            pixel_sigma,
        })
    }
    /// `σ_z` at depth `z` metres.
    pub fn sigma_z(&self, z: f64) -> f64 {
        self.a_m + self.b_per_m * z * z
    }
    /// σ of a torso point's image position, pixels.
    pub fn pixel_sigma(&self) -> f64 {
        self.pixel_sigma
    }
}

/// The ground as a plane in the camera frame: `n·p + h = 0`, with `n` the unit "up" normal and `h > 0` the
/// camera's height above it.
///
/// ```
/// use sunlit_people::GroundPlane;
/// let g = GroundPlane::from_height_tilt(1.2, 10f64.to_radians()).unwrap();
/// let p = g.from_ground([0.5, 3.0], 1.0); // 1 m above the ground, 3 m ahead, 0.5 m right
/// assert!((g.height_of(p) - 1.0).abs() < 1e-12);
/// let q = g.to_ground(p);
/// assert!((q[0] - 0.5).abs() < 1e-12 && (q[1] - 3.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GroundPlane {
    normal: Vec3,
    height_m: f64,
    axis_x: Vec3,
    axis_z: Vec3,
}

impl GroundPlane {
    /// A camera `height_m` above flat ground, pitched down by `tilt_rad` (0 = optical axis level, positive looks
    /// down; |tilt| < 85°), no roll.
    pub fn from_height_tilt(height_m: f64, tilt_rad: f64) -> Result<Self, PeopleError> {
        check_range("camera height", height_m, 0.01, 100.0)?;
        check_range(
            "camera tilt",
            tilt_rad,
            -85f64.to_radians(),
            85f64.to_radians(),
        )?;
        Self::from_normal_height([0.0, -tilt_rad.cos(), -tilt_rad.sin()], height_m)
    }

    /// From an up normal in the camera frame (any length) and the camera height above the plane.
    pub fn from_normal_height(normal: Vec3, height_m: f64) -> Result<Self, PeopleError> {
        check_range("camera height", height_m, 1e-3, 1e3)?;
        let len = norm(normal);
        if !len.is_finite() || len < 1e-9 {
            return Err(spec(
                "ground normal",
                format!("{normal:?} has no direction"),
            ));
        }
        let n = scale(normal, 1.0 / len);
        // Ground x: the camera's x axis flattened onto the plane; must not be (nearly) the normal itself.
        let ex = sub([1.0, 0.0, 0.0], scale(n, n[0]));
        let lx = norm(ex);
        if lx < 1e-3 {
            return Err(spec(
                "ground normal",
                "the camera's x axis is perpendicular to the ground (rolled 90°)",
            ));
        }
        let axis_x = scale(ex, 1.0 / lx);
        let axis_z = cross(n, axis_x);
        Ok(Self {
            normal: n,
            height_m,
            axis_x,
            axis_z,
        })
    }

    /// Up normal (unit, camera frame).
    pub fn normal(&self) -> Vec3 {
        self.normal
    }
    /// Camera height above the ground (metres).
    pub fn camera_height_m(&self) -> f64 {
        self.height_m
    }
    /// Downward pitch of the optical axis relative to the ground (radians).
    pub fn tilt_rad(&self) -> f64 {
        (-self.normal[2]).clamp(-1.0, 1.0).asin()
    }
    /// Height of camera-frame point `p` above the ground.
    pub fn height_of(&self, p: Vec3) -> f64 {
        dot(self.normal, p) + self.height_m
    }
    /// Ground coordinates `[x, z]` of the foot of `p` (its orthogonal projection onto the ground).
    pub fn to_ground(&self, p: Vec3) -> [f64; 2] {
        [dot(self.axis_x, p), dot(self.axis_z, p)]
    }
    /// The camera-frame point `height` above ground position `g`.
    pub fn from_ground(&self, g: [f64; 2], height: f64) -> Vec3 {
        let foot = scale(self.normal, -self.height_m);
        add(
            add(foot, scale(self.axis_x, g[0])),
            add(scale(self.axis_z, g[1]), scale(self.normal, height)),
        )
    }
    /// The weighted least-squares plane through `points` (camera frame; weights such as 1/σ²) with this plane's up
    /// side: a per-frame correction of a known plane from its inliers. `None` when the points do not span a plane
    /// or the camera would not be above it.
    pub fn refit(&self, points: &[(Vec3, f64)]) -> Option<GroundPlane> {
        let (n, d) = fit_plane(points)?;
        let (n, d) = if dot(n, self.normal) < 0.0 {
            (scale(n, -1.0), -d)
        } else {
            (n, d)
        };
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        GroundPlane::from_normal_height(n, d).ok()
    }
    /// A camera-frame covariance seen on the ground axes (2x2).
    pub fn project_cov(&self, c: &[[f64; 3]; 3]) -> [[f64; 2]; 2] {
        let e = [self.axis_x, self.axis_z];
        let mut out = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                let mut s = 0.0;
                for a in 0..3 {
                    for b in 0..3 {
                        s += e[i][a] * c[a][b] * e[j][b];
                    }
                }
                out[i][j] = s;
            }
        }
        out
    }
}

/// Options for [`estimate_ground`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GroundFitSpec {
    /// Use every `stride`-th pixel in both directions.
    pub stride: usize,
    /// RANSAC hypotheses.
    pub iterations: usize,
    /// Inlier distance at zero depth (metres); 3·σ_z(z) is added.
    pub inlier_m: f64,
    /// Largest angle between the plane's normal and the camera's up axis (−y) (degrees).
    pub max_tilt_deg: f64,
    /// Only points nearer than this are used (metres).
    pub max_range_m: f64,
    /// Smallest share of the used points that must lie on the plane.
    pub min_inlier_share: f64,
    /// RNG seed: the same seed and image give the same plane.
    pub seed: u64,
}

impl Default for GroundFitSpec {
    fn default() -> Self {
        Self {
            stride: 4,
            iterations: 200,
            inlier_m: 0.02,
            max_tilt_deg: 60.0,
            max_range_m: 8.0,
            min_inlier_share: 0.1,
            seed: 0x5EED,
        }
    }
}

/// A fitted ground plane and how well the depth supports it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GroundFit {
    /// The plane, in the ToF camera's frame.
    pub plane: GroundPlane,
    /// Points within the inlier distance of it.
    pub inliers: usize,
    /// Points used (sampled at `stride`, nearer than `max_range_m`).
    pub points: usize,
    /// RMS distance of the inliers to the plane (metres).
    pub rms_m: f64,
}

/// Fits the ground plane to a depth image by RANSAC (seeded, deterministic) and a least-squares refit on the
/// inliers. Only planes below the camera with a normal within `max_tilt_deg` of the camera's up axis qualify, so
/// walls and people are not taken for ground.
pub fn estimate_ground(
    depth: &Image<DepthMm>,
    camera: &CameraModel,
    noise: &DepthNoise,
    s: &GroundFitSpec,
) -> Result<GroundFit, PeopleError> {
    check_image(
        "depth for the ground fit",
        depth,
        camera.width(),
        camera.height(),
    )?;
    if s.stride == 0 || s.iterations == 0 {
        return Err(spec("ground fit", "stride and iterations must be > 0"));
    }
    check_range("ground fit inlier_m", s.inlier_m, 0.0, 1.0)?;
    check_range("ground fit max_tilt_deg", s.max_tilt_deg, 0.0, 89.0)?;
    check_range("ground fit max_range_m", s.max_range_m, 0.1, 100.0)?;
    check_range("ground fit min_inlier_share", s.min_inlier_share, 0.0, 1.0)?;
    let mut pts: Vec<Vec3> = Vec::new();
    for y in (0..depth.height()).step_by(s.stride) {
        let Some(row) = depth.row(y) else { continue };
        for x in (0..depth.width()).step_by(s.stride) {
            let d = row[x];
            let z = d as f64 / 1000.0;
            if d > 0 && z <= s.max_range_m {
                pts.push(camera.unproject(x as f64, y as f64, z));
            }
        }
    }
    if pts.len() < 3 {
        return Err(PeopleError::NoGroundPlane {
            reason: format!("only {} points with depth", pts.len()),
        });
    }
    let min_cos = s.max_tilt_deg.to_radians().cos();
    let tol: Vec<f64> = pts
        .iter()
        .map(|p| s.inlier_m + 2.0 * noise.sigma_z(p[2]))
        .collect();
    let mut rng = SplitMix64::new(s.seed);
    let mut best: Option<(usize, Vec3, f64)> = None;
    for _ in 0..s.iterations {
        let i = rng.below(pts.len());
        let j = rng.below(pts.len());
        let k = rng.below(pts.len());
        let Some((n, h)) = plane_through(pts[i], pts[j], pts[k]) else {
            continue;
        };
        if -n[1] < min_cos || h <= 0.0 {
            continue;
        }
        let count = pts
            .iter()
            .zip(&tol)
            .filter(|(p, t)| (dot(n, **p) + h).abs() <= **t)
            .count();
        if best.is_none_or(|(c, _, _)| count > c) {
            best = Some((count, n, h));
        }
    }
    let Some((_, n, h)) = best else {
        return Err(PeopleError::NoGroundPlane {
            reason: "no candidate plane below the camera faces up".into(),
        });
    };
    // Two refits: least squares on the inliers of the current plane.
    let (mut n, mut h) = (n, h);
    let mut inl: Vec<(Vec3, f64)> = Vec::new();
    for _ in 0..3 {
        inl = pts
            .iter()
            .zip(&tol)
            .filter(|(p, t)| (dot(n, **p) + h).abs() <= **t)
            .map(|(p, t)| (*p, 1.0 / (t * t)))
            .collect();
        if let Some((n2, h2)) = fit_plane(&inl) {
            let (n2, h2) = if n2[1] > 0.0 {
                (scale(n2, -1.0), -h2)
            } else {
                (n2, h2)
            };
            if h2 > 0.0 && -n2[1] >= min_cos {
                n = n2;
                h = h2;
            }
        }
    }
    if (inl.len() as f64) < s.min_inlier_share * pts.len() as f64 || inl.len() < 3 {
        return Err(PeopleError::NoGroundPlane {
            reason: format!(
                "best plane holds {} of {} points, below the required share {}",
                inl.len(),
                pts.len(),
                s.min_inlier_share
            ),
        });
    }
    let rms_m = (inl
        .iter()
        .map(|(p, _)| (dot(n, *p) + h).powi(2))
        .sum::<f64>()
        / inl.len() as f64)
        .sqrt();
    let plane = GroundPlane::from_normal_height(n, h)?;
    Ok(GroundFit {
        plane,
        inliers: inl.len(),
        points: pts.len(),
        rms_m,
    })
}

/// A person located in 3D.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Person3d {
    /// Torso point in the camera frame (metres).
    pub camera_m: Vec3,
    /// Its covariance (m²).
    pub camera_cov: [[f64; 3]; 3],
    /// Ground position `[x, z]` (metres) when a ground plane is known.
    pub ground_m: Option<[f64; 2]>,
    /// Ground covariance (m²).
    pub ground_cov: Option<[[f64; 2]; 2]>,
    /// Per-pixel depth σ at the torso depth (metres).
    pub sigma_z_m: f64,
}

/// Locates a detection the depth filter measured: back-projects its torso pixel at its torso depth with `camera`
/// (the camera of the grid the filter ran on) and, given a ground plane, drops it onto the ground. `None` when the
/// outcome has no torso depth.
///
/// ```
/// use sunlit_people::{locate, DepthNoise, FilterOutcome, GroundPlane};
/// use sunlit_camera::{CameraModel, Distortion, Intrinsics};
/// use sunlit_core::BBox;
/// let cam = CameraModel::new(Intrinsics::new(512, 424, 365.0, 365.0, 256.0, 212.0).unwrap(), Distortion::default());
/// let out = FilterOutcome { kept: true, reason: None, torso_depth_m: Some(4.0), height_m: Some(1.7), valid_share: 1.0,
///     torso_patch: BBox::new(250.0, 150.0, 10.0, 20.0), torso_pixel: [256.0, 212.0], person: BBox::new(240.0, 100.0, 40.0, 155.0) };
/// let ground = GroundPlane::from_height_tilt(1.0, 0.0).unwrap();
/// let p = locate(&out, &cam, Some(&ground), &DepthNoise::default()).unwrap();
/// assert_eq!(p.camera_m, [0.0, 0.0, 4.0]);
/// assert_eq!(p.ground_m, Some([0.0, 4.0]));
/// assert!((p.sigma_z_m - 0.044).abs() < 1e-12);
/// ```
pub fn locate(
    outcome: &FilterOutcome,
    camera: &CameraModel,
    ground: Option<&GroundPlane>,
    noise: &DepthNoise,
) -> Option<Person3d> {
    let z = outcome.torso_depth_m?;
    if !(z.is_finite() && z > 0.0) {
        return None;
    }
    let [u, v] = outcome.torso_pixel;
    let p = camera.unproject(u, v, z);
    let sz = noise.sigma_z(z);
    let su = noise.pixel_sigma();
    let k = &camera.intrinsics;
    let jz = [p[0] / z, p[1] / z, 1.0];
    let ju = [z / k.fx * su, 0.0, 0.0];
    let jv = [0.0, z / k.fy * su, 0.0];
    let mut cov = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            cov[i][j] = jz[i] * jz[j] * sz * sz + ju[i] * ju[j] + jv[i] * jv[j];
        }
    }
    Some(Person3d {
        camera_m: p,
        camera_cov: cov,
        ground_m: ground.map(|g| g.to_ground(p)),
        ground_cov: ground.map(|g| g.project_cov(&cov)),
        sigma_z_m: sz,
    })
}

/// Unit normal and offset of the plane through three points, `None` when they are (nearly) collinear.
fn plane_through(a: Vec3, b: Vec3, c: Vec3) -> Option<(Vec3, f64)> {
    let n = cross(sub(b, a), sub(c, a));
    let l = norm(n);
    if l.is_nan() || l <= 1e-9 {
        return None;
    }
    let n = scale(n, 1.0 / l);
    // Orient "up" (towards −y in the camera frame).
    let n = if n[1] > 0.0 { scale(n, -1.0) } else { n };
    Some((n, -dot(n, a)))
}

/// Weighted least-squares plane (smallest principal axis of the weighted scatter; weights 1/σ² so the noisy far
/// points count less), `None` for fewer than 3 points.
fn fit_plane(pts: &[(Vec3, f64)]) -> Option<(Vec3, f64)> {
    if pts.len() < 3 {
        return None;
    }
    let wsum: f64 = pts.iter().map(|(_, w)| w).sum();
    if wsum.is_nan() || wsum <= 0.0 {
        return None;
    }
    let mut c = [0.0; 3];
    for (p, w) in pts {
        c = add(c, scale(*p, *w));
    }
    let c = scale(c, 1.0 / wsum);
    let mut m = [[0.0; 3]; 3];
    for (p, w) in pts {
        let d = sub(*p, c);
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += w * d[i] * d[j];
            }
        }
    }
    let n = smallest_eigenvector(m)?;
    Some((n, -dot(n, c)))
}

/// Eigenvector of the smallest eigenvalue of a symmetric 3x3 matrix (cyclic Jacobi).
fn smallest_eigenvector(mut a: [[f64; 3]; 3]) -> Option<Vec3> {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..50 {
        let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
        if off < 1e-15 * (a[0][0].abs() + a[1][1].abs() + a[2][2].abs() + 1e-300) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // a <- Jᵀ a J with the rotation in the (p, q) plane.
            for row in a.iter_mut() {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (rp, rq) = (a[p], a[q]);
            for k in 0..3 {
                a[p][k] = c * rp[k] - s * rq[k];
                a[q][k] = s * rp[k] + c * rq[k];
            }
            for row in v.iter_mut() {
                let vp = row[p];
                let vq = row[q];
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let i = (0..3).min_by(|&i, &j| a[i][i].total_cmp(&a[j][j]))?;
    let e = [v[0][i], v[1][i], v[2][i]];
    let l = norm(e);
    if !l.is_finite() || l <= 0.0 {
        return None;
    }
    Some(scale(e, 1.0 / l))
}

pub(crate) fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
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

/// Rejects non-finite or non-positive-definite 2x2 covariances.
pub(crate) fn check_cov2(field: &'static str, c: &[[f64; 2]; 2]) -> Result<(), PeopleError> {
    let ok = c.iter().flatten().all(|v| v.is_finite())
        && c[0][0] > 0.0
        && c[1][1] > 0.0
        && c[0][0] * c[1][1] - c[0][1] * c[1][0] > 0.0;
    if ok {
        Ok(())
    } else {
        Err(input(
            field,
            format!("{c:?} is not a finite positive-definite covariance"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use sunlit_camera::{Distortion, Intrinsics};

    fn cam() -> CameraModel {
        CameraModel::new(
            Intrinsics::new(512, 424, 365.0, 365.0, 255.5, 211.5).unwrap(),
            Distortion::default(),
        )
    }

    /// Depth of a floor `h` below a camera tilted down by `tilt`, a wall at `wall` m; 0 where neither is seen.
    fn floor_scene(h: f64, tilt: f64, wall: f64) -> Image<DepthMm> {
        let g = GroundPlane::from_height_tilt(h, tilt).unwrap();
        let c = cam();
        Image::from_fn(512, 424, |x, y| {
            let (rx, ry) = c.ray(x as f64, y as f64);
            let r = [rx, ry, 1.0];
            let along = dot(g.normal(), r); // n·(t r) + h = 0 → t = −h / (n·r)
            let t_floor = if along < -1e-9 {
                -h / along
            } else {
                f64::INFINITY
            };
            let t = t_floor.min(wall);
            if t < 10.0 {
                (t * 1000.0).round() as u16
            } else {
                0
            }
        })
    }

    /// Deterministic standard normal draws (SplitMix64 + Box–Muller).
    fn normals(seed: u64) -> impl FnMut() -> f64 {
        let mut r = SplitMix64::new(seed);
        move || {
            let u1 = ((r.next_u64() >> 11) as f64 / (1u64 << 53) as f64).max(1e-300);
            let u2 = (r.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        }
    }

    #[test]
    fn ransac_with_tof_noise_and_people_in_view() {
        let (h, tilt) = (0.9, 8f64.to_radians());
        let clean = floor_scene(h, tilt, 7.0);
        let noise = DepthNoise::default();
        let mut n = normals(3);
        // Three people standing 2.5–4.5 m away cover part of the floor and the wall.
        let people = [(100usize, 2.5), (260, 3.5), (400, 4.5)];
        let depth = Image::<DepthMm>::from_fn(512, 424, |x, y| {
            let d = clean.get(x, y).unwrap_or(0);
            let mut z = d as f64 / 1000.0;
            for (px, pz) in people {
                let half = (0.25 * 365.0 / pz) as usize;
                if x + half >= px && x <= px + half && y > 60 {
                    z = z.min(pz);
                }
            }
            if d == 0 {
                return 0;
            }
            ((z + noise.sigma_z(z) * n()) * 1000.0).round().max(1.0) as u16
        });
        let fit = estimate_ground(&depth, &cam(), &noise, &GroundFitSpec::default()).unwrap();
        assert!((fit.plane.camera_height_m() - h).abs() < 0.02, "{fit:?}");
        assert!(
            (fit.plane.tilt_rad() - tilt).abs().to_degrees() < 0.5,
            "{fit:?}"
        );
    }

    #[test]
    fn covariance_matches_the_scatter_it_predicts() {
        // Draw depth and pixel noise per the model, locate, and compare the spread with the propagated covariance.
        let noise = DepthNoise::new(0.01, 0.004, 4.0).unwrap();
        let g = GroundPlane::from_height_tilt(1.2, 10f64.to_radians()).unwrap();
        let (u0, v0, z0) = (380.0, 160.0, 5.0);
        let mk = |u: f64, v: f64, z: f64| FilterOutcome {
            kept: true,
            reason: None,
            torso_depth_m: Some(z),
            height_m: None,
            valid_share: 1.0,
            torso_patch: sunlit_core::BBox::new(u, v, 1.0, 1.0),
            torso_pixel: [u, v],
            person: sunlit_core::BBox::new(u, v, 1.0, 1.0),
        };
        let predicted = locate(&mk(u0, v0, z0), &cam(), Some(&g), &noise).unwrap();
        let pc = predicted.ground_cov.unwrap();
        let sz = noise.sigma_z(z0);
        let mut n = normals(11);
        let samples: Vec<[f64; 2]> = (0..20_000)
            .map(|_| {
                let (u, v, z) = (u0 + 4.0 * n(), v0 + 4.0 * n(), z0 + sz * n());
                locate(&mk(u, v, z), &cam(), Some(&g), &noise)
                    .unwrap()
                    .ground_m
                    .unwrap()
            })
            .collect();
        let m = [0, 1].map(|k| samples.iter().map(|s| s[k]).sum::<f64>() / samples.len() as f64);
        let c = |a: usize, b: usize| {
            samples
                .iter()
                .map(|s| (s[a] - m[a]) * (s[b] - m[b]))
                .sum::<f64>()
                / (samples.len() - 1) as f64
        };
        for (a, b) in [(0, 0), (1, 1)] {
            assert!(
                (c(a, b) / pc[a][b] - 1.0).abs() < 0.05,
                "var[{a}] sample {} vs predicted {}",
                c(a, b),
                pc[a][b]
            );
        }
        assert!(
            (c(0, 1) - pc[0][1]).abs() < 0.05 * (pc[0][0] * pc[1][1]).sqrt(),
            "{} vs {}",
            c(0, 1),
            pc[0][1]
        );
    }

    #[test]
    fn ransac_recovers_height_and_tilt() {
        let depth = floor_scene(1.1, 12f64.to_radians(), 6.0);
        let fit = estimate_ground(
            &depth,
            &cam(),
            &DepthNoise::default(),
            &GroundFitSpec::default(),
        )
        .unwrap();
        assert!((fit.plane.camera_height_m() - 1.1).abs() < 0.01, "{fit:?}");
        assert!(
            (fit.plane.tilt_rad().to_degrees() - 12.0).abs() < 0.3,
            "{fit:?}"
        );
        assert!(fit.inliers * 4 > fit.points, "{fit:?}");
        let again = estimate_ground(
            &depth,
            &cam(),
            &DepthNoise::default(),
            &GroundFitSpec::default(),
        )
        .unwrap();
        assert_eq!(fit, again);
        // A wall only: no ground.
        let wall = Image::<DepthMm>::filled(512, 424, 3000);
        assert!(matches!(
            estimate_ground(
                &wall,
                &cam(),
                &DepthNoise::default(),
                &GroundFitSpec::default()
            ),
            Err(PeopleError::NoGroundPlane { .. })
        ));
        assert!(estimate_ground(
            &Image::new(3, 3),
            &cam(),
            &DepthNoise::default(),
            &GroundFitSpec::default()
        )
        .is_err());
    }

    #[test]
    fn uncertainty_grows_with_depth() {
        let g = GroundPlane::from_height_tilt(1.0, 0.0).unwrap();
        let mk = |z: f64| FilterOutcome {
            kept: true,
            reason: None,
            torso_depth_m: Some(z),
            height_m: Some(1.7),
            valid_share: 1.0,
            torso_patch: sunlit_core::BBox::new(0.0, 0.0, 1.0, 1.0),
            torso_pixel: [300.0, 200.0],
            person: sunlit_core::BBox::new(0.0, 0.0, 1.0, 1.0),
        };
        let n = DepthNoise::default();
        let a = locate(&mk(2.0), &cam(), Some(&g), &n).unwrap();
        let b = locate(&mk(6.0), &cam(), Some(&g), &n).unwrap();
        let (ca, cb) = (a.ground_cov.unwrap(), b.ground_cov.unwrap());
        assert!(cb[1][1] > 10.0 * ca[1][1] && cb[0][0] > ca[0][0]);
        // Forward variance at 6 m is dominated by σ_z(6) = 0.094 m.
        assert!((cb[1][1].sqrt() - 0.094).abs() < 0.005, "{cb:?}");
        assert!(locate(
            &FilterOutcome {
                torso_depth_m: None,
                ..mk(1.0)
            },
            &cam(),
            None,
            &n
        )
        .is_none());
    }

    proptest! {
        #[test]
        fn ground_round_trip(h in 0.2..3.0f64, tilt in -0.6..1.2f64, gx in -5.0..5.0f64, gz in 0.5..10.0f64, up in 0.0..2.0f64) {
            let g = GroundPlane::from_height_tilt(h, tilt).unwrap();
            let p = g.from_ground([gx, gz], up);
            prop_assert!((g.height_of(p) - up).abs() < 1e-9);
            let q = g.to_ground(p);
            prop_assert!((q[0] - gx).abs() < 1e-9 && (q[1] - gz).abs() < 1e-9);
            prop_assert!((g.tilt_rad() - tilt).abs() < 1e-9);
            // The camera itself is h above the ground, at the ground origin.
            prop_assert!((g.height_of([0.0; 3]) - h).abs() < 1e-12);
            let o = g.to_ground([0.0; 3]);
            prop_assert!(o[0].abs() < 1e-12 && o[1].abs() < 1e-12);
        }

        #[test]
        fn refit_recovers_a_plane_and_keeps_its_side(nx in -0.3..0.3f64, nz in -0.6..0.6f64, h in 0.5..2.5f64, tilt in -0.2..0.4f64) {
            let truth = GroundPlane::from_normal_height([nx, -1.0, nz], h).unwrap();
            let guess = GroundPlane::from_height_tilt(h * 0.9, tilt).unwrap();
            let pts: Vec<(Vec3, f64)> = (0..40).map(|i| (truth.from_ground([(i % 5) as f64 - 2.0, (i / 5) as f64 + 1.0], 0.0), 1.0)).collect();
            let g = guess.refit(&pts).unwrap();
            for (a, b) in g.normal().iter().zip(truth.normal().iter()) { prop_assert!((a - b).abs() < 1e-9); }
            prop_assert!((g.camera_height_m() - h).abs() < 1e-9);
            prop_assert!(guess.refit(&pts[..2]).is_none());
        }

        #[test]
        fn plane_fit_recovers_random_planes(nx in -0.3..0.3f64, nz in -0.6..0.6f64, h in 0.5..2.5f64) {
            let g = GroundPlane::from_normal_height([nx, -1.0, nz], h).unwrap();
            let pts: Vec<(Vec3, f64)> = (0..50).map(|i| (g.from_ground([(i % 7) as f64 - 3.0, (i / 7) as f64 + 1.0], 0.0), 1.0 + (i % 3) as f64)).collect();
            let (n, d) = fit_plane(&pts).unwrap();
            let s = if n[1] > 0.0 { -1.0 } else { 1.0 };
            for (a, b) in scale(n, s).iter().zip(g.normal().iter()) { prop_assert!((a - b).abs() < 1e-9); }
            prop_assert!((d * s - h).abs() < 1e-9);
        }
    }
}
