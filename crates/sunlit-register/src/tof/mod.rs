//! Scenes that look like people to a time-of-flight camera, rendered with the sensor's faults, with ground truth.
//!
//! Beside [`crate::synth`] (whose capsules feed the demo and stay as they are): articulated bodies (head with hair,
//! neck, torso, pelvis, arms and legs in walking poses, loose coats, a carried crate), children, flat person-shaped
//! posters, plant rows, poles, walls and the robot's own parts ([`body`]); seeded random scenes for evaluation
//! ([`scenes`]). The renderer ([`render_tof`]) casts one ray per pixel through the lens and then applies what a ToF
//! camera does to it ([`TofEffects`]): flying pixels at depth edges (the pixel's footprint straddles two surfaces and
//! the phases mix, amplitude-weighted), noise that grows with range and with low return, dropouts where too little
//! light comes back (dark hair and clothes, grazing angles, far away), saturation very close, and multipath near
//! walls (light bounced off the wall lengthens the path).
//!
//! World axes: x right, y down, z forward, metres; the ground is the plane `y = 0` and heights are `−y`. The camera
//! stands at `(0, −height, 0)` ([`TofRig`]).
//!
//! ```
//! use sunlit_camera::{CameraModel, Distortion, Intrinsics};
//! use sunlit_register::tof::{body, render_tof, TofEffects, TofRig, TofScene};
//! let cam = CameraModel::new(Intrinsics::new(128, 106, 91.0, 91.0, 63.5, 52.5).unwrap(), Distortion::default());
//! let rig = TofRig::new(cam, 1.0, 5f64.to_radians(), 0.0).unwrap();
//! let mut scene = TofScene::new();
//! scene.add_person(body::PersonSpec::walking([0.0, 3.0], 1.75, 0.0, 0.3));
//! let frame = render_tof(&scene, &rig, &TofEffects::default(), 7).unwrap();
//! let truth = &frame.people[0];
//! assert!(truth.visible_px > 100 && (truth.distance_m - 3.0).abs() < 1e-9);
//! assert_eq!(truth.visibility, sunlit_register::tof::Visibility::Whole);
//! ```

pub mod body;
mod prim;
pub mod scenes;

pub use prim::Prim;

use rayon::prelude::*;
use sunlit_camera::{CameraModel, RigidTransform, Vec3};
use sunlit_core::{DepthMm, Image, Ir16, Rgb8};

use crate::error::option;
use crate::synth::{add, dot, norm, scale, sub};
use crate::{RegisterError, Result};
use prim::ray_meets_sphere;

/// How a surface returns light: IR albedo (0..=1, what the ToF camera sees), colour, and loose-cloth wrinkles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TofMaterial {
    /// IR albedo, 0..=1: the share of the ToF camera's light the surface returns.
    pub albedo: f64,
    /// RGB colour (for the colour image and point-cloud colours).
    pub color: [u8; 3],
    /// Amplitude (metres) of the folds added to the surface along the ray (0 = smooth).
    pub wrinkle_m: f64,
}

impl TofMaterial {
    /// A smooth surface.
    pub const fn new(albedo: f64, color: [u8; 3]) -> Self {
        Self {
            albedo,
            color,
            wrinkle_m: 0.0,
        }
    }
    /// Loose cloth with folds of amplitude `wrinkle_m` metres.
    pub const fn cloth(albedo: f64, color: [u8; 3], wrinkle_m: f64) -> Self {
        Self {
            albedo,
            color,
            wrinkle_m,
        }
    }
}

/// What an item of a scene is (ground truth for what must and must not be found).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ItemKind {
    /// A person: index into [`TofScene::people`].
    Person(usize),
    /// A flat person-shaped cut-out or a poster on a wall.
    Poster,
    /// A plant of a plant row.
    Plant,
    /// A wall.
    Wall,
    /// A pole or post.
    Pole,
    /// Boxes, crates, bins on the ground.
    Clutter,
    /// The robot's own parts, close to the camera at the image border.
    Robot,
}

