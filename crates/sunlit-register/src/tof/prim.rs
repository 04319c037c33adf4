//! Ray–primitive intersections for the ToF scenes: spheres, yawed ellipsoids, capsules around any segment, yawed
//! boxes and upright cylinders. World axes as [`crate::synth`]: x right, y down, z forward; the ground is `y = 0`.

use sunlit_camera::Vec3;

use crate::synth::{add, dot, hit_box, hit_segment_capsule, norm, scale, sub, T_MIN};

/// One solid of a scene item.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Prim {
    /// A ball.
    Sphere {
        /// Centre, world metres.
        center: Vec3,
        /// Radius, metres.
        radius: f64,
    },
    /// Semi-axes `radii` along x, y, z of the item after turning by `yaw` radians about the vertical.
    Ellipsoid {
        /// Centre, world metres.
        center: Vec3,
        /// Semi-axes along the ellipsoid's own x, y, z, metres.
        radii: Vec3,
        /// Turn about the vertical axis, radians.
        yaw: f64,
    },
    /// All points within `radius` of the segment `a`–`b`.
    Capsule {
        /// One end of the axis, world metres.
        a: Vec3,
        /// The other end of the axis, world metres.
        b: Vec3,
        /// Radius, metres.
        radius: f64,
    },
    /// Half side lengths `half` before turning by `yaw` about the vertical.
    Box {
        /// Centre, world metres.
        center: Vec3,
        /// Half side lengths along the box's own x, y, z, metres.
        half: Vec3,
        /// Turn about the vertical axis, radians.
        yaw: f64,
    },
    /// An upright cylinder standing on `base`, `height` tall, with flat caps.
    Cylinder {
        /// Centre of the bottom cap, world metres.
        base: Vec3,
        /// Height, metres (upwards, −y).
        height: f64,
        /// Radius, metres.
        radius: f64,
    },
}

fn yaw_local(yaw: f64) -> (impl Fn(Vec3) -> Vec3, impl Fn(Vec3) -> Vec3) {
    let (s, c) = yaw.sin_cos();
    (
        move |v: Vec3| [c * v[0] - s * v[2], v[1], s * v[0] + c * v[2]],
        move |v: Vec3| [c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]],
    )
}

/// Smallest `t > T_MIN` of `|o + t d - c|² = r²`, `None` when the ray misses or starts inside.
fn sphere_t(o: Vec3, d: Vec3, c: Vec3, r: f64) -> Option<f64> {
    let oc = sub(o, c);
    let a = dot(d, d);
    let b = dot(oc, d);
    let q = dot(oc, oc) - r * r;
    let h = b * b - a * q;
    if h < 0.0 || q < 0.0 {
        return None;
    }
    let t = (-b - h.sqrt()) / a;
    (t > T_MIN).then_some(t)
}

fn unit(v: Vec3) -> Vec3 {
    let l = norm(v);
    if l > 0.0 {
        scale(v, 1.0 / l)
    } else {
        [0.0, -1.0, 0.0]
    }
}

impl Prim {
    /// The nearest front hit along `o + t d` and the outward unit normal there.
    pub fn hit(&self, o: Vec3, d: Vec3) -> Option<(f64, Vec3)> {
        match *self {
            Prim::Sphere { center, radius } => {
                let t = sphere_t(o, d, center, radius)?;
                Some((t, unit(sub(add(o, scale(d, t)), center))))
            }
            Prim::Ellipsoid { center, radii, yaw } => {
                let (to_local, to_world) = yaw_local(yaw);
                let lo = to_local(sub(o, center));
                let ld = to_local(d);
                let so = [lo[0] / radii[0], lo[1] / radii[1], lo[2] / radii[2]];
                let sd = [ld[0] / radii[0], ld[1] / radii[1], ld[2] / radii[2]];
                let t = sphere_t(so, sd, [0.0; 3], 1.0)?;
                let p = add(so, scale(sd, t));
                let n = [p[0] / radii[0], p[1] / radii[1], p[2] / radii[2]];
                Some((t, unit(to_world(n))))
            }
            Prim::Capsule { a, b, radius } => hit_segment_capsule(o, d, a, b, radius),
            Prim::Box { center, half, yaw } => hit_box(o, d, center, half, yaw),
            Prim::Cylinder {
                base,
                height,
                radius,
            } => hit_cylinder(o, d, base, height, radius),
        }
    }

