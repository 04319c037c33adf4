//! Colour + IR (+ depth): moving boxes between the two grids through depth, and counting a person seen several
//! ways once.
//!
//! Common frame: the ToF (depth/IR) camera's, where the depth and the ground plane live. Colour positions come over
//! with `depth_from_color = color_from_depth⁻¹`.
//!
//! Two steps: [`fuse`] pairs IR and colour detections in 3D; [`fuse_depth`] then pairs those people with the
//! people a depth detector found ([`DepthPerson`]) by their position on the ground (a HOG torso point and a depth
//! cluster's centre differ in height, not in where the person stands).

use crate::error::check_range;
use crate::{assign, GroundPlane, ModalityWeights, PeopleError, Person3d};
use serde::Serialize;
use sunlit_camera::{CameraModel, RgbdCalibration, RigidTransform, Vec3};
use sunlit_core::{BBox, Detection, Modality};

/// Maps a box seen by camera `from` to camera `to`, treating the person as a plane facing the camera at depth
/// `depth_m` (in `from`'s frame). The midpoints of the four edges are back-projected, moved by `to_from_from` and
/// projected: left/right give the new x extent, top/bottom the y extent. Edge midpoints rather than corners,
/// because lens distortion bends a rectangle's corners outwards and their bounding box would grow at every mapping.
/// `None` when the result is behind `to` or degenerate.
pub fn map_box(
    b: &BBox,
    depth_m: f64,
    from: &CameraModel,
    to: &CameraModel,
    to_from_from: &RigidTransform,
) -> Option<BBox> {
    if !(depth_m.is_finite() && depth_m > 0.0 && b.is_valid()) {
        return None;
    }
    let (cx, cy) = b.center();
    let mut p = [[0.0; 2]; 4];
    for (k, (u, v)) in [(b.x, cy), (b.right(), cy), (cx, b.y), (cx, b.bottom())]
        .into_iter()
        .enumerate()
    {
        p[k] = to.project(to_from_from.apply(from.unproject(u, v, depth_m)))?;
    }
    let (x0, x1) = (p[0][0].min(p[1][0]), p[0][0].max(p[1][0]));
    let (y0, y1) = (p[2][1].min(p[3][1]), p[2][1].max(p[3][1]));
    let out = BBox::new(x0, y0, x1 - x0, y1 - y0);
    out.is_valid().then_some(out)
}

/// A box on the depth/IR grid moved onto the colour grid (`color` may be the calibration's colour camera scaled to
/// the detection resolution, e.g. 960x540).
pub fn color_box_from_depth(
    b: &BBox,
    depth_m: f64,
    calib: &RgbdCalibration,
    color: &CameraModel,
) -> Option<BBox> {
    map_box(b, depth_m, &calib.depth, color, &calib.color_from_depth)
}

/// A box on the colour grid moved onto the depth/IR grid; `depth_m` in the colour camera's frame.
pub fn depth_box_from_color(
    b: &BBox,
    depth_m: f64,
    calib: &RgbdCalibration,
    color: &CameraModel,
) -> Option<BBox> {
    map_box(
        b,
        depth_m,
        color,
        &calib.depth,
        &calib.color_from_depth.inverse(),
    )
}

/// A detection the depth filter kept, located in its own camera's frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Located {
    /// The detection, on its camera's grid.
    pub detection: Detection,
    /// Where it is, in that camera's frame.
    pub person: Person3d,
}

/// Validated options for [`fuse`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FusionSpec {
    max_distance_m: f64,
}

impl Default for FusionSpec {
    fn default() -> Self {
        Self {
            max_distance_m: 0.5,
        }
    }
}

impl FusionSpec {
    /// Colour and IR detections closer than `max_distance_m` in 3D are one person (default 0.5 m).
    pub fn new(max_distance_m: f64) -> Result<Self, PeopleError> {
        check_range("fusion max_distance_m", max_distance_m, 0.0, 10.0)?;
        Ok(Self { max_distance_m })
    }
    /// Largest 3D distance, metres, at which a colour and an IR detection are one person.
    pub fn max_distance_m(&self) -> f64 {
        self.max_distance_m
    }
}