/// A group of primitives with one kind and one bounding sphere.
#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    /// What the item is (the ground truth of its pixels).
    pub kind: ItemKind,
    /// Its solids, each with its surface.
    pub parts: Vec<(Prim, TofMaterial)>,
    bound: (Vec3, f64),
}

impl Item {
    /// An item of these parts; computes the bounding sphere the renderer tests rays against first.
    pub fn new(kind: ItemKind, parts: Vec<(Prim, TofMaterial)>) -> Self {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for (p, _) in &parts {
            let (c, r) = p.bound();
            for k in 0..3 {
                lo[k] = lo[k].min(c[k] - r);
                hi[k] = hi[k].max(c[k] + r);
            }
        }
        let c = scale(add(lo, hi), 0.5);
        let r = parts
            .iter()
            .map(|(p, _)| {
                let (pc, pr) = p.bound();
                norm(sub(pc, c)) + pr
            })
            .fold(0.0, f64::max);
        Self {
            kind,
            parts,
            bound: (c, r),
        }
    }
}

/// A person's ground truth as built (the renderer adds what the camera sees of them: [`PersonTruth`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PersonPlacement {
    /// Ground position `[x, z]` (world) of the point between the feet.
    pub foot: [f64; 2],
    /// Standing height of the body in this pose (head top above the ground).
    pub height_m: f64,
    /// World point of the head top.
    pub head_top: Vec3,
    /// The lowest point of the feet (world).
    pub lowest: Vec3,
    /// Torso centre (world), the point a detector should report.
    pub torso: Vec3,
    /// Built with a child's proportions.
    pub child: bool,
    /// Carries a crate in front with both hands.
    pub carrying: bool,
    /// Touches another person, a plant row or a wall (set by the scene generator).
    pub touching: bool,
}

/// How much of a person the frame holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Visibility {
    /// Head top and feet inside the image.
    Whole,
    /// Feet below the image (close), head inside.
    LegsOut,
    /// Head top above the image (very close); the legs may be out too.
    HeadOut,
}

impl Visibility {
    /// Lowercase name for reports (`"whole"`, `"legs out"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Visibility::Whole => "whole",
            Visibility::LegsOut => "legs out",
            Visibility::HeadOut => "head out",
        }
    }
}

/// One person as the rendered frame shows them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PersonTruth {
    /// The person as built.
    pub placement: PersonPlacement,
    /// Horizontal distance from the camera to the person (metres, on the ground).
    pub distance_m: f64,
    /// Which parts of the body are inside the image.
    pub visibility: Visibility,
    /// Torso centre in the camera frame (metres).
    pub torso_camera_m: Vec3,
    /// Pixels of this person with a depth in the frame.
    pub visible_px: usize,
    /// Pixels the person would cover with nothing in front (for the occluded share).
    pub unoccluded_px: usize,
    /// The torso centre projects inside the image.
    pub in_view: bool,
}

impl PersonTruth {
    /// Should a detector find this person? Torso in view, at least 60 pixels with depth, a third of the
    /// silhouette unoccluded, within 8 m. The others are neither misses nor false people when found.
    pub fn must_find(&self) -> bool {
        self.in_view
            && self.visible_px >= 60
            && self.visible_px * 3 >= self.unoccluded_px
            && self.distance_m <= 8.0
    }
}

/// A scene: items over a ground plane.
#[derive(Debug, Clone, PartialEq)]
pub struct TofScene {
    /// Everything in the scene, people's bodies included.
    pub items: Vec<Item>,
    /// The people's ground truth; [`ItemKind::Person`] indexes it.
    pub people: Vec<PersonPlacement>,
    /// The ground's material; `None` = no ground (floating view, e.g. a camera looking at a wall).
    pub ground: Option<TofMaterial>,
    /// Wall faces (point, unit normal) that bounce light into nearby surfaces (multipath).
    pub reflectors: Vec<(Vec3, Vec3)>,
}

