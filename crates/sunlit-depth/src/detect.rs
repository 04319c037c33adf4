//! The detector: frame checks → sampled points → ground (checked, refitted or estimated) → points above it on a
//! ground grid → connected clusters → walls removed → head-based split → gates on what is visible.
//!
//! Why a ground grid and not the image: heights, widths and the head/shoulder split are physical and must not
//! depend on how the camera is pitched or rolled; the grid is in the ground's own coordinates, so a tilted camera
//! changes nothing but the plane. Clusters are split PCL-style at heads (local tops of the height map), but
//! points go to the *nearest* taller head, not the first, so two people shoulder to shoulder split midway; long,
//! flat, upright surfaces (walls, and the posters on them) are removed first so a person against a wall taller
//! than them still has a head that is a local top.

use sunlit_camera::{CameraModel, Distortion, Intrinsics};
use sunlit_core::{BBox, DepthMm, Image};
use sunlit_people::{estimate_ground, GroundPlane};

use crate::candidate::{
    norm, scale, sub, DepthCandidate, DepthDetections, DepthStatus, FrameStats, GroundUse,
    ShapeMeasures, ShapeScores,
};
use crate::{DepthDetectorSpec, DepthError};

const NONE: u32 = u32::MAX;
/// Kinect-style drivers mark saturated pixels with the largest code (others use 0, which reads as "no depth").
const SATURATED_MM: u16 = u16::MAX;

/// A sampled point above the ground.
#[derive(Debug, Clone, Copy)]
struct Pt {
    p: [f32; 3],
    g: [f32; 2],
    h: f32,
    i: u16,
    j: u16,
    /// Sample spacing kept around this point (1 = every sample; more close to the camera).
    m: u8,
}