/// One person after fusion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FusedPerson {
    /// Index into the IR list given to [`fuse`], if IR saw this person.
    pub ir: Option<usize>,
    /// Index into the colour list, if colour saw this person.
    pub color: Option<usize>,
    /// Index into the depth list given to [`fuse_depth`], if depth saw this person.
    pub depth: Option<usize>,
    /// Torso point in the ToF camera's frame: the weighted mean of the sources (metres).
    pub depth_frame_m: Vec3,
    /// Confidence in 0..1: noisy-or of `weight · logistic(score)` over the image sources, and of the depth
    /// confidence ([`fuse_depth`]).
    pub confidence: f64,
}

impl FusedPerson {
    /// The image modality to take the image box from: IR when it saw the person (its grid is the depth grid).
    pub fn primary(&self) -> Modality {
        if self.ir.is_some() {
            Modality::Ir
        } else {
            Modality::Color
        }
    }
}

fn logistic(s: f64) -> f64 {
    1.0 / (1.0 + (-s).exp())
}

/// Fuses IR detections (located in the ToF frame) and colour detections (located in the colour frame) so a person
/// seen by both counts once. Pairs closer than `max_distance_m` are matched by minimum total distance (Hungarian);
/// a modality of weight 0 is dropped. Output order: matched and IR-only in IR order, then colour-only in colour order.
///
/// ```
/// use sunlit_people::*;
/// use sunlit_camera::RigidTransform;
/// use sunlit_core::{BBox, Detection};
/// let at = |x: f64| Located { detection: Detection { window: BBox::default(), person: BBox::default(), score: 1.0 },
///     person: Person3d { camera_m: [x, 0.0, 3.0], camera_cov: [[1e-4, 0.0, 0.0], [0.0, 1e-4, 0.0], [0.0, 0.0, 1e-3]],
///                        ground_m: None, ground_cov: None, sigma_z_m: 0.03 } };
/// let color_from_depth = RigidTransform::from_translation([-0.05, 0.0, 0.0]);
/// // IR sees people at x = 0 and 2 m; colour (5 cm to the right, so it sees them 5 cm left) sees the first only.
/// let out = fuse(&[at(0.0), at(2.0)], &[at(-0.05)], &color_from_depth, ModalityWeights { color: 1.0, ir: 1.0 },
///                &FusionSpec::default());
/// assert_eq!(out.len(), 2);
/// assert_eq!((out[0].ir, out[0].color), (Some(0), Some(0)));
/// assert!(out[0].depth_frame_m[0].abs() < 1e-9 && out[0].confidence > out[1].confidence);
/// ```
pub fn fuse(
    ir: &[Located],
    color: &[Located],
    color_from_depth: &RigidTransform,
    weights: ModalityWeights,
    spec: &FusionSpec,
) -> Vec<FusedPerson> {
    let depth_from_color = color_from_depth.inverse();
    let ir: Vec<(usize, &Located)> = if weights.ir > 0.0 {
        ir.iter().enumerate().collect()
    } else {
        Vec::new()
    };
    let color: Vec<(usize, &Located, Vec3)> = if weights.color > 0.0 {
        color
            .iter()
            .enumerate()
            .map(|(i, l)| (i, l, depth_from_color.apply(l.person.camera_m)))
            .collect()
    } else {
        Vec::new()
    };
    let mut costs = vec![f64::INFINITY; ir.len() * color.len()];
    for (a, (_, l)) in ir.iter().enumerate() {
        for (b, (_, _, p)) in color.iter().enumerate() {
            let d = crate::ground::norm(crate::ground::sub(l.person.camera_m, *p));
            if d <= spec.max_distance_m {
                costs[a * color.len() + b] = d;
            }
        }
    }
    let pairs = assign(&costs, ir.len(), color.len()).unwrap_or_else(|_| vec![None; ir.len()]);
    let mut color_used = vec![false; color.len()];
    let mut out = Vec::with_capacity(ir.len() + color.len());
    for (a, (ia, l)) in ir.iter().enumerate() {
        let ci = pairs.get(a).copied().flatten();
        let conf_ir = weights.ir * logistic(l.detection.score);
        match ci.and_then(|b| color.get(b).map(|c| (b, c))) {
            Some((b, (ic, lc, pc))) => {
                color_used[b] = true;
                // Precision-weighted by the modality weight (trace of the covariance as the variance).
                let wi = weights.ir / trace(&l.person.camera_cov).max(1e-12);
                let wc = weights.color / trace(&lc.person.camera_cov).max(1e-12);
                let p = l.person.camera_m;
                let m = [0, 1, 2].map(|k| (wi * p[k] + wc * pc[k]) / (wi + wc));
                let conf_c = weights.color * logistic(lc.detection.score);
                out.push(FusedPerson {
                    ir: Some(*ia),
                    color: Some(*ic),
                    depth: None,
                    depth_frame_m: m,
                    confidence: 1.0 - (1.0 - conf_ir) * (1.0 - conf_c),
                });
            }
            None => out.push(FusedPerson {
                ir: Some(*ia),
                color: None,
                depth: None,
                depth_frame_m: l.person.camera_m,
                confidence: conf_ir,
            }),
        }
    }
    for (b, (ic, lc, pc)) in color.iter().enumerate() {
        if !color_used[b] {
            out.push(FusedPerson {
                ir: None,
                color: Some(*ic),
                depth: None,
                depth_frame_m: *pc,
                confidence: weights.color * logistic(lc.detection.score),
            });
        }
    }
    out
}