impl Default for TofScene {
    fn default() -> Self {
        Self::new()
    }
}

impl TofScene {
    /// An empty scene over a grey ground.
    pub fn new() -> Self {
        Self {
            items: Vec::new(),
            people: Vec::new(),
            ground: Some(TofMaterial::new(0.3, [120, 110, 95])),
            reflectors: Vec::new(),
        }
    }
    /// Adds an item that is not a person (use [`TofScene::add_person`] for people, so their truth is kept).
    pub fn add(&mut self, item: Item) {
        self.items.push(item);
    }
    /// Adds an articulated person; returns its index in [`TofScene::people`].
    pub fn add_person(&mut self, spec: body::PersonSpec) -> usize {
        let (parts, placement) = body::person(&spec);
        let i = self.people.len();
        self.people.push(placement);
        self.items.push(Item::new(ItemKind::Person(i), parts));
        i
    }
    /// Adds a wall and registers its front face for multipath.
    pub fn add_wall(&mut self, wall: body::WallSpec) {
        let (item, face) = body::wall(&wall);
        self.items.push(item);
        self.reflectors.push(face);
    }

    fn validate(&self) -> Result<()> {
        for (i, it) in self.items.iter().enumerate() {
            for (p, m) in &it.parts {
                if !p.is_valid() {
                    return Err(RegisterError::InvalidScene {
                        index: i,
                        field: "primitive",
                        reason: format!("{p:?} has a non-finite value or a size <= 0"),
                    });
                }
                if !(m.albedo.is_finite()
                    && (0.0..=1.0).contains(&m.albedo)
                    && m.wrinkle_m.is_finite())
                {
                    return Err(RegisterError::InvalidScene {
                        index: i,
                        field: "material",
                        reason: "albedo must be in 0..=1 and wrinkles finite".into(),
                    });
                }
            }
        }
        Ok(())
    }

    /// Nearest hit: `(t, item index or usize::MAX for the ground, material, normal)`.
    fn cast(
        &self,
        o: Vec3,
        d: Vec3,
        only: Option<usize>,
    ) -> Option<(f64, usize, TofMaterial, Vec3)> {
        let mut best: Option<(f64, usize, TofMaterial, Vec3)> = None;
        if only.is_none() {
            if let Some(m) = self.ground {
                if d[1] > 1e-12 && o[1] < 0.0 {
                    let t = -o[1] / d[1];
                    best = Some((t, usize::MAX, m, [0.0, -1.0, 0.0]));
                }
            }
        }
        for (i, it) in self.items.iter().enumerate() {
            if only.is_some_and(|k| k != i) || !ray_meets_sphere(o, d, it.bound.0, it.bound.1) {
                continue;
            }
            for (p, m) in &it.parts {
                if let Some((t, n)) = p.hit(o, d) {
                    if best.is_none_or(|b| t < b.0) {
                        best = Some((t, i, *m, n));
                    }
                }
            }
        }
        best
    }
}

/// A ToF camera on a robot: lens, mounting height above the ground, downward pitch and roll (π = upside down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TofRig {
    /// The ToF camera's lens and image size.
    pub camera: CameraModel,
    height_m: f64,
    world_from_camera: RigidTransform,
}

