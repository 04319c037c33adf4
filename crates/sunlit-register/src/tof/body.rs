//! Scene items: articulated people, flat person-shaped posters, plant rows, poles, walls, clutter and robot parts.
//!
//! Body proportions follow the usual anthropometric fractions of the standing height H (shoulders 0.82 H, hips
//! 0.51 H, upper arm 0.17 H, thigh 0.245 H, ...); children keep a relatively larger head. Walking swings the legs
//! ±26° at full stride with the knee of the swinging leg bent, and the arms against the legs.

use sunlit_camera::Vec3;

use super::{Item, ItemKind, PersonPlacement, Prim, Rng, TofMaterial};
use crate::synth::{add, scale};

/// Albedo and colour of a person's head hair, skin, top and bottom clothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outfit {
    /// Head hair.
    pub hair: TofMaterial,
    /// Face, neck and hands.
    pub skin: TofMaterial,
    /// Torso and arms (and the coat).
    pub top: TofMaterial,
    /// Pelvis and legs.
    pub bottom: TofMaterial,
}

impl Default for Outfit {
    fn default() -> Self {
        Self {
            hair: TofMaterial::new(0.15, [60, 45, 30]),
            skin: TofMaterial::new(0.45, [205, 160, 130]),
            top: TofMaterial::cloth(0.45, [60, 90, 160], 0.004),
            bottom: TofMaterial::cloth(0.35, [50, 50, 60], 0.003),
        }
    }
}

impl Outfit {
    /// Random colours and IR albedos, dark ones included (black hair 0.04, dark clothes 0.05).
    pub fn random(rng: &mut Rng) -> Self {
        let mut c =
            |lo: f64, hi: f64| -> [u8; 3] { [0; 3].map(|_| (rng.range(lo, hi) * 255.0) as u8) };
        let (hc, tc, bc) = (c(0.05, 0.6), c(0.05, 0.95), c(0.05, 0.7));
        Self {
            hair: TofMaterial::new(rng.range(0.04, 0.35), hc),
            skin: TofMaterial::new(rng.range(0.25, 0.55), [205, 160, 130]),
            top: TofMaterial::cloth(rng.range(0.05, 0.8), tc, rng.range(0.002, 0.012)),
            bottom: TofMaterial::cloth(rng.range(0.05, 0.6), bc, rng.range(0.002, 0.008)),
        }
    }
}

/// How to build one person.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PersonSpec {
    /// World `[x, z]` of the point between the feet.
    pub foot: [f64; 2],
    /// Standing height (metres, 0.8–2.1).
    pub height_m: f64,
    /// Direction faced, radians about the vertical: 0 = away from the camera (+z), π/2 = towards +x.
    pub heading_rad: f64,
    /// Gait phase (radians).
    pub phase_rad: f64,
    /// 0 = standing still, 1 = full walking stride.
    pub stride: f64,
    /// Carries a crate in front with both hands.
    pub carrying: bool,
    /// A long loose coat (a skirt of cloth over the thighs, a wider torso).
    pub coat: bool,
    /// Materials of hair, skin and clothes.
    pub outfit: Outfit,
}

impl PersonSpec {
    /// An adult walking with default clothes.
    pub fn walking(foot: [f64; 2], height_m: f64, heading_rad: f64, phase_rad: f64) -> Self {
        Self {
            foot,
            height_m,
            heading_rad,
            phase_rad,
            stride: 1.0,
            carrying: false,
            coat: false,
            outfit: Outfit::default(),
        }
    }
}

/// A local body frame: right, up, forward of a person standing at `foot`.
struct Frame {
    foot: Vec3,
    right: Vec3,
    fwd: Vec3,
}

impl Frame {
    fn new(foot: [f64; 2], heading: f64) -> Self {
        let (s, c) = heading.sin_cos();
        Self {
            foot: [foot[0], 0.0, foot[1]],
            right: [c, 0.0, -s],
            fwd: [s, 0.0, c],
        }
    }
    /// World point `r` right, `u` up, `f` forward of the foot point.
    fn at(&self, r: f64, u: f64, f: f64) -> Vec3 {
        add(
            add(self.foot, scale(self.right, r)),
            add([0.0, -u, 0.0], scale(self.fwd, f)),
        )
    }
}