    /// A sphere holding the whole primitive (for culling).
    pub fn bound(&self) -> (Vec3, f64) {
        match *self {
            Prim::Sphere { center, radius } => (center, radius),
            Prim::Ellipsoid { center, radii, .. } => (center, radii[0].max(radii[1]).max(radii[2])),
            Prim::Capsule { a, b, radius } => {
                (scale(add(a, b), 0.5), norm(sub(b, a)) / 2.0 + radius)
            }
            Prim::Box { center, half, .. } => (center, norm(half)),
            Prim::Cylinder {
                base,
                height,
                radius,
            } => (
                add(base, [0.0, -height / 2.0, 0.0]),
                (radius * radius + height * height / 4.0).sqrt(),
            ),
        }
    }

    /// Finite values and positive sizes.
    pub fn is_valid(&self) -> bool {
        let f = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match *self {
            Prim::Sphere { center, radius } => f(&center) && radius.is_finite() && radius > 0.0,
            Prim::Ellipsoid { center, radii, yaw } => {
                f(&center) && yaw.is_finite() && radii.iter().all(|r| r.is_finite() && *r > 0.0)
            }
            Prim::Capsule { a, b, radius } => f(&a) && f(&b) && radius.is_finite() && radius > 0.0,
            Prim::Box { center, half, yaw } => {
                f(&center) && yaw.is_finite() && half.iter().all(|h| h.is_finite() && *h > 0.0)
            }
            Prim::Cylinder {
                base,
                height,
                radius,
            } => {
                f(&base) && height.is_finite() && height > 0.0 && radius.is_finite() && radius > 0.0
            }
        }
    }
}

/// Does the ray pass within `r` of `c` in front of `o` (a culling test)?
pub(crate) fn ray_meets_sphere(o: Vec3, d: Vec3, c: Vec3, r: f64) -> bool {
    let oc = sub(c, o);
    let dd = dot(d, d);
    let along = dot(oc, d);
    let far_side = dot(oc, oc) - r * r;
    if along < 0.0 && far_side > 0.0 {
        return false;
    }
    // Squared distance from the centre to the ray line.
    dot(oc, oc) - along * along / dd <= r * r
}