impl TofRig {
    /// `height_m` above the ground (0.05–5 m), pitched down by `tilt_rad`, rolled by `roll_rad` about the optical axis.
    pub fn new(camera: CameraModel, height_m: f64, tilt_rad: f64, roll_rad: f64) -> Result<Self> {
        if !(height_m.is_finite() && (0.05..=5.0).contains(&height_m)) {
            return Err(option(
                "rig height",
                format!("{height_m} m is not in 0.05..=5"),
            ));
        }
        if !(tilt_rad.is_finite() && tilt_rad.abs() < 1.5 && roll_rad.is_finite()) {
            return Err(option(
                "rig tilt / roll",
                "tilt must be in (−1.5, 1.5) rad, roll finite",
            ));
        }
        let (st, ct) = tilt_rad.sin_cos();
        let pitch = [[1.0, 0.0, 0.0], [0.0, ct, st], [0.0, -st, ct]];
        let (sr, cr) = roll_rad.sin_cos();
        let roll = [[cr, -sr, 0.0], [sr, cr, 0.0], [0.0, 0.0, 1.0]];
        let mut r = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] = (0..3).map(|k| pitch[i][k] * roll[k][j]).sum();
            }
        }
        let world_from_camera = RigidTransform::new(r, [0.0, -height_m, 0.0], "rig pose")?;
        Ok(Self {
            camera,
            height_m,
            world_from_camera,
        })
    }
    /// Height of the optical centre above the ground, metres.
    pub fn height_m(&self) -> f64 {
        self.height_m
    }
    /// The camera's pose: maps camera-frame points (metres) into the world.
    pub fn world_from_camera(&self) -> &RigidTransform {
        &self.world_from_camera
    }
    /// The ground's up normal in the camera frame (the camera is [`TofRig::height_m`] above it).
    pub fn ground_normal_camera(&self) -> Vec3 {
        self.world_from_camera.inverse().rotate([0.0, -1.0, 0.0])
    }
    /// A world point in the camera frame.
    pub fn to_camera(&self, p: Vec3) -> Vec3 {
        self.world_from_camera.inverse().apply(p)
    }
    /// A camera-frame point in the world.
    pub fn to_world(&self, p: Vec3) -> Vec3 {
        self.world_from_camera.apply(p)
    }
}

/// What the sensor does to the ideal depth. [`TofEffects::ideal`] turns everything off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TofEffects {
    /// Range noise σ = `noise_a_m + noise_b_per_m · z²` for a return of [`TofEffects::reference_amplitude`];
    /// weaker returns are noisier (σ grows as 1/√amplitude, capped at 4×).
    pub noise_a_m: f64,
    /// Range-dependent noise coefficient (σ in metres per square metre of range).
    pub noise_b_per_m: f64,
    /// The return amplitude (albedo · cos / range²) at which the noise is exactly `noise_a_m + noise_b_per_m · z²`.
    pub reference_amplitude: f64,
    /// Returns weaker than this (albedo · cos / range²) give no depth.
    pub min_amplitude: f64,
    /// Returns stronger than this saturate (no depth).
    pub saturation_amplitude: f64,
    /// Mix the depths of the surfaces a pixel straddles at depth edges.
    pub flying_pixels: bool,
    /// Extra range (metres) for a surface touching a wall, falling to 0 at 0.6 m from it.
    pub multipath_m: f64,
    /// Share of pixels that drop out at random.
    pub random_dropout: f64,
    /// No return beyond this range (metres).
    pub max_range_m: f64,
}

impl Default for TofEffects {
    /// About a Kinect v2 in outdoor shade.
    fn default() -> Self {
        Self {
            noise_a_m: 0.002,
            noise_b_per_m: 0.001,
            reference_amplitude: 0.03,
            min_amplitude: 0.0035,
            saturation_amplitude: 3.5,
            flying_pixels: true,
            multipath_m: 0.03,
            random_dropout: 0.003,
            max_range_m: 9.0,
        }
    }
}

impl TofEffects {
    /// Exact depth: no noise, no dropouts, no flying pixels, no multipath.
    pub fn ideal() -> Self {
        Self {
            noise_a_m: 0.0,
            noise_b_per_m: 0.0,
            min_amplitude: 0.0,
            saturation_amplitude: f64::INFINITY,
            flying_pixels: false,
            multipath_m: 0.0,
            random_dropout: 0.0,
            max_range_m: 60.0,
            ..Self::default()
        }
    }
    fn validate(&self) -> Result<()> {
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if !(ok(self.noise_a_m)
            && ok(self.noise_b_per_m)
            && ok(self.min_amplitude)
            && ok(self.multipath_m)
            && self.reference_amplitude.is_finite()
            && self.reference_amplitude > 0.0
            && !self.saturation_amplitude.is_nan()
            && self.saturation_amplitude > self.min_amplitude
            && (0.0..=1.0).contains(&self.random_dropout)
            && self.max_range_m.is_finite()
            && self.max_range_m > 0.0)
        {
            return Err(option(
                "ToF effects",
                format!("{self:?}: values must be finite and >= 0, saturation above the minimum amplitude"),
            ));
        }
        Ok(())
    }
}