/// The parts of a person and their ground truth.
pub fn person(spec: &PersonSpec) -> (Vec<(Prim, TofMaterial)>, PersonPlacement) {
    let h = spec.height_m;
    let s = h / 1.75;
    // Children's heads are relatively larger.
    let sh = if h < 1.4 { s.powf(0.45) } else { s };
    let fr = Frame::new(spec.foot, spec.heading_rad);
    let st = spec.stride.clamp(0.0, 1.0);
    let ph = spec.phase_rad;
    let o = &spec.outfit;
    let mut parts: Vec<(Prim, Cover)> = Vec::new();

    // Legs in the sagittal plane: angle from vertical, forward positive.
    let (thigh, shin) = (0.245 * h, 0.246 * h);
    let hip_u = 0.51 * h;
    let mut legs = Vec::new();
    for (side, sign) in [(-1.0, 1.0), (1.0, -1.0)] {
        let theta = sign * 0.45 * st * ph.sin();
        let knee_bend = st * (0.12 + 0.6 * (sign * ph.cos()).max(0.0));
        let hip = (side * 0.09 * s, hip_u, 0.0);
        let knee = (
            hip.0,
            hip.1 - thigh * theta.cos(),
            hip.2 + thigh * theta.sin(),
        );
        let a2 = theta - knee_bend;
        let ankle = (knee.0, knee.1 - shin * a2.cos(), knee.2 + shin * a2.sin());
        legs.push((hip, knee, ankle));
    }
    // The lower ankle touches the ground (ankle height 0.039 H): everything shifts down by the difference.
    let ankle_h = 0.039 * h;
    let low = legs.iter().map(|l| l.2 .1).fold(f64::INFINITY, f64::min);
    let dz = low - ankle_h;
    let u = |v: f64| v - dz;

    let cloth_leg = if spec.coat { 1.25 } else { 1.0 };
    for &(hip, knee, ankle) in &legs {
        let p_hip = fr.at(hip.0, u(hip.1), hip.2);
        let p_knee = fr.at(knee.0, u(knee.1), knee.2);
        let p_ankle = fr.at(ankle.0, u(ankle.1), ankle.2);
        parts.push((
            Prim::Capsule {
                a: p_hip,
                b: p_knee,
                radius: 0.072 * s * cloth_leg,
            },
            Cover::Bottom,
        ));
        parts.push((
            Prim::Capsule {
                a: p_knee,
                b: p_ankle,
                radius: 0.052 * s * cloth_leg,
            },
            Cover::Bottom,
        ));
        // Foot: heel to toe along the heading.
        let toe = fr.at(ankle.0, u(ankle.1) - 0.6 * ankle_h, ankle.2 + 0.14 * s);
        parts.push((
            Prim::Capsule {
                a: fr.at(ankle.0, u(ankle.1) - 0.6 * ankle_h, ankle.2 - 0.03 * s),
                b: toe,
                radius: 0.035 * s,
            },
            Cover::Shoe,
        ));
    }
    // Pelvis, torso, neck, head, hair.
    let pelvis_u = u(0.53 * h);
    parts.push((
        Prim::Ellipsoid {
            center: fr.at(0.0, pelvis_u, 0.0),
            radii: [0.165 * s, 0.075 * h, 0.11 * s],
            yaw: spec.heading_rad,
        },
        Cover::Bottom,
    ));
    let coat = if spec.coat { 1.12 } else { 1.0 };
    parts.push((
        Prim::Ellipsoid {
            center: fr.at(0.0, u(0.69 * h), 0.0),
            radii: [0.165 * s * coat, 0.15 * h, 0.105 * s * coat],
            yaw: spec.heading_rad,
        },
        Cover::Top,
    ));
    if spec.coat {
        parts.push((
            Prim::Capsule {
                a: fr.at(0.0, u(0.55 * h), 0.0),
                b: fr.at(0.0, u(0.33 * h), -0.02 * s),
                radius: 0.19 * s,
            },
            Cover::Top,
        ));
    }
    let head_c = h - 0.115 * sh;
    let shoulder_u = 0.818 * h;
    parts.push((
        Prim::Capsule {
            a: fr.at(0.0, u(shoulder_u - 0.02 * h), 0.0),
            b: fr.at(0.0, u(head_c - 0.06 * sh), 0.0),
            radius: 0.05 * s.max(sh * 0.9),
        },
        Cover::Skin,
    ));
    parts.push((
        Prim::Ellipsoid {
            center: fr.at(0.0, u(head_c), 0.012 * sh),
            radii: [0.078 * sh, 0.112 * sh, 0.095 * sh],
            yaw: spec.heading_rad,
        },
        Cover::Skin,
    ));
    parts.push((
        Prim::Ellipsoid {
            center: fr.at(0.0, u(head_c + 0.022 * sh), -0.012 * sh),
            radii: [0.083 * sh, 0.098 * sh, 0.1 * sh],
            yaw: spec.heading_rad,
        },
        Cover::Hair,
    ));
    // Arms: swing against the legs, or forward to a crate.
    let (upper, fore) = (0.172 * h, 0.157 * h);
    let mut hands = Vec::new();
    for (side, sign) in [(-1.0, -1.0), (1.0, 1.0)] {
        let (a1, a2) = if spec.carrying {
            (0.35, 1.45)
        } else {
            let a = sign * 0.38 * st * ph.sin();
            (a, a + 0.2 + 0.25 * st)
        };
        let sh_p = (side * 0.19 * s, shoulder_u - 0.015 * h, 0.0);
        let spread = if spec.carrying { 0.02 } else { 0.035 };
        let elbow = (
            sh_p.0 + side * spread * s,
            sh_p.1 - upper * a1.cos(),
            upper * a1.sin(),
        );
        let wrist = (
            elbow.0 + side * 0.01 * s,
            elbow.1 - fore * a2.cos(),
            elbow.2 + fore * a2.sin(),
        );
        let p = [sh_p, elbow, wrist].map(|q| fr.at(q.0, u(q.1), q.2));
        parts.push((
            Prim::Capsule {
                a: p[0],
                b: p[1],
                radius: 0.047 * s * coat,
            },
            Cover::Top,
        ));
        parts.push((
            Prim::Capsule {
                a: p[1],
                b: p[2],
                radius: 0.038 * s * coat,
            },
            Cover::Top,
        ));
        let hand = fr.at(
            wrist.0,
            u(wrist.1) - 0.04 * s * a2.cos(),
            wrist.2 + 0.04 * s * a2.sin(),
        );
        parts.push((
            Prim::Sphere {
                center: hand,
                radius: 0.045 * s,
            },
            Cover::Skin,
        ));
        hands.push((wrist, hand));
    }
    if spec.carrying {
        let (w0, w1) = (hands[0].0, hands[1].0);
        let cu = u((w0.1 + w1.1) / 2.0) + 0.02;
        let cf = (w0.2 + w1.2) / 2.0;
        parts.push((
            Prim::Box {
                center: fr.at(0.0, cu, cf),
                half: [0.2 * s.max(0.8), 0.13, 0.16],
                yaw: spec.heading_rad,
            },
            Cover::Crate,
        ));
    }
    let crate_mat = TofMaterial::new(0.5, [190, 120, 40]);
    let shoe = TofMaterial::new(0.1, [40, 30, 25]);
    let parts: Vec<(Prim, TofMaterial)> = parts
        .into_iter()
        .map(|(p, k)| {
            let m = match k {
                Cover::Hair => o.hair,
                Cover::Skin => o.skin,
                Cover::Top => o.top,
                Cover::Bottom => o.bottom,
                Cover::Shoe => shoe,
                Cover::Crate => crate_mat,
            };
            (p, m)
        })
        .collect();
    let top_u = u(head_c + 0.022 * sh) + 0.098 * sh; // the hair is the top
    let placement = PersonPlacement {
        foot: spec.foot,
        height_m: top_u,
        head_top: fr.at(0.0, top_u, 0.012 * sh),
        lowest: fr.at(0.0, 0.0, 0.0),
        torso: fr.at(0.0, u(0.66 * h), 0.0),
        child: h < 1.4,
        carrying: spec.carrying,
        touching: false,
    };
    (parts, placement)
}