/// Near the camera a body covers many more samples than its shape needs: keep every `m`-th sample (in both
/// directions) so the density on the ground stays about what it is at 2.4 m.
fn decimation(z: f32) -> u8 {
    (2.4 / z.max(0.1)).floor().clamp(1.0, 4.0) as u8
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Label {
    Invalid,
    Near,
    Ground,
    Object,
    High,
}

/// Finds people in ToF depth.
///
/// ```
/// use sunlit_camera::{CameraModel, Distortion, Intrinsics};
/// use sunlit_core::{DepthMm, Image};
/// use sunlit_depth::{DepthDetector, DepthDetectorSpec, DepthStatus};
/// use sunlit_people::GroundPlane;
/// let cam = CameraModel::new(Intrinsics::new(512, 424, 365.0, 365.0, 255.5, 211.5).unwrap(), Distortion::default());
/// let ground = GroundPlane::from_height_tilt(1.0, 0.0).unwrap();
/// // A flat floor 1 m below a level camera, and a 0.45 x 1.7 m upright box 3 m ahead: too flat and square-topped
/// // for a person.
/// let depth = Image::<DepthMm>::from_fn(512, 424, |x, y| {
///     let (u, v) = ((x as f64 - 255.5) / 365.0, (y as f64 - 211.5) / 365.0);
///     if u.abs() < 0.075 && v > -0.233 && v < 0.333 { return 3000; }
///     if v > 0.0 { (1000.0 / v).min(9000.0) as u16 } else { 0 }
/// });
/// let det = DepthDetector::new(DepthDetectorSpec::default(), &cam).unwrap();
/// let out = det.detect(&depth, Some(&ground)).unwrap();
/// assert_eq!(out.status, DepthStatus::Ok);
/// assert!(out.candidates.iter().all(|c| c.confidence < 0.3));
/// // Feed the plane it used back in on the next frame; all zeros is a status, not an error.
/// let empty = det.detect(&Image::new(512, 424), out.ground.as_ref()).unwrap();
/// assert_eq!(empty.status, DepthStatus::NoDepth);
/// assert!(det.detect(&Image::new(640, 480), None).is_err()); // wrong size for this camera
/// ```
#[derive(Debug, Clone)]
pub struct DepthDetector {
    spec: DepthDetectorSpec,
    camera: CameraModel,
    /// The camera turned by 180° about its axis (to tell an upside-down camera from one that sees no ground).
    flipped: CameraModel,
    gw: usize,
    gh: usize,
    /// Undistorted normalised ray of each sample.
    rays: Vec<[f32; 2]>,
}

impl DepthDetector {
    /// A detector for depth images of `camera` (the ToF camera: its intrinsics and lens).
    pub fn new(spec: DepthDetectorSpec, camera: &CameraModel) -> Result<Self, DepthError> {
        let s = spec.options().stride;
        let (w, h) = (camera.width(), camera.height());
        if w < 16 * s || h < 16 * s {
            return Err(DepthError::Camera {
                reason: format!(
                    "{w}x{h} is too small for stride {s} (at least {0}x{0})",
                    16 * s
                ),
            });
        }
        let (gw, gh) = (w.div_ceil(s), h.div_ceil(s));
        let mut rays = Vec::with_capacity(gw * gh);
        for j in 0..gh {
            for i in 0..gw {
                let (x, y) = camera.ray((i * s) as f64, (j * s) as f64);
                rays.push([x as f32, y as f32]);
            }
        }
        let k = camera.intrinsics;
        let d = camera.distortion;
        let flipped = CameraModel::new(
            Intrinsics::new(
                w,
                h,
                k.fx,
                k.fy,
                (w - 1) as f64 - k.cx,
                (h - 1) as f64 - k.cy,
            )
            .map_err(|e| DepthError::Camera {
                reason: e.to_string(),
            })?,
            Distortion {
                p1: -d.p1,
                p2: -d.p2,
                ..d
            },
        );
        Ok(Self {
            spec,
            camera: *camera,
            flipped,
            gw,
            gh,
            rays,
        })
    }

    /// The options the detector runs with.
    pub fn spec(&self) -> &DepthDetectorSpec {
        &self.spec
    }
    /// The ToF camera the detector was built for.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// People in one depth frame (millimetres, depth shift applied, on this detector's camera grid).
    ///
    /// `ground`: the plane in the ToF camera's frame when known (the mounting, or the plane this returned for
    /// the previous frame); it is checked against the depth and refitted, and replaced by an estimate when the
    /// depth contradicts it. `None` estimates it (seeded RANSAC, a few ms). Only a wrong image size is an error;
    /// everything the depth does not allow is in [`DepthDetections::status`].
    pub fn detect(
        &self,
        depth: &Image<DepthMm>,
        ground: Option<&GroundPlane>,
    ) -> Result<DepthDetections, DepthError> {
        let (w, h) = (self.camera.width(), self.camera.height());
        if depth.size() != (w, h) {
            return Err(DepthError::ImageSize {
                expected_width: w,
                expected_height: h,
                actual_width: depth.width(),
                actual_height: depth.height(),
            });
        }
        let o = self.spec.options();
        let stats = frame_stats(depth, o.min_range_m);
        let stop = |status| DepthDetections {
            candidates: Vec::new(),
            status,
            ground: ground.copied(),
            ground_use: None,
            stats,
        };
        if stats.saturated_share > 0.5 {
            return Ok(stop(DepthStatus::Saturated));
        }
        if stats.valid_share < 0.02 {
            return Ok(stop(DepthStatus::NoDepth));
        }
        if stats.near_share > 0.5 {
            return Ok(stop(DepthStatus::Blocked));
        }
        let zs = self.sample(depth);
        let (plane, ground_use, status) = match self.ground(depth, &zs, ground) {
            Ok(g) => g,
            Err(status) => return Ok(stop(status)),
        };
        let (pts, labels) = self.points(&zs, &plane);
        let candidates = self.find(&pts, &labels, &zs, &plane);
        Ok(DepthDetections {
            candidates,
            status,
            ground: Some(plane),
            ground_use: Some(ground_use),
            stats,
        })
    }

    fn sigma(&self, z: f64) -> f64 {
        self.spec.options().noise.sigma_z(z)
    }
    fn band(&self, z: f64) -> f64 {
        (self.spec.options().ground_band_m + 2.0 * self.sigma(z)).min(0.35)
    }

    /// Depth (metres) of each sample; 0 = none (invalid, beyond range, a flying pixel), negative = nearer than the
    /// minimum range.
    fn sample(&self, depth: &Image<DepthMm>) -> Vec<f32> {
        let o = self.spec.options();
        let s = o.stride;
        let (w, h) = depth.size();
        let d = depth.as_slice();
        let (lo, hi) = (
            (o.min_range_m * 1000.0) as u32,
            (o.max_range_m * 1000.0) as u32,
        );
        let mut zs = vec![0f32; self.gw * self.gh];
        for j in 0..self.gh {
            let y = j * s;
            for i in 0..self.gw {
                let x = i * s;
                let v = d[y * w + x] as u32;
                if v == 0 || v >= SATURATED_MM as u32 || v > hi {
                    continue;
                }
                if v < lo {
                    zs[j * self.gw + i] = -1.0;
                    continue;
                }
                // A flying pixel (mixed return at a depth edge) or a lone spike differs from both neighbours
                // on a line; a missing neighbour counts as differing.
                // Generous with range: ToF noise grows with z² (and more on dark surfaces).
                let tol = 50 + 15 * v * v / 1_000_000;
                let off = |a: u32| a == 0 || a.abs_diff(v) > tol;
                let at = |xx: usize, yy: usize| d[yy * w + xx] as u32;
                let horiz = x > 0 && x + 1 < w && off(at(x - 1, y)) && off(at(x + 1, y));
                let vert = y > 0 && y + 1 < h && off(at(x, y - 1)) && off(at(x, y + 1));
                if horiz || vert {
                    continue;
                }
                zs[j * self.gw + i] = v as f32 / 1000.0;
            }
        }
        zs
    }

    fn point(&self, k: usize, z: f32) -> [f64; 3] {
        let r = self.rays[k];
        [(r[0] * z) as f64, (r[1] * z) as f64, z as f64]
    }

    /// The plane to use, where it came from, and the status; or why nothing can run.
    fn ground(
        &self,
        depth: &Image<DepthMm>,
        zs: &[f32],
        given: Option<&GroundPlane>,
    ) -> Result<(GroundPlane, GroundUse, DepthStatus), DepthStatus> {
        let o = self.spec.options();
        let Some(g) = given else {
            return self
                .estimate(depth)
                .map(|p| (p, GroundUse::Estimated, DepthStatus::Ok));
        };
        let inliers = |plane: &GroundPlane| {
            let mut inl = Vec::new();
            let (mut below, mut n) = (0usize, 0usize);
            for (k, &z) in zs.iter().enumerate() {
                if z <= 0.0 || z > 6.0 {
                    continue;
                }
                let p = self.point(k, z);
                let hgt = plane.height_of(p);
                let b = self.band(z as f64);
                n += 1;
                if hgt.abs() <= b {
                    let sg = self.sigma(z as f64).max(1e-3);
                    inl.push((p, 1.0 / (sg * sg)));
                } else if hgt < -(b + 0.15) {
                    below += 1;
                }
            }
            (inl, below, n)
        };
        let (inl, below, n) = inliers(g);
        if below as f64 > 0.05 * n as f64 {
            return match self.estimate(depth) {
                Ok(p) => Ok((p, GroundUse::Estimated, DepthStatus::GroundReplaced)),
                Err(_) => Err(DepthStatus::NoGround),
            };
        }
        let min_inliers = (1200 / (o.stride * o.stride)).max(30);
        if inl.len() < min_inliers {
            return Ok((*g, GroundUse::Given, DepthStatus::GroundNotSeen));
        }
        if !o.refine_ground {
            return Ok((*g, GroundUse::Given, DepthStatus::Ok));
        }
        // A refit may correct a plane, not swap it for another surface: points in the band that do not make a
        // floor near the given plane (a strip of a wall it cuts) mean the ground is not what is in view.
        let close = |r: &GroundPlane| {
            (r.camera_height_m() - g.camera_height_m()).abs() < 0.15
                && dot(r.normal(), g.normal()) > 6f64.to_radians().cos()
        };
        let mut cur = match g.refit(&inl) {
            Some(r) if close(&r) => r,
            _ => return Ok((*g, GroundUse::Given, DepthStatus::GroundNotSeen)),
        };
        let pts = inliers(&cur).0;
        if pts.len() >= min_inliers {
            if let Some(r) = cur.refit(&pts).filter(close) {
                cur = r;
            }
        }
        Ok((cur, GroundUse::Refined, DepthStatus::Ok))
    }

    fn estimate(&self, depth: &Image<DepthMm>) -> Result<GroundPlane, DepthStatus> {
        let o = self.spec.options();
        match estimate_ground(depth, &self.camera, &o.noise, &o.ground_fit) {
            Ok(fit) => Ok(fit.plane),
            Err(_) => {
                // The same search on the image turned by 180°: a ground there means the camera is upside down.
                let (w, h) = depth.size();
                let turned = Image::<DepthMm>::from_fn(w, h, |x, y| {
                    depth.get(w - 1 - x, h - 1 - y).unwrap_or(0)
                });
                if estimate_ground(&turned, &self.flipped, &o.noise, &o.ground_fit).is_ok() {
                    Err(DepthStatus::UpsideDown)
                } else {
                    Err(DepthStatus::NoGround)
                }
            }
        }
    }

    /// Points above the ground (objects) and every sample's label.
    fn points(&self, zs: &[f32], plane: &GroundPlane) -> (Vec<Pt>, Vec<Label>) {
        let max_h = self.spec.options().max_height_m + 0.3;
        let mut labels = vec![Label::Invalid; zs.len()];
        let mut pts = Vec::new();
        for (k, &z) in zs.iter().enumerate() {
            if z < 0.0 {
                labels[k] = Label::Near;
                continue;
            }
            if z == 0.0 {
                continue;
            }
            let p = self.point(k, z);
            let hgt = plane.height_of(p);
            labels[k] = if hgt < self.band(z as f64) {
                Label::Ground
            } else if hgt > max_h {
                Label::High
            } else {
                let (i, j) = (k % self.gw, k / self.gw);
                let m = decimation(z);
                if i % m as usize == 0 && j % m as usize == 0 {
                    let g = plane.to_ground(p);
                    pts.push(Pt {
                        p: [p[0] as f32, p[1] as f32, p[2] as f32],
                        g: [g[0] as f32, g[1] as f32],
                        h: hgt as f32,
                        i: i as u16,
                        j: j as u16,
                        m,
                    });
                }
                Label::Object
            };
        }
        (pts, labels)
    }

    fn find(
        &self,
        pts: &[Pt],
        labels: &[Label],
        zs: &[f32],
        plane: &GroundPlane,
    ) -> Vec<DepthCandidate> {
        let o = self.spec.options();
        if pts.is_empty() {
            return Vec::new();
        }
        let mut grid = Grid::new(pts, o.cell_m, o.max_range_m);
        let cells: Vec<u32> = pts.iter().map(|p| grid.cell(p.g)).collect();
        let mut next = vec![NONE; pts.len()];
        let all: Vec<u32> = (0..pts.len() as u32)
            .filter(|&k| cells[k as usize] != NONE)
            .collect();
        let mut out: Vec<DepthCandidate> = Vec::new();
        let ctx = Ctx {
            det: self,
            stamp: std::cell::RefCell::new((vec![0; pts.len()], 0)),
            pts,
            labels,
            zs,
            plane,
        };
        for (ci, mut members) in grid
            .components(&cells, &all, &mut next)
            .into_iter()
            .enumerate()
        {
            if members.len() < 8 {
                continue;
            }
            let parts = if ctx.remove_walls(&mut members, ci as u64) {
                grid.components(&cells, &members, &mut next)
            } else {
                vec![members]
            };
            for part in parts {
                if part.len() < 8 {
                    continue;
                }
                let mut groups = ctx.split_at_heads(&mut grid, &cells, &part);
                let mut evals: Vec<Option<DepthCandidate>> = groups
                    .iter()
                    .map(|(h, g)| ctx.evaluate(h, g, &part))
                    .collect();
                ctx.merge_fragments(&mut groups, &mut evals, &part);
                out.extend(
                    evals
                        .into_iter()
                        .flatten()
                        .filter(|c| c.confidence >= o.min_confidence),
                );
            }
        }
        out.sort_by(|a, b| b.confidence.total_cmp(&a.confidence));
        // One person, one candidate: a weaker one within the head separation of a stronger one goes.
        // A head cut by the image gives a poor centre, so around those the radius is the body's.
        let mut kept: Vec<DepthCandidate> = Vec::with_capacity(out.len());
        for c in out {
            let close = kept.iter().any(|k| {
                let d = [k.ground_m[0] - c.ground_m[0], k.ground_m[1] - c.ground_m[1]];
                let r = if k.head_out || c.head_out {
                    o.body_radius_m
                } else {
                    o.head_separation_m
                };
                (d[0] * d[0] + d[1] * d[1]).sqrt() < r
            });
            if !close {
                kept.push(c);
            }
        }
        kept
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn frame_stats(depth: &Image<DepthMm>, min_range_m: f64) -> FrameStats {
    let near = (min_range_m * 1000.0) as u16;
    let (mut n, mut valid, mut sat, mut close) = (0usize, 0usize, 0usize, 0usize);
    for row in depth.rows().step_by(4) {
        for &d in row.iter().step_by(4) {
            n += 1;
            if d == SATURATED_MM {
                sat += 1;
            } else if d > 0 {
                valid += 1;
                if d < near {
                    close += 1;
                }
            }
        }
    }
    let n = n.max(1) as f64;
    FrameStats {
        valid_share: valid as f64 / n,
        saturated_share: sat as f64 / n,
        near_share: close as f64 / n,
    }
}

/// The ground grid: cell lists and marks, reset after each use so one allocation serves the frame.
struct Grid {
    x0: f64,
    z0: f64,
    c: f64,
    nx: usize,
    nz: usize,
    head: Vec<u32>,
    mark: Vec<u32>,
    top: Vec<f32>,
}

impl Grid {
    fn new(pts: &[Pt], c: f64, max_range: f64) -> Self {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in pts {
            for k in 0..2 {
                lo[k] = lo[k].min(p.g[k] as f64);
                hi[k] = hi[k].max(p.g[k] as f64);
            }
        }
        let r = max_range + 1.0;
        let (x0, z0) = (lo[0].max(-r), lo[1].max(-r));
        let nx = (((hi[0].min(r) - x0) / c).floor().max(0.0) as usize) + 1;
        let nz = (((hi[1].min(r) - z0) / c).floor().max(0.0) as usize) + 1;
        Self {
            x0,
            z0,
            c,
            nx,
            nz,
            head: vec![NONE; nx * nz],
            mark: vec![NONE; nx * nz],
            top: vec![f32::NEG_INFINITY; nx * nz],
        }
    }
    fn cell(&self, g: [f32; 2]) -> u32 {
        let ix = ((g[0] as f64 - self.x0) / self.c).floor();
        let iz = ((g[1] as f64 - self.z0) / self.c).floor();
        if ix < 0.0 || iz < 0.0 || ix >= self.nx as f64 || iz >= self.nz as f64 {
            return NONE;
        }
        (iz as usize * self.nx + ix as usize) as u32
    }
    fn center(&self, c: u32) -> [f64; 2] {
        let c = c as usize;
        [
            self.x0 + ((c % self.nx) as f64 + 0.5) * self.c,
            self.z0 + ((c / self.nx) as f64 + 0.5) * self.c,
        ]
    }

    /// 8-connected clusters of the cells `subset`'s points fall in; each cluster lists its points.
    fn components(&mut self, cells: &[u32], subset: &[u32], next: &mut [u32]) -> Vec<Vec<u32>> {
        for &k in subset {
            let c = cells[k as usize] as usize;
            next[k as usize] = self.head[c];
            self.head[c] = k;
        }
        let mut out = Vec::new();
        let mut stack = Vec::new();
        for &k in subset {
            let c0 = cells[k as usize] as usize;
            if self.mark[c0] != NONE {
                continue;
            }
            self.mark[c0] = out.len() as u32;
            stack.push(c0);
            let mut members = Vec::new();
            while let Some(c) = stack.pop() {
                let mut q = self.head[c];
                while q != NONE {
                    members.push(q);
                    q = next[q as usize];
                }
                let (cx, cz) = ((c % self.nx) as i64, (c / self.nx) as i64);
                for dz in -1..=1i64 {
                    for dx in -1..=1i64 {
                        let (x, z) = (cx + dx, cz + dz);
                        if x < 0 || z < 0 || x >= self.nx as i64 || z >= self.nz as i64 {
                            continue;
                        }
                        let c2 = z as usize * self.nx + x as usize;
                        if self.head[c2] != NONE && self.mark[c2] == NONE {
                            self.mark[c2] = out.len() as u32;
                            stack.push(c2);
                        }
                    }
                }
            }
            out.push(members);
        }
        for &k in subset {
            let c = cells[k as usize] as usize;
            self.head[c] = NONE;
            self.mark[c] = NONE;
        }
        out
    }
}

/// A head: its ground position and the top of the height map there.
#[derive(Debug, Clone, Copy)]
struct Head {
    g: [f64; 2],
    top: f64,
}

struct Ctx<'a> {
    det: &'a DepthDetector,
    /// Per point, the id of the last group marked (membership tests without sorting).
    stamp: std::cell::RefCell<(Vec<u32>, u32)>,
    pts: &'a [Pt],
    labels: &'a [Label],
    zs: &'a [f32],
    plane: &'a GroundPlane,
}

fn logistic(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// A tiny deterministic generator for the line search (the same frame always gives the same result).
struct Lcg(u64);
impl Lcg {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 33) as usize) % n.max(1)
    }
}