/// A rendered ToF frame with its ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct TofFrame {
    /// Depth as the sensor reports it (mm, 0 = no measurement).
    pub depth: Image<DepthMm>,
    /// Active IR amplitude.
    pub ir: Image<Ir16>,
    /// Colour seen from the ToF camera itself (a perfectly registered RGB-D frame).
    pub color: Image<Rgb8>,
    /// Item index + 1 per pixel (0 = ground or nothing).
    pub item: Vec<u16>,
    /// One entry per person of the scene, in scene order.
    pub people: Vec<PersonTruth>,
}

/// The scenes' generator: Sunlit's one seeded generator (`sunlit_core::rng`), with the draws the scenes were
/// made with (`normal`, `below` and `chance` as fixed here, so a seed keeps naming the same scene).
#[derive(Debug, Clone)]
pub struct Rng(sunlit_core::rng::SplitMix64);

impl Rng {
    /// A generator whose stream is fixed by `seed`.
    pub fn new(seed: u64) -> Self {
        Self(sunlit_core::rng::SplitMix64::new(
            seed ^ 0x9E37_79B9_7F4A_7C15,
        ))
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }
    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        self.0.unit()
    }
    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        self.0.range(lo, hi)
    }
    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.unit().max(1e-300);
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
    /// An index below `n` (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.unit() * n as f64) as usize).min(n.saturating_sub(1))
    }
}

/// One ray's ideal return.
#[derive(Debug, Clone, Copy)]
struct Ret {
    z: f64,
    item: usize,
    amplitude: f64,
    color: [u8; 3],
}

fn wrinkle(p: Vec3, a: f64) -> f64 {
    if a == 0.0 {
        return 0.0;
    }
    a * ((23.0 * p[0] + 7.0 * p[1]).sin() * (19.0 * p[2] + 13.0 * p[1]).sin()
        + 0.5 * (41.0 * p[1] + 5.0 * p[0]).sin())
}

/// Light from above and the camera's side, for the colour image.
const LIGHT: Vec3 = [-0.27, -0.86, -0.43];

fn trace(
    scene: &TofScene,
    rig: &TofRig,
    fx: &TofEffects,
    u: f64,
    v: f64,
    only: Option<usize>,
) -> Option<Ret> {
    let (x, y) = rig.camera.ray(u, v);
    let d = rig.world_from_camera.rotate([x, y, 1.0]);
    let o = *rig.world_from_camera.translation();
    let (t, item, m, n) = scene.cast(o, d, only)?;
    let p = add(o, scale(d, t));
    let range = t * norm(d);
    let cos = (-dot(n, d) / norm(d)).max(0.0);
    let mut amplitude = m.albedo * cos / (range * range).max(1e-6);
    // Multipath: light that went camera → wall → this surface → camera arrives late.
    let mut extra = 0.0;
    if fx.multipath_m > 0.0 {
        for (q, wn) in &scene.reflectors {
            let dist = dot(sub(p, *q), *wn).abs();
            if dist < 0.6 && dist > 0.005 {
                extra += fx.multipath_m * (1.0 - dist / 0.6).powi(2);
            }
            // The wall itself near the floor corner.
            if dist <= 0.005 && -p[1] < 0.4 && scene.ground.is_some() {
                extra += fx.multipath_m * (1.0 - -p[1] / 0.4).powi(2);
            }
        }
        amplitude *= 1.0 + extra;
    }
    let bump = wrinkle(p, m.wrinkle_m);
    let z = (t + (bump + extra) / norm(d)).max(T_MIN_Z);
    let shade = 0.4 + 0.6 * (-dot(n, LIGHT)).max(0.0);
    let color = m
        .color
        .map(|c| (c as f64 * shade).round().clamp(0.0, 255.0) as u8);
    Some(Ret {
        z,
        item: if item == usize::MAX { 0 } else { item + 1 },
        amplitude,
        color,
    })
}