#[derive(Clone, Copy)]
enum Cover {
    Hair,
    Skin,
    Top,
    Bottom,
    Shoe,
    Crate,
}

/// A flat person-shaped board (a cut-out or a poster), 6 mm thick, standing at `foot` facing `heading_rad`,
/// `lift_m` above the ground (0 for a free-standing cut-out, more for a poster hung on a wall).
pub fn poster(
    foot: [f64; 2],
    height_m: f64,
    heading_rad: f64,
    lift_m: f64,
    material: TofMaterial,
) -> Item {
    let h = height_m;
    let s = h / 1.75;
    let fr = Frame::new(foot, heading_rad);
    let t = 0.003;
    let e = |r: f64, u: f64, rx: f64, ry: f64| Prim::Ellipsoid {
        center: fr.at(r, u + lift_m, 0.0),
        radii: [rx, ry, t],
        yaw: heading_rad,
    };
    let parts = vec![
        e(0.0, h - 0.115 * s, 0.08 * s, 0.115 * s),
        e(0.0, 0.81 * h, 0.05 * s, 0.06 * s),
        e(0.0, 0.68 * h, 0.18 * s, 0.16 * h),
        e(0.0, 0.53 * h, 0.17 * s, 0.08 * h),
        e(-0.23 * s, 0.63 * h, 0.05 * s, 0.17 * h),
        e(0.23 * s, 0.63 * h, 0.05 * s, 0.17 * h),
        e(-0.09 * s, 0.26 * h, 0.07 * s, 0.25 * h),
        e(0.09 * s, 0.26 * h, 0.07 * s, 0.25 * h),
    ];
    Item::new(
        ItemKind::Poster,
        parts.into_iter().map(|p| (p, material)).collect(),
    )
}