fn trace(c: &[[f64; 3]; 3]) -> f64 {
    c[0][0] + c[1][1] + c[2][2]
}

/// A person a depth detector found and located itself (e.g. `sunlit_depth::DepthCandidate`, after HOG had its
/// say around it), as fusion takes it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DepthPerson {
    /// Located in the ToF camera's frame (the centre of what is seen of the upper body).
    pub person: Person3d,
    /// The whole body (head top to feet) on the depth grid; may reach past the image.
    pub depth_box: BBox,
    /// The whole body on the colour detection grid; `None` when the colour camera cannot see it.
    pub color_box: Option<BBox>,
    /// In 0..=1, the images' confirmation included.
    pub confidence: f64,
    /// The colour image's HOG score around the person is already in `confidence`.
    pub confirmed_by_color: bool,
    /// The IR image's HOG score around the person is already in `confidence`.
    pub confirmed_by_ir: bool,
}

/// Adds the people a depth detector found (`depth`) to the image people of [`fuse`] (`people`, with the `ir`
/// and `color` lists given to it), so a person seen by an image and by depth counts once.
///
/// Rule: an image person and a depth person are the same when their ground positions (on `ground`; without a
/// plane, their 3D points) are at most `max_distance_m` apart, paired by minimum total distance (Hungarian).
/// A pair's point is the precision-weighted mean of both; its confidence is
/// `1 − (1 − c_depth) · Π (1 − w_m · logistic(s_m))` over the image detections of modalities that did not already
/// confirm the depth person (an image whose HOG score is inside `c_depth` is not counted twice). Output order:
/// `people` in their order (with `depth` set where paired), then the unpaired depth people in `depth` order.
///
/// ```
/// use sunlit_people::*;
/// use sunlit_core::BBox;
/// let p = |x: f64, y: f64| Person3d { camera_m: [x, y, 2.0], camera_cov: [[1e-3, 0.0, 0.0], [0.0, 1e-3, 0.0], [0.0, 0.0, 1e-3]],
///                              ground_m: None, ground_cov: None, sigma_z_m: 0.01 };
/// let image = [FusedPerson { ir: Some(0), color: None, depth: None, depth_frame_m: [0.0, 0.2, 2.0], confidence: 0.7 }];
/// let ir = [Located { detection: sunlit_core::Detection { window: BBox::default(), person: BBox::default(), score: 0.85 },
///                     person: p(0.0, 0.2) }];
/// let seen = |x: f64, by_ir: bool| DepthPerson { person: p(x, -0.3), depth_box: BBox::new(0.0, 0.0, 50.0, 200.0),
///     color_box: None, confidence: 0.8, confirmed_by_color: false, confirmed_by_ir: by_ir };
/// let ground = GroundPlane::from_height_tilt(1.0, 0.0).unwrap();
/// let w = ModalityWeights { color: 1.0, ir: 1.0 };
/// // The IR torso point and the depth cluster's centre differ by 0.5 m in height, not on the ground: one person.
/// let out = fuse_depth(&image, &ir, &[], &[seen(0.05, true), seen(2.0, false)], Some(&ground), w, &FusionSpec::default());
/// assert_eq!(out.len(), 2);
/// assert_eq!((out[0].ir, out[0].depth), (Some(0), Some(0)));
/// assert!((out[0].confidence - 0.8).abs() < 1e-12); // IR confirmed it already: counted once
/// assert_eq!((out[1].ir, out[1].depth, out[1].confidence), (None, Some(1), 0.8));
/// ```
pub fn fuse_depth(
    people: &[FusedPerson],
    ir: &[Located],
    color: &[Located],
    depth: &[DepthPerson],
    ground: Option<&GroundPlane>,
    weights: ModalityWeights,
    spec: &FusionSpec,
) -> Vec<FusedPerson> {
    let dist = |a: Vec3, b: Vec3| match ground {
        Some(g) => {
            let (ga, gb) = (g.to_ground(a), g.to_ground(b));
            (ga[0] - gb[0]).hypot(ga[1] - gb[1])
        }
        None => crate::ground::norm(crate::ground::sub(a, b)),
    };
    let (n, m) = (people.len(), depth.len());
    let mut costs = vec![f64::INFINITY; n * m];
    for (a, p) in people.iter().enumerate() {
        for (b, d) in depth.iter().enumerate() {
            let dd = dist(p.depth_frame_m, d.person.camera_m);
            if dd.is_finite() && dd <= spec.max_distance_m {
                costs[a * m + b] = dd;
            }
        }
    }
    let pairs = assign(&costs, n, m).unwrap_or_else(|_| vec![None; n]);
    let mut used = vec![false; m];
    let mut out = Vec::with_capacity(n + m);
    for (a, p) in people.iter().enumerate() {
        let Some(b) = pairs.get(a).copied().flatten().filter(|&b| b < m) else {
            out.push(*p);
            continue;
        };
        used[b] = true;
        let d = &depth[b];
        let ir_l = p.ir.and_then(|i| ir.get(i));
        let color_l = p.color.and_then(|i| color.get(i));
        let mut miss = 1.0 - d.confidence.clamp(0.0, 1.0);
        if let (Some(l), false) = (ir_l, d.confirmed_by_ir) {
            miss *= 1.0 - weights.ir * logistic(l.detection.score);
        }
        if let (Some(l), false) = (color_l, d.confirmed_by_color) {
            miss *= 1.0 - weights.color * logistic(l.detection.score);
        }
        // The image person's variance: its IR source's, else its colour source's.
        let var_image = ir_l
            .or(color_l)
            .map_or(1.0, |l| trace(&l.person.camera_cov))
            .max(1e-12);
        let (wi, wd) = (
            1.0 / var_image,
            1.0 / trace(&d.person.camera_cov).max(1e-12),
        );
        let (pi, pd) = (p.depth_frame_m, d.person.camera_m);
        out.push(FusedPerson {
            depth: Some(b),
            depth_frame_m: [0, 1, 2].map(|k| (wi * pi[k] + wd * pd[k]) / (wi + wd)),
            confidence: 1.0 - miss,
            ..*p
        });
    }
    for (b, d) in depth.iter().enumerate() {
        if !used[b] {
            out.push(FusedPerson {
                ir: None,
                color: None,
                depth: Some(b),
                depth_frame_m: d.person.camera_m,
                confidence: d.confidence.clamp(0.0, 1.0),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use sunlit_camera::{Distortion, Intrinsics};

    fn calib() -> RgbdCalibration {
        RgbdCalibration {
            color: CameraModel::new(
                Intrinsics::new(1920, 1080, 1060.0, 1060.0, 959.5, 539.5).unwrap(),
                Distortion::default(),
            ),
            depth: CameraModel::new(
                Intrinsics::new(512, 424, 365.0, 365.0, 255.5, 211.5).unwrap(),
                Distortion::default(),
            ),
            color_from_depth: RigidTransform::from_rodrigues([0.0, 0.01, 0.0], [-0.052, 0.0, 0.0]),
            depth_shift_mm: 0.0,
        }
    }

    #[test]
    fn box_round_trips_between_grids() {
        let c = calib();
        let b = BBox::new(200.0, 100.0, 60.0, 150.0);
        let z = 3.0;
        let cb = color_box_from_depth(&b, z, &c, &c.color).unwrap();
        // Scale: 1060/365 ≈ 2.9x larger on the colour grid.
        assert!((cb.h / b.h - 1060.0 / 365.0).abs() < 0.02, "{cb:?}");
        let zc = c.color_from_depth.apply(c.depth.unproject(b.x, b.y, z))[2];
        let back = depth_box_from_color(&cb, zc, &c, &c.color).unwrap();
        assert!(back.iou(&b) > 0.98, "{back:?}");
        let half = c.color.intrinsics.scaled_to(960, 540).unwrap();
        let hb = color_box_from_depth(&b, z, &c, &CameraModel::new(half, Distortion::default()))
            .unwrap();
        assert!((hb.h * 2.0 - cb.h).abs() < 0.01);
        assert!(map_box(&b, -1.0, &c.depth, &c.color, &c.color_from_depth).is_none());
    }

    #[test]
    fn weights_switch_modalities() {
        let l = |x: f64, s: f64| Located {
            detection: Detection {
                window: BBox::default(),
                person: BBox::default(),
                score: s,
            },
            person: Person3d {
                camera_m: [x, 0.0, 4.0],
                camera_cov: [[1e-3, 0.0, 0.0], [0.0, 1e-3, 0.0], [0.0, 0.0, 1e-2]],
                ground_m: None,
                ground_cov: None,
                sigma_z_m: 0.1,
            },
        };
        let t = RigidTransform::identity();
        let s = FusionSpec::default();
        let both = ModalityWeights {
            color: 1.0,
            ir: 1.0,
        };
        let out = fuse(
            &[l(0.0, 0.5), l(3.0, 0.5)],
            &[l(0.3, 2.0), l(3.2, 0.0), l(9.0, 1.0)],
            &t,
            both,
            &s,
        );
        assert_eq!(
            out.iter().map(|f| (f.ir, f.color)).collect::<Vec<_>>(),
            vec![(Some(0), Some(0)), (Some(1), Some(1)), (None, Some(2))]
        );
        assert!((out[0].depth_frame_m[0] - 0.15).abs() < 1e-9);
        let dark = fuse(
            &[l(0.0, 0.5)],
            &[l(0.3, 2.0), l(5.0, 2.0)],
            &t,
            ModalityWeights {
                color: 0.0,
                ir: 1.0,
            },
            &s,
        );
        assert_eq!(dark.len(), 1);
        assert_eq!(dark[0].color, None);
        assert!((dark[0].confidence - logistic(0.5)).abs() < 1e-12);
    }
}