const T_MIN_Z: f64 = 1e-3;

/// Renders `scene` from `rig` with the sensor faults of `fx`; `seed` drives the noise and dropouts.
pub fn render_tof(scene: &TofScene, rig: &TofRig, fx: &TofEffects, seed: u64) -> Result<TofFrame> {
    scene.validate()?;
    fx.validate()?;
    let (w, h) = (rig.camera.width(), rig.camera.height());
    let n = w
        .checked_mul(h)
        .ok_or_else(|| option("camera size", "overflows"))?;
    let ideal: Vec<Option<Ret>> = (0..n)
        .into_par_iter()
        .map(|i| trace(scene, rig, fx, (i % w) as f64, (i / w) as f64, None))
        .collect();
    let z_of = |i: usize| ideal[i].map_or(f64::INFINITY, |r| r.z);
    let out: Vec<(u16, u16, [u8; 3], u16)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let (u, v) = (i % w, i / w);
            let Some(r) = ideal[i] else {
                return (0, 0, [135, 170, 215], 0);
            };
            let mut rng = Rng::new(seed ^ (i as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
            let (mut z, mut amp) = (r.z, r.amplitude);
            if fx.flying_pixels {
                let edge = [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)]
                    .iter()
                    .any(|&(dx, dy)| {
                        let (x2, y2) = (u as i64 + dx, v as i64 + dy);
                        x2 >= 0
                            && y2 >= 0
                            && (x2 as usize) < w
                            && (y2 as usize) < h
                            && (z_of(y2 as usize * w + x2 as usize) - r.z).abs() > 0.03 * r.z
                    });
                if edge {
                    // The pixel's footprint: four sub-rays, phases mixed by amplitude (a miss returns nothing).
                    let (mut sw, mut sz) = (0.0, 0.0);
                    for (du, dv) in [(-0.3, -0.3), (0.3, -0.3), (-0.3, 0.3), (0.3, 0.3)] {
                        if let Some(s) = trace(scene, rig, fx, u as f64 + du, v as f64 + dv, None) {
                            sw += s.amplitude;
                            sz += s.amplitude * s.z;
                        }
                    }
                    if sw > 0.0 {
                        z = sz / sw;
                        amp = sw / 4.0;
                    }
                }
            }
            let ir = (amp * 20000.0).round().clamp(0.0, 65535.0) as u16;
            let range_ok = z <= fx.max_range_m;
            let valid = range_ok
                && amp >= fx.min_amplitude
                && amp < fx.saturation_amplitude
                && !rng.chance(fx.random_dropout);
            if !valid {
                return (0, ir, r.color, r.item as u16);
            }
            let s = (fx.noise_a_m + fx.noise_b_per_m * z * z)
                * (fx.reference_amplitude / amp).sqrt().clamp(0.5, 4.0);
            let zm = z + s * rng.normal();
            let mm = (zm * 1000.0).round();
            let mm = if (1.0..=65534.0).contains(&mm) {
                mm as u16
            } else {
                0
            };
            (mm, ir, r.color, r.item as u16)
        })
        .collect();
    let depth: Vec<u16> = out.iter().map(|o| o.0).collect();
    let ir: Vec<u16> = out.iter().map(|o| o.1).collect();
    let color: Vec<u8> = out.iter().flat_map(|o| o.2).collect();
    let item: Vec<u16> = out.iter().map(|o| o.3).collect();
    let people = scene
        .people
        .iter()
        .enumerate()
        .map(|(k, pl)| person_truth(scene, rig, fx, k, pl, &depth, &item))
        .collect();
    Ok(TofFrame {
        depth: Image::from_vec(w, h, depth)?,
        ir: Image::from_vec(w, h, ir)?,
        color: Image::from_vec(w, h, color)?,
        item,
        people,
    })
}