fn hit_cylinder(o: Vec3, d: Vec3, base: Vec3, height: f64, r: f64) -> Option<(f64, Vec3)> {
    // Side: the circle in x, z.
    let (ox, oz) = (o[0] - base[0], o[2] - base[2]);
    let a = d[0] * d[0] + d[2] * d[2];
    let top = base[1] - height; // y grows downwards
    let mut best: Option<(f64, Vec3)> = None;
    if a > 1e-15 {
        let b = ox * d[0] + oz * d[2];
        let c = ox * ox + oz * oz - r * r;
        let h = b * b - a * c;
        if h >= 0.0 && c > 0.0 {
            let t = (-b - h.sqrt()) / a;
            let y = o[1] + t * d[1];
            if t > T_MIN && y <= base[1] && y >= top {
                let p = add(o, scale(d, t));
                best = Some((t, unit([p[0] - base[0], 0.0, p[2] - base[2]])));
            }
        }
    }
    // Caps.
    if d[1].abs() > 1e-15 {
        for (y, n) in [(top, [0.0, -1.0, 0.0]), (base[1], [0.0, 1.0, 0.0])] {
            let t = (y - o[1]) / d[1];
            if t > T_MIN && best.is_none_or(|(bt, _)| t < bt) {
                let p = add(o, scale(d, t));
                let (dx, dz) = (p[0] - base[0], p[2] - base[2]);
                if dx * dx + dz * dz <= r * r && dot(n, d) < 0.0 {
                    best = Some((t, n));
                }
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn each_primitive_is_hit_where_expected() {
        let o = [0.0, -1.0, 0.0];
        let fwd = [0.0, 0.0, 1.0];
        let s = Prim::Sphere {
            center: [0.0, -1.0, 3.0],
            radius: 0.5,
        };
        assert!((s.hit(o, fwd).unwrap().0 - 2.5).abs() < 1e-12);
        let e = Prim::Ellipsoid {
            center: [0.0, -1.0, 3.0],
            radii: [0.2, 0.3, 0.1],
            yaw: 0.0,
        };
        let (t, n) = e.hit(o, fwd).unwrap();
        assert!((t - 2.9).abs() < 1e-12 && (n[2] + 1.0).abs() < 1e-12);
        // Turned a quarter: the long x axis now lies along z.
        let e = Prim::Ellipsoid {
            center: [0.0, -1.0, 3.0],
            radii: [0.2, 0.3, 0.1],
            yaw: std::f64::consts::FRAC_PI_2,
        };
        assert!((e.hit(o, fwd).unwrap().0 - 2.8).abs() < 1e-9);
        let c = Prim::Capsule {
            a: [-1.0, -1.0, 2.0],
            b: [1.0, -1.0, 2.0],
            radius: 0.1,
        };
        assert!((c.hit(o, fwd).unwrap().0 - 1.9).abs() < 1e-12);
        let cy = Prim::Cylinder {
            base: [0.0, 0.0, 4.0],
            height: 2.0,
            radius: 0.2,
        };
        assert!((cy.hit(o, fwd).unwrap().0 - 3.8).abs() < 1e-12);
        // Over the top of a 0.5 m cylinder: miss; from above: its top cap.
        let low = Prim::Cylinder {
            base: [0.0, 0.0, 4.0],
            height: 0.5,
            radius: 0.2,
        };
        assert!(low.hit(o, fwd).is_none());
        let (t, n) = low.hit([0.0, -3.0, 4.0], [0.0, 1.0, 0.0]).unwrap();
        assert!((t - 2.5).abs() < 1e-12 && n == [0.0, -1.0, 0.0]);
        assert!(!Prim::Sphere {
            center: [0.0; 3],
            radius: f64::NAN
        }
        .is_valid());
    }

    proptest! {
        #[test]
        fn hits_lie_on_the_surface_and_inside_the_bound(cx in -1.0..1.0f64, cz in 2.0..6.0f64, r in 0.05..0.6f64,
                                                       dx in -0.4..0.4f64, dy in -0.4..0.4f64, yaw in -3.0..3.0f64) {
            let o = [0.0, -1.0, 0.0];
            let d = [dx, dy, 1.0];
            let prims = [
                Prim::Sphere { center: [cx, -1.0, cz], radius: r },
                Prim::Ellipsoid { center: [cx, -1.0, cz], radii: [r, 1.5 * r, 0.5 * r], yaw },
                Prim::Capsule { a: [cx - r, -1.5, cz], b: [cx + r, -0.5, cz + r], radius: 0.5 * r },
                Prim::Box { center: [cx, -1.0, cz], half: [r, 0.5 * r, 0.7 * r], yaw },
                Prim::Cylinder { base: [cx, 0.0, cz], height: 1.5, radius: r },
            ];
            for p in prims {
                let (c, br) = p.bound();
                if let Some((t, n)) = p.hit(o, d) {
                    let q = add(o, scale(d, t));
                    prop_assert!(norm(sub(q, c)) <= br + 1e-9, "{p:?}");
                    prop_assert!((norm(n) - 1.0).abs() < 1e-9);
                    prop_assert!(dot(n, d) <= 1e-9, "normal faces the ray: {p:?}");
                    prop_assert!(ray_meets_sphere(o, d, c, br));
                }
            }
        }
    }
}