/// The `q`-quantile of `v` (reordered in place), 0 for an empty slice.
fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let k = ((v.len() - 1) as f64 * q).round() as usize;
    *v.select_nth_unstable_by(k, f64::total_cmp).1
}

impl Ctx<'_> {
    /// The depth noise measured on the points themselves: robust spread of second differences of neighbouring
    /// samples (zero on any plane, tiny on a body's curve at this spacing), `None` with too few neighbours.
    fn local_noise(&self, members: &[u32]) -> Option<f64> {
        let gw = self.det.gw;
        let mut d2: Vec<f64> = Vec::with_capacity(members.len());
        for &k in members {
            let p = self.pts[k as usize];
            let (i, j) = (p.i as usize, p.j as usize);
            let c = j * gw + i;
            let z0 = self.zs[c] as f64;
            if i > 0 && i + 1 < gw {
                let (a, b) = (self.zs[c - 1] as f64, self.zs[c + 1] as f64);
                if a > 0.0 && b > 0.0 && (a - z0).abs() < 0.2 && (b - z0).abs() < 0.2 {
                    d2.push((a - 2.0 * z0 + b).abs());
                }
            }
        }
        if d2.len() < 10 {
            return None;
        }
        // Median of |N(0, 6σ²)| is 0.6745·√6·σ.
        Some(quantile(&mut d2, 0.5) / (0.6745 * 6f64.sqrt()))
    }

    /// Share of the image rows of `group` where, just beyond both its left and right edges, there is other
    /// object depth at about the same range (within 0.25 m).
    fn attached_both_sides(&self, group: &[u32]) -> f64 {
        let gw = self.det.gw;
        let (mut j0, mut j1) = (usize::MAX, 0usize);
        for &k in group {
            let j = self.pts[k as usize].j as usize;
            j0 = j0.min(j);
            j1 = j1.max(j);
        }
        let rows = j1 + 1 - j0;
        // Per row: leftmost and rightmost sample, their depths and spacings.
        let mut ext = vec![(usize::MAX, 0usize, 0.0f64, 0.0f64, 1usize, 1usize); rows];
        for &k in group {
            let p = self.pts[k as usize];
            let e = &mut ext[p.j as usize - j0];
            let (i, z) = (p.i as usize, p.p[2] as f64);
            if i < e.0 {
                e.0 = i;
                e.2 = z;
                e.4 = p.m as usize;
            }
            if i >= e.1 {
                e.1 = i;
                e.3 = z;
                e.5 = p.m as usize;
            }
        }
        let near = |j: usize, i: isize, z: f64| -> bool {
            i >= 0 && (i as usize) < gw && {
                let s = j * gw + i as usize;
                self.labels[s] == Label::Object && (self.zs[s] as f64 - z).abs() < 0.25
            }
        };
        let (mut both, mut n) = (0usize, 0usize);
        for (r, e) in ext.iter().enumerate() {
            if e.0 == usize::MAX {
                continue;
            }
            n += 1;
            let j = j0 + r;
            // Just past the spacing the samples were kept at (the ones between may be this body's own).
            let left = (e.4..=e.4 + 1).any(|d| near(j, e.0 as isize - d as isize, e.2));
            let right = (e.5..=e.5 + 1).any(|d| near(j, (e.1 + d) as isize, e.3));
            both += (left && right) as usize;
        }
        both as f64 / n.max(1) as f64
    }

    fn g(&self, k: u32) -> [f64; 2] {
        let g = self.pts[k as usize].g;
        [g[0] as f64, g[1] as f64]
    }

    /// Removes long, flat, upright surfaces (walls, fences, the posters on them) from a cluster; true when any
    /// were removed (the cluster must then be split again).
    fn remove_walls(&self, members: &mut Vec<u32>, seed: u64) -> bool {
        let o = self.det.spec.options();
        let mut removed = false;
        let mut walls: Vec<([f64; 2], [f64; 2])> = Vec::new();
        let mut rng = Lcg(seed.wrapping_mul(0x9E37_79B9) ^ members.len() as u64);
        for _ in 0..3 {
            if members.len() < 40 {
                break;
            }
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for &k in members.iter() {
                let g = self.g(k);
                for a in 0..2 {
                    lo[a] = lo[a].min(g[a]);
                    hi[a] = hi[a].max(g[a]);
                }
            }
            if ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)).sqrt() < o.min_wall_m {
                break;
            }
            let tol = |k: u32| 0.04 + 2.0 * self.det.sigma(self.pts[k as usize].p[2] as f64);
            let line_inliers = |a: [f64; 2], n: [f64; 2], extra: f64| -> Vec<u32> {
                members
                    .iter()
                    .copied()
                    .filter(|&k| {
                        let g = self.g(k);
                        ((g[0] - a[0]) * n[0] + (g[1] - a[1]) * n[1]).abs() <= tol(k) + extra
                    })
                    .collect()
            };
            // Hypotheses scored on at most ~1000 points with their tolerances precomputed.
            let every = members.len().div_ceil(1000).max(1);
            let probe: Vec<([f64; 2], f64)> = members
                .iter()
                .step_by(every)
                .map(|&k| (self.g(k), tol(k)))
                .collect();
            let mut best: Option<([f64; 2], [f64; 2], usize)> = None;
            for _ in 0..48 {
                let (a, b) = (
                    self.g(members[rng.below(members.len())]),
                    self.g(members[rng.below(members.len())]),
                );
                let d = [b[0] - a[0], b[1] - a[1]];
                let l = (d[0] * d[0] + d[1] * d[1]).sqrt();
                if l < 0.5 {
                    continue;
                }
                let n = [-d[1] / l, d[0] / l];
                let count = probe
                    .iter()
                    .filter(|(g, t)| ((g[0] - a[0]) * n[0] + (g[1] - a[1]) * n[1]).abs() <= *t)
                    .count();
                if best.is_none_or(|(_, _, c)| count > c) {
                    best = Some((a, n, count));
                }
            }
            let Some((a, n, _)) = best else { break };
            // Least-squares line through the inliers.
            let inl = line_inliers(a, n, 0.0);
            if inl.len() < 30 {
                break;
            }
            let m = inl.iter().fold([0.0; 2], |s, &k| {
                let g = self.g(k);
                [s[0] + g[0], s[1] + g[1]]
            });
            let m = [m[0] / inl.len() as f64, m[1] / inl.len() as f64];
            let (mut sxx, mut sxz, mut szz) = (0.0, 0.0, 0.0);
            for &k in &inl {
                let g = self.g(k);
                let (dx, dz) = (g[0] - m[0], g[1] - m[1]);
                sxx += dx * dx;
                sxz += dx * dz;
                szz += dz * dz;
            }
            let ang = 0.5 * (2.0 * sxz).atan2(sxx - szz);
            let dir = [ang.cos(), ang.sin()];
            let n = [-dir[1], dir[0]];
            let inl = line_inliers(m, n, 0.0);
            // A wall: long, continuous along its line, flat to within the noise, and tall.
            let along: Vec<f64> = inl
                .iter()
                .map(|&k| {
                    let g = self.g(k);
                    (g[0] - m[0]) * dir[0] + (g[1] - m[1]) * dir[1]
                })
                .collect();
            let (amin, amax) = along
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                    (l.min(v), h.max(v))
                });
            let span = amax - amin;
            let bins = ((span / 0.1).ceil() as usize).max(1);
            let mut filled = vec![false; bins];
            for v in &along {
                filled[(((v - amin) / 0.1) as usize).min(bins - 1)] = true;
            }
            let coverage = filled.iter().filter(|&&f| f).count() as f64 / bins as f64;
            let (mut rss, mut sig, mut hlo, mut hhi) = (0.0, 0.0, f64::INFINITY, f64::NEG_INFINITY);
            for &k in &inl {
                let g = self.g(k);
                let d = (g[0] - m[0]) * n[0] + (g[1] - m[1]) * n[1];
                rss += d * d;
                sig += self.det.sigma(self.pts[k as usize].p[2] as f64);
                let h = self.pts[k as usize].h as f64;
                hlo = hlo.min(h);
                hhi = hhi.max(h);
            }
            let rms = (rss / inl.len() as f64).sqrt();
            let model = sig / inl.len() as f64;
            // Measured on the wall, but never far above what the sensor model allows (a mixed set of points reads
            // noisier than it is).
            let sig = self.local_noise(&inl).unwrap_or(model).min(2.0 * model);
            // Another wall, not what is left in front of the last one (a corner is; the speckle is not).
            let again = walls.iter().any(|(wm, wn): &([f64; 2], [f64; 2])| {
                let parallel = (wn[0] * n[0] + wn[1] * n[1]).abs() > 20f64.to_radians().cos();
                parallel && ((m[0] - wm[0]) * wn[0] + (m[1] - wm[1]) * wn[1]).abs() < 0.5
            });
            // Flat to within the measured noise (plus a little for multipath at the floor and a slight bow).
            let wall = !again
                && span >= o.min_wall_m
                && coverage >= 0.6
                && rms <= 1.6 * sig + 0.012
                && hhi - hlo >= 1.0;
            if !wall {
                break;
            }
            // Remove the wall and what lies behind it within the band, but in front only what its own noise puts
            // there: a person touching the wall keeps the body that stands out of it.
            let toward = if m[0] * n[0] + m[1] * n[1] > 0.0 {
                -1.0
            } else {
                1.0
            };
            let front = 0.02 + 1.5 * sig;
            let before = members.len();
            members.retain(|&k| {
                let g = self.g(k);
                let d = toward * ((g[0] - m[0]) * n[0] + (g[1] - m[1]) * n[1]);
                !(d <= front && d >= -(tol(k) + 0.05))
            });
            removed |= members.len() < before;
            walls.push((m, n));
        }
        removed
    }

    /// Heads (local tops of the cluster's height map, at least the head separation apart) and each head's points:
    /// a point goes to the nearest head on the ground that is taller than it, within the body radius.
    fn split_at_heads(
        &self,
        grid: &mut Grid,
        cells: &[u32],
        part: &[u32],
    ) -> Vec<(Head, Vec<u32>)> {
        let o = self.det.spec.options();
        let mut used: Vec<u32> = Vec::new();
        for &k in part {
            let c = cells[k as usize] as usize;
            if grid.top[c] == f32::NEG_INFINITY {
                used.push(c as u32);
            }
            grid.top[c] = grid.top[c].max(self.pts[k as usize].h);
        }
        let mut order: Vec<(u32, f32)> = used.iter().map(|&c| (c, grid.top[c as usize])).collect();
        order.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        for &c in &used {
            grid.top[c as usize] = f32::NEG_INFINITY;
        }
        let mut heads: Vec<Head> = Vec::new();
        for &(c, top) in &order {
            if (top as f64) < 0.6 || heads.len() >= 40 {
                break;
            }
            let g = grid.center(c);
            let sep = o.head_separation_m;
            if heads
                .iter()
                .all(|h| (h.g[0] - g[0]).powi(2) + (h.g[1] - g[1]).powi(2) >= sep * sep)
            {
                heads.push(Head { g, top: top as f64 });
            }
        }
        // Heads sorted across x, so each point looks only at the heads within reach in x.
        heads.sort_by(|a, b| a.g[0].total_cmp(&b.g[0]));
        let xs: Vec<f64> = heads.iter().map(|h| h.g[0]).collect();
        let r = o.body_radius_m;
        let nearest = |heads: &[Head], g: [f64; 2], h: f64, r: f64| -> Option<(usize, f64)> {
            let mut best: Option<(usize, f64)> = None;
            let from = xs.partition_point(|&x| x < g[0] - r);
            for (i, hd) in heads.iter().enumerate().skip(from) {
                if hd.g[0] > g[0] + r {
                    break;
                }
                if hd.top + 0.05 < h {
                    continue;
                }
                let d = (hd.g[0] - g[0]).powi(2) + (hd.g[1] - g[1]).powi(2);
                if d <= r * r && best.is_none_or(|(_, bd)| d < bd) {
                    best = Some((i, d));
                }
            }
            best
        };
        // Head centre: the mean of the points near the top around the chosen cell (the nearest head's).
        let mut sums = vec![([0.0f64; 2], 0.0f64); heads.len()];
        for &k in part {
            let p = self.pts[k as usize];
            let g = self.g(k);
            if let Some((i, _)) = nearest(&heads, g, p.h as f64, 0.15) {
                if (p.h as f64) >= heads[i].top - 0.12 {
                    let s = &mut sums[i];
                    s.0 = [s.0[0] + g[0], s.0[1] + g[1]];
                    s.1 += 1.0;
                }
            }
        }
        for (h, (s, n)) in heads.iter_mut().zip(&sums) {
            if *n > 0.0 {
                h.g = [s[0] / n, s[1] / n];
            }
        }
        heads.sort_by(|a, b| a.g[0].total_cmp(&b.g[0]));
        let xs: Vec<f64> = heads.iter().map(|h| h.g[0]).collect();
        let nearest = |g: [f64; 2], h: f64| -> Option<usize> {
            let mut best: Option<(usize, f64)> = None;
            let from = xs.partition_point(|&x| x < g[0] - r);
            for (i, hd) in heads.iter().enumerate().skip(from) {
                if hd.g[0] > g[0] + r {
                    break;
                }
                if hd.top + 0.05 < h {
                    continue;
                }
                let d = (hd.g[0] - g[0]).powi(2) + (hd.g[1] - g[1]).powi(2);
                if d <= r * r && best.is_none_or(|(_, bd)| d < bd) {
                    best = Some((i, d));
                }
            }
            best.map(|b| b.0)
        };
        let mut groups = vec![Vec::new(); heads.len()];
        for &k in part {
            if let Some(i) = nearest(self.g(k), self.pts[k as usize].h as f64) {
                groups[i].push(k);
            }
        }
        heads
            .into_iter()
            .zip(groups)
            .filter(|(_, g)| !g.is_empty())
            .collect()
    }

    /// A "head" on a shoulder, a raised arm or a carried crate takes part of its person away; lowest first, each
    /// group joins the nearest taller head within reach when together they make a better candidate than that
    /// head alone.
    fn merge_fragments(
        &self,
        groups: &mut [(Head, Vec<u32>)],
        evals: &mut [Option<DepthCandidate>],
        part: &[u32],
    ) {
        let o = self.det.spec.options();
        let reach = o.body_radius_m + 0.15;
        let mut order: Vec<usize> = (0..groups.len()).collect();
        order.sort_by(|&a, &b| groups[a].0.top.total_cmp(&groups[b].0.top));
        for &i in &order {
            if groups[i].1.is_empty() {
                continue;
            }
            let hi = groups[i].0;
            let target = (0..groups.len())
                .filter(|&j| j != i && !groups[j].1.is_empty() && groups[j].0.top > hi.top)
                .map(|j| {
                    let h = groups[j].0;
                    (j, (h.g[0] - hi.g[0]).powi(2) + (h.g[1] - hi.g[1]).powi(2))
                })
                .filter(|&(_, d)| d <= reach * reach)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let Some((j, _)) = target else { continue };
            let mut union = groups[j].1.clone();
            union.extend_from_slice(&groups[i].1);
            let merged = self.evaluate(&groups[j].0, &union, part);
            let base = evals[j].map_or(0.0, |c| c.confidence);
            let own = evals[i].map_or(0.0, |c| c.confidence);
            if let Some(m) = merged {
                if m.confidence > base && (own < o.min_confidence || m.confidence > own) {
                    groups[j].1 = union;
                    evals[j] = Some(m);
                    groups[i].1.clear();
                    evals[i] = None;
                }
            }
        }
    }

    /// Gates one head's points by what is visible of them; `None` when they cannot be measured.
    fn evaluate(&self, head: &Head, group: &[u32], part: &[u32]) -> Option<DepthCandidate> {
        let det = self.det;
        let o = det.spec.options();
        let n = group.len();
        if n < 8 {
            return None;
        }
        let (gw, gh) = (det.gw, det.gh);
        let range = (head.g[0] * head.g[0] + head.g[1] * head.g[1])
            .sqrt()
            .max(1e-3);
        let radial = [head.g[0] / range, head.g[1] / range];
        let across = [-radial[1], radial[0]];
        let mut hs: Vec<f64> = group
            .iter()
            .map(|&k| self.pts[k as usize].h as f64)
            .collect();
        let top = quantile(&mut hs, 1.0 - 1.0 / n as f64);
        let bottom = quantile(&mut hs, 1.0 / 200.0);
        // Shape statistics from an even subsample: a close person has tens of thousands of points and the
        // quantiles, the relief and the noise need no more than about 1500.
        let step = n.div_ceil(1500).max(1);
        let few: Vec<u32> = group.iter().step_by(step).copied().collect();
        let ns = few.len();
        let lat = |k: u32| {
            let g = self.g(k);
            (g[0] - head.g[0]) * across[0] + (g[1] - head.g[1]) * across[1]
        };
        let rad = |k: u32| {
            let g = self.g(k);
            (g[0] - head.g[0]) * radial[0] + (g[1] - head.g[1]) * radial[1]
        };
        let width_of = |lo: f64, hi: f64| -> Option<f64> {
            let mut v: Vec<f64> = few
                .iter()
                .filter(|&&k| {
                    let h = self.pts[k as usize].h as f64;
                    h >= lo && h <= hi
                })
                .map(|&k| lat(k))
                .collect();
            if v.len() < 4 {
                return None;
            }
            let a = quantile(&mut v, 0.1);
            let b = quantile(&mut v, 0.9);
            Some(b - a + o.cell_m)
        };
        let mut lats: Vec<f64> = few.iter().map(|&k| lat(k)).collect();
        let width = quantile(&mut lats, 0.95) - quantile(&mut lats, 0.05) + o.cell_m;
        let mut rads: Vec<f64> = few.iter().map(|&k| rad(k)).collect();
        let thickness = quantile(&mut rads, 0.95) - quantile(&mut rads, 0.05);
        // Cut by the image: the head by its top row, the legs by its bottom rows.
        let head_out = group.iter().any(|&k| {
            let p = self.pts[k as usize];
            (p.j as usize) < p.m as usize && p.h as f64 >= top - 0.15
        });
        let legs_out = bottom > 0.15
            && group.iter().any(|&k| {
                let p = self.pts[k as usize];
                p.j as usize + p.m as usize >= gh && (p.h as f64) <= bottom + 0.2
            });
        // Cheap gates first: what is clearly not person-sized is not measured further (confidence 0).
        let height_pre = if head_out {
            logistic((top - 0.8) / 0.05) * logistic((o.max_height_m - 0.1 - top) / 0.04)
        } else {
            logistic((top - o.min_height_m) / 0.04) * logistic((o.max_height_m - top) / 0.04)
        };
        let width_pre =
            logistic((width - o.min_width_m) / 0.03) * logistic((o.max_width_m - width) / 0.05);
        let quick_no = height_pre * width_pre * logistic((n as f64 - 15.0) / 4.0) < 0.05;
        // Upper body: the head and shoulders, or everything when the head is out.
        let upper_lo = if head_out { bottom } else { top - 0.6 };
        let (mut c, mut m) = ([0.0f64; 3], 0.0f64);
        for &k in group {
            let p = self.pts[k as usize];
            if p.h as f64 >= upper_lo {
                c = [
                    c[0] + p.p[0] as f64,
                    c[1] + p.p[1] as f64,
                    c[2] + p.p[2] as f64,
                ];
                m += 1.0;
            }
        }
        let camera_m = scale(c, 1.0 / m.max(1.0));
        let (height, width_s) = (height_pre, width_pre);
        let mut measures = ShapeMeasures::default();
        let (head_shoulders, relief, grounded, alone) = if quick_no {
            (0.0, 0.0, 0.0, 0.0)
        } else {
            let sigma = self
                .local_noise(&few)
                .unwrap_or_else(|| det.sigma(camera_m[2]));
            measures.noise_m = sigma;
            let head_shoulders = if head_out {
                // A torso cut by the top of the image is a thing of its own, not a slice of something that goes on
                // at the same depth on both sides (a plant row, a hedge, a wall).
                measures.attached_share = self.attached_both_sides(group);
                0.6 * logistic((0.5 - measures.attached_share) / 0.08)
            } else {
                let hsl = (0.12 * top).clamp(0.12, 0.24);
                let w_head = width_of(top - hsl, top + 1.0);
                let w_sh = width_of(top - 0.3 * top, top - 0.17 * top);
                measures.head_width_m = w_head;
                measures.shoulder_width_m = w_sh;
                let shape = match (w_head, w_sh) {
                    (Some(a), Some(b)) => {
                        logistic((b / a - 1.1) / 0.08)
                            * logistic((0.4 - a) / 0.03)
                            * logistic((a - 0.08) / 0.02)
                    }
                    _ => 0.3,
                };
                // The head stands out: around it, at shoulder distance, everything is clearly lower.
                let ring = few
                    .iter()
                    // Across the line of sight only: along it, range noise smears the head itself that far.
                    .filter(|&&k| (0.17..=0.32).contains(&lat(k).abs()))
                    .map(|&k| self.pts[k as usize].h as f64)
                    .fold(f64::NEG_INFINITY, f64::max);
                let drop = if ring.is_finite() { top - ring } else { 0.25 };
                measures.head_drop_m = ring.is_finite().then_some(drop);
                shape * logistic((drop - 0.1) / 0.025)
            };
            // Grounded: a person's lowest visible point is near the ground, or their lower part is cut by the image
            // bottom or hidden by something nearer or by missing depth; a thing hanging in the air with ground seen
            // right under it is not a person.
            let grounded = if bottom < 0.4 || legs_out {
                1.0
            } else {
                let (mut votes, mut total) = (0usize, 0usize);
                for &k in group {
                    let p = self.pts[k as usize];
                    if p.h as f64 > bottom + 0.1 {
                        continue;
                    }
                    total += 1;
                    let below = (1..=3)
                        .map(|dj| p.j as usize + dj)
                        .filter(|&j| j < gh)
                        .map(|j| j * gw + p.i as usize)
                        .find(|&s| {
                            self.labels[s] != Label::Object
                                || (self.zs[s] as f64) < p.p[2] as f64 - 0.15
                        });
                    if below.is_some_and(|s| self.labels[s] == Label::Ground) {
                        votes += 1;
                    }
                }
                if votes as f64 >= 0.6 * total.max(1) as f64 {
                    0.1
                } else {
                    1.0
                }
            };
            // The costlier measures only where the others leave a chance.
            let lazy = height * width_s * head_shoulders * grounded >= 0.1;
            let relief = if lazy {
                let rms = relief_rms(
                    few.iter()
                        .map(|&k| (lat(k), self.pts[k as usize].h as f64, rad(k))),
                );
                measures.relief_m = rms;
                // The shape's own relief is the variance left after the noise's: a board has none. Judged against its
                // standard error (sample variance and noise estimate, ~2.6 σ²/√n), so noisy, sparse views say little.
                let excess = rms * rms - sigma * sigma;
                let se = (3.0 * sigma * sigma / (ns as f64).sqrt()).max(8e-5);
                let shape_relief = excess.max(0.0).sqrt();
                // ... and a person is not a deep tangle either (a plant row, a bush): at most ~15 cm of relief, at most
                // ~0.6 m of visible depth.
                let relief = logistic((excess - 0.02 * 0.02) / se)
                    * logistic((0.12 - shape_relief) / 0.015)
                    * logistic((0.65 - thickness) / 0.06);
                // A body's width changes down its height (head, shoulders, waist, two legs); a pole's or a box's does not.
                let mut slice_w = Vec::new();
                let mut hcut = top - 0.2;
                while hcut >= bottom {
                    if let Some(w) = width_of(hcut, hcut + 0.2) {
                        slice_w.push(w);
                    }
                    hcut -= 0.2;
                }
                if slice_w.len() >= 3 {
                    let mean = slice_w.iter().sum::<f64>() / slice_w.len() as f64;
                    let var = slice_w.iter().map(|w| (w - mean).powi(2)).sum::<f64>()
                        / slice_w.len() as f64;
                    measures.width_variation = var.sqrt() / mean.max(1e-3);
                }
                let varied = if slice_w.len() >= 3 {
                    logistic((measures.width_variation - 0.05) / 0.02)
                } else {
                    1.0
                };
                relief * varied
            } else {
                0.0
            };
            let alone = if lazy && relief > 0.05 {
                // Alone along the line of sight: a person's cluster does not go on in front of or behind them at the same
                // bearing (a plant row, a hedge or a fence receding into the view does).
                let (r0, r1) = (quantile(&mut rads, 0.05), quantile(&mut rads, 0.95));
                let pstep = step.max(part.len().div_ceil(2000));
                let continues = {
                    let mut st = self.stamp.borrow_mut();
                    st.1 = st.1.wrapping_add(1);
                    let id = st.1;
                    for &k in group {
                        st.0[k as usize] = id;
                    }
                    // A share, so an even subsample of the cluster does (at most ~2000 of its points).
                    part.iter()
                        .step_by(pstep)
                        .filter(|&&k| {
                            let r = rad(k);
                            lat(k).abs() < 0.15
                                && ((r0 - 0.6..r0 - 0.05).contains(&r)
                                    || (r1 + 0.05..r1 + 0.6).contains(&r))
                                && st.0[k as usize] != id
                        })
                        .count()
                };
                measures.continued_share = (continues * pstep) as f64 / n as f64;
                logistic((0.15 - measures.continued_share) / 0.04)
            } else {
                1.0
            };
            (head_shoulders, relief, grounded, alone)
        };
        let support = logistic((n as f64 - 15.0) / 4.0) * alone;
        let scores = ShapeScores {
            height,
            width: width_s,
            head_shoulders,
            relief,
            grounded,
            support,
        };
        let confidence = height * width_s * head_shoulders * relief * grounded * support;
        // Geometry.
        let plane = self.plane;
        let ground_m = plane.to_ground(camera_m);
        let body_h = if head_out { top.max(1.7) } else { top };
        let foot = plane.from_ground(ground_m, 0.0);
        let top_p = plane.from_ground(ground_m, body_h);
        let a3 = sub(
            plane.from_ground([ground_m[0] + across[0], ground_m[1] + across[1]], 0.0),
            foot,
        );
        let a3 = scale(a3, 1.0 / norm(a3).max(1e-12));
        let s = o.stride as f64;
        let (mut i0, mut i1, mut j0, mut j1) = (u16::MAX, 0u16, u16::MAX, 0u16);
        for &k in group {
            let p = self.pts[k as usize];
            i0 = i0.min(p.i);
            i1 = i1.max(p.i);
            j0 = j0.min(p.j);
            j1 = j1.max(p.j);
        }
        let visible_box = BBox::new(
            i0 as f64 * s,
            j0 as f64 * s,
            (i1 - i0 + 1) as f64 * s,
            (j1 - j0 + 1) as f64 * s,
        );
        let mut cand = DepthCandidate {
            camera_m,
            ground_m,
            range_m: (ground_m[0] * ground_m[0] + ground_m[1] * ground_m[1]).sqrt(),
            foot_camera_m: foot,
            top_camera_m: top_p,
            top_m: top,
            bottom_m: bottom,
            width_m: width,
            thickness_m: thickness,
            across: a3,
            visible_box,
            body_box: visible_box,
            head_out,
            legs_out,
            points: n,
            confidence,
            scores,
            measures,
        };
        if let Some(b) = cand.project_body(&det.camera, &sunlit_camera::RigidTransform::identity())
        {
            cand.body_box = b;
        }
        Some(cand)
    }
}