/// A row of plants (leaf clusters on stems) from `from` to `to` on the ground, `height_m` tall, `depth_m` thick;
/// one item per 0.8 m so rays only test the leaves near them.
pub fn plant_row(
    from: [f64; 2],
    to: [f64; 2],
    height_m: f64,
    depth_m: f64,
    rng: &mut Rng,
) -> Vec<Item> {
    let (dx, dz) = (to[0] - from[0], to[1] - from[1]);
    let len = (dx * dx + dz * dz).sqrt().max(1e-3);
    let (ax, az) = (dx / len, dz / len);
    let (nx, nz) = (-az, ax);
    let segments = (len / 0.8).ceil() as usize;
    let seg = len / segments as f64;
    let mut items = Vec::with_capacity(segments);
    for s in 0..segments {
        let mut parts = Vec::new();
        let leaves = (seg * 70.0 * height_m.max(0.3) * depth_m.max(0.2) / 0.6).ceil() as usize;
        for _ in 0..leaves {
            let a = s as f64 * seg + rng.range(0.0, seg);
            let across = rng.range(-0.5, 0.5) * depth_m;
            let r = rng.range(0.04, 0.11);
            // Denser near the top, as leaves hanging from a top wire.
            let up = rng.range(0.1, 1.0).powf(0.6) * (height_m - r).max(r);
            let albedo = rng.range(0.3, 0.65);
            let g = rng.range(90.0, 170.0) as u8;
            parts.push((
                Prim::Sphere {
                    center: [
                        from[0] + ax * a + nx * across,
                        -up,
                        from[1] + az * a + nz * across,
                    ],
                    radius: r,
                },
                TofMaterial::cloth(albedo, [40, g, 35], 0.006),
            ));
        }
        for k in 0..2 {
            let a = s as f64 * seg + (k as f64 + 0.5) * seg / 2.0;
            parts.push((
                Prim::Cylinder {
                    base: [from[0] + ax * a, 0.0, from[1] + az * a],
                    height: height_m * 0.9,
                    radius: 0.015,
                },
                TofMaterial::new(0.35, [70, 90, 40]),
            ));
        }
        items.push(Item::new(ItemKind::Plant, parts));
    }
    items
}

/// A thin upright pole.
pub fn pole(at: [f64; 2], height_m: f64, radius_m: f64, material: TofMaterial) -> Item {
    Item::new(
        ItemKind::Pole,
        vec![(
            Prim::Cylinder {
                base: [at[0], 0.0, at[1]],
                height: height_m,
                radius: radius_m,
            },
            material,
        )],
    )
}