fn person_truth(
    scene: &TofScene,
    rig: &TofRig,
    fx: &TofEffects,
    k: usize,
    pl: &PersonPlacement,
    depth: &[u16],
    item: &[u16],
) -> PersonTruth {
    let (w, h) = (rig.camera.width(), rig.camera.height());
    let idx = scene
        .items
        .iter()
        .position(|it| it.kind == ItemKind::Person(k))
        .unwrap_or(usize::MAX);
    let id = (idx.wrapping_add(1)).min(u16::MAX as usize) as u16;
    let visible_px = item
        .iter()
        .zip(depth)
        .filter(|(&i, &d)| i == id && d > 0)
        .count();
    let proj = |p: Vec3| rig.camera.project(rig.to_camera(p));
    let head = proj(pl.head_top);
    let feet = proj(pl.lowest);
    let torso = proj(pl.torso);
    let head_out = head.is_none_or(|q| q[1] < 0.0);
    let legs_out = feet.is_none_or(|q| q[1] > (h - 1) as f64);
    let visibility = if head_out {
        Visibility::HeadOut
    } else if legs_out {
        Visibility::LegsOut
    } else {
        Visibility::Whole
    };
    let in_view = torso.is_some_and(|q| q[0] >= 0.0 && q[0] <= (w - 1) as f64);
    // The silhouette with nothing in front: the person alone, over the pixels its bound can cover.
    let unoccluded_px = if idx == usize::MAX {
        0
    } else {
        let (c, r) = scene.items[idx].bound;
        let cc = rig.to_camera(c);
        let (mut u0, mut u1, mut v0, mut v1) = (0usize, w, 0usize, h);
        if cc[2] > r {
            if let Some(q) = rig.camera.project(cc) {
                let rad =
                    r / (cc[2] - r) * rig.camera.intrinsics.fx.max(rig.camera.intrinsics.fy) * 1.5
                        + 2.0;
                u0 = (q[0] - rad).max(0.0) as usize;
                u1 = ((q[0] + rad).max(0.0) as usize).min(w);
                v0 = (q[1] - rad).max(0.0) as usize;
                v1 = ((q[1] + rad).max(0.0) as usize).min(h);
            }
        }
        let mut count = 0;
        for v in v0..v1 {
            for u in u0..u1 {
                if trace(
                    scene,
                    rig,
                    &TofEffects::ideal(),
                    u as f64,
                    v as f64,
                    Some(idx),
                )
                .is_some()
                {
                    count += 1;
                }
            }
        }
        count
    };
    let _ = fx;
    PersonTruth {
        placement: *pl,
        distance_m: (pl.foot[0] * pl.foot[0] + pl.foot[1] * pl.foot[1]).sqrt(),
        visibility,
        torso_camera_m: rig.to_camera(pl.torso),
        visible_px,
        unoccluded_px,
        in_view,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sunlit_camera::{Distortion, Intrinsics};

    pub(crate) fn kinect() -> CameraModel {
        CameraModel::new(
            Intrinsics::new(512, 424, 365.0, 365.0, 255.5, 211.5).unwrap(),
            Distortion {
                k1: 0.09,
                k2: -0.27,
                p1: 0.0,
                p2: 0.0,
                k3: 0.09,
            },
        )
    }

    #[test]
    fn ground_depth_is_exact_without_effects() {
        let rig = TofRig::new(kinect(), 1.0, 10f64.to_radians(), 0.0).unwrap();
        let f = render_tof(&TofScene::new(), &rig, &TofEffects::ideal(), 1).unwrap();
        let n = rig.ground_normal_camera();
        // Every pixel with depth lies on the ground: n·p + h = 0.
        let mut seen = 0;
        for v in (0..424).step_by(7) {
            for u in (0..512).step_by(7) {
                let d = f.depth.get(u, v).unwrap();
                if d == 0 {
                    continue;
                }
                let p = rig.camera.unproject(u as f64, v as f64, d as f64 / 1000.0);
                let err = dot(n, p) + 1.0;
                assert!(
                    err.abs() < 0.002 * (d as f64 / 1000.0).max(1.0),
                    "{u},{v}: {err}"
                );
                seen += 1;
            }
        }
        assert!(seen > 1500);
    }

    #[test]
    fn upside_down_rig_sees_the_ground_at_the_top() {
        let rig = TofRig::new(kinect(), 1.0, 0.2, std::f64::consts::PI).unwrap();
        let f = render_tof(&TofScene::new(), &rig, &TofEffects::ideal(), 1).unwrap();
        assert!(f.depth.get(256, 10).unwrap() > 0);
        assert_eq!(f.depth.get(256, 420).unwrap(), 0);
        let n = rig.ground_normal_camera();
        assert!(n[1] > 0.9, "{n:?}");
    }

    #[test]
    fn effects_add_noise_dropouts_and_flying_pixels() {
        let rig = TofRig::new(kinect(), 1.0, 0.05, 0.0).unwrap();
        let mut scene = TofScene::new();
        scene.add_person(body::PersonSpec::walking([0.0, 2.5], 1.75, 0.0, 1.0));
        scene.add_wall(body::WallSpec {
            center: [0.0, 5.0],
            length_m: 8.0,
            height_m: 3.0,
            yaw: 0.0,
            material: TofMaterial::new(0.6, [200, 200, 190]),
        });
        let ideal = render_tof(&scene, &rig, &TofEffects::ideal(), 3).unwrap();
        let real = render_tof(&scene, &rig, &TofEffects::default(), 3).unwrap();
        let (a, b) = (ideal.depth.as_slice(), real.depth.as_slice());
        let changed = a.iter().zip(b).filter(|(x, y)| x != y).count();
        assert!(changed > a.len() / 2, "noise everywhere: {changed}");
        // Flying pixels: depths between the person (~2.4 m) and the wall (5 m) beside the silhouette.
        let between = b
            .iter()
            .zip(&real.item)
            .filter(|(&d, _)| d > 2900 && d < 4500)
            .count();
        assert!(between > 20, "{between}");
        let none: usize = ideal.depth.as_slice().iter().filter(|&&d| d == 0).count();
        let dropped: usize = b.iter().filter(|&&d| d == 0).count();
        assert!(dropped > none + 100, "{dropped} vs {none}");
        let t = &real.people[0];
        assert!(
            t.must_find() && t.visible_px * 10 > t.unoccluded_px * 8,
            "{t:?}"
        );
        assert_eq!(
            render_tof(&scene, &rig, &TofEffects::default(), 3).unwrap(),
            real
        );
    }

    #[test]
    fn bad_scenes_and_effects_are_errors() {
        let rig = TofRig::new(kinect(), 1.0, 0.0, 0.0).unwrap();
        let mut s = TofScene::new();
        s.add(Item::new(
            ItemKind::Pole,
            vec![(
                Prim::Sphere {
                    center: [0.0, 0.0, f64::NAN],
                    radius: 1.0,
                },
                TofMaterial::new(0.5, [0; 3]),
            )],
        ));
        assert!(render_tof(&s, &rig, &TofEffects::default(), 0).is_err());
        let fx = TofEffects {
            random_dropout: 2.0,
            ..TofEffects::default()
        };
        assert!(render_tof(&TofScene::new(), &rig, &fx, 0).is_err());
        assert!(TofRig::new(kinect(), -1.0, 0.0, 0.0).is_err());
    }
}