/// Robust spread (1.4826 · median absolute residual) of `depth` about its plane `depth ≈ a·lat + b·height + c`,
/// fitted by least squares twice, the second time without the points beyond 3 spreads (edge pixels): how far from
/// flat the points are.
fn relief_rms(v: impl Iterator<Item = (f64, f64, f64)>) -> f64 {
    let pts: Vec<(f64, f64, f64)> = v.collect();
    if pts.len() < 4 {
        return 0.0;
    }
    type Fit = (f64, f64, f64, (f64, f64, f64));
    let fit = |keep: &dyn Fn(&(f64, f64, f64)) -> bool| -> Option<Fit> {
        let sel: Vec<&(f64, f64, f64)> = pts.iter().filter(|p| keep(p)).collect();
        let n = sel.len() as f64;
        if n < 4.0 {
            return None;
        }
        let m = sel
            .iter()
            .fold((0.0, 0.0, 0.0), |s, p| (s.0 + p.0, s.1 + p.1, s.2 + p.2));
        let m = (m.0 / n, m.1 / n, m.2 / n);
        let (mut sxx, mut sxy, mut syy, mut sxd, mut syd) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for p in &sel {
            let (x, y, d) = (p.0 - m.0, p.1 - m.1, p.2 - m.2);
            sxx += x * x;
            sxy += x * y;
            syy += y * y;
            sxd += x * d;
            syd += y * d;
        }
        let det = sxx * syy - sxy * sxy;
        let (a, b) = if det.abs() > 1e-12 {
            ((sxd * syy - syd * sxy) / det, (syd * sxx - sxd * sxy) / det)
        } else {
            (0.0, 0.0)
        };
        let mut r: Vec<f64> = pts
            .iter()
            .map(|p| ((p.2 - m.2) - a * (p.0 - m.0) - b * (p.1 - m.1)).abs())
            .collect();
        let spread = 1.4826 * quantile(&mut r, 0.5);
        Some((a, b, spread, m))
    };
    let Some((a, b, s1, m)) = fit(&|_| true) else {
        return 0.0;
    };
    let lim = 3.0 * s1.max(1e-4);
    let inside =
        |p: &(f64, f64, f64)| ((p.2 - m.2) - a * (p.0 - m.0) - b * (p.1 - m.1)).abs() <= lim;
    fit(&inside).map_or(s1, |f| f.2)
}