/// A box standing on the ground (a crate, a bin, a pallet of boxes).
pub fn clutter(at: [f64; 2], size: Vec3, yaw: f64, material: TofMaterial) -> Item {
    Item::new(
        ItemKind::Clutter,
        vec![(
            Prim::Box {
                center: [at[0], -size[1] / 2.0, at[1]],
                half: scale(size, 0.5),
                yaw,
            },
            material,
        )],
    )
}

/// A wall: its ground centre line, length, height and turn (0 = facing the camera, across the view).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallSpec {
    /// World ground position `[x, z]` of the middle of the wall's base, metres.
    pub center: [f64; 2],
    /// Length along the ground, metres.
    pub length_m: f64,
    /// Height above the ground, metres.
    pub height_m: f64,
    /// Turn about the vertical axis, radians (0 = across the view, facing the camera).
    pub yaw: f64,
    /// The wall's surface.
    pub material: TofMaterial,
}

/// A 0.1 m thick wall and its face towards the origin (point, unit normal) for multipath.
pub fn wall(w: &WallSpec) -> (Item, (Vec3, Vec3)) {
    let half = [w.length_m / 2.0, w.height_m / 2.0, 0.05];
    let c = [w.center[0], -w.height_m / 2.0, w.center[1]];
    let (s, co) = w.yaw.sin_cos();
    // The box's local z axis in the world (see `Prim::Box`): (sin yaw, 0, cos yaw).
    let mut n = [s, 0.0, co];
    if n[0] * c[0] + n[2] * c[2] > 0.0 {
        n = scale(n, -1.0);
    }
    let face = add(c, scale(n, 0.05));
    (
        Item::new(
            ItemKind::Wall,
            vec![(
                Prim::Box {
                    center: c,
                    half,
                    yaw: w.yaw,
                },
                w.material,
            )],
        ),
        ([face[0], 0.0, face[2]], n),
    )
}

/// A part of the robot in front of the lens: a box whose near face is `range_m` ahead of the camera, seen at
/// camera-frame direction `(x, y)` (normalised image coordinates), `size` metres. `to_world` maps camera-frame
/// points into the world (see [`super::TofRig::to_world`]).
pub fn robot_part(
    dir: [f64; 2],
    range_m: f64,
    size: Vec3,
    to_world: impl Fn(Vec3) -> Vec3,
) -> Item {
    let c = to_world([dir[0] * range_m, dir[1] * range_m, range_m + size[2] / 2.0]);
    Item::new(
        ItemKind::Robot,
        vec![(
            Prim::Box {
                center: c,
                half: scale(size, 0.5),
                yaw: 0.0,
            },
            TofMaterial::new(0.7, [230, 230, 230]),
        )],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bodies_stand_on_the_ground_at_their_height() {
        for (h, st, ph) in [
            (1.75, 0.0, 0.0),
            (1.9, 1.0, 1.3),
            (1.0, 1.0, 4.0),
            (1.6, 0.5, 2.0),
        ] {
            let mut spec = PersonSpec::walking([0.5, 3.0], h, 0.7, ph);
            spec.stride = st;
            let (parts, pl) = person(&spec);
            // Exact vertical extremes (y grows downwards); no boxes without a crate.
            let (mut top, mut low) = (f64::INFINITY, f64::NEG_INFINITY);
            for (p, _) in &parts {
                let (a, b) = match *p {
                    Prim::Capsule { a, b, radius } => {
                        (a[1].min(b[1]) - radius, a[1].max(b[1]) + radius)
                    }
                    Prim::Sphere { center, radius } => (center[1] - radius, center[1] + radius),
                    Prim::Ellipsoid { center, radii, .. } => {
                        (center[1] - radii[1], center[1] + radii[1])
                    }
                    _ => panic!("unexpected {p:?}"),
                };
                top = top.min(a);
                low = low.max(b);
            }
            assert!(low.abs() < 0.03, "{h} {st}: lowest {low}");
            assert!(
                (pl.height_m - h).abs() < 0.06 * h,
                "{h} {st}: {}",
                pl.height_m
            );
            assert!((-top - pl.height_m).abs() < 1e-9, "{top} {}", pl.height_m);
            assert_eq!(pl.child, h < 1.4);
        }
    }
}
