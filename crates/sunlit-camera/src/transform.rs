use crate::error::invalid;
use crate::{Mat3, Result, Vec3};

/// A rigid transform `p_a = R p_b + t` named `a_from_b` at its use sites.
///
/// ```
/// use sunlit_camera::RigidTransform;
/// let color_from_depth = RigidTransform::from_translation([-0.052, 0.0, 0.0]);
/// let p = color_from_depth.apply([0.0, 0.0, 2.0]);
/// assert_eq!(p, [-0.052, 0.0, 2.0]);
/// assert_eq!(color_from_depth.inverse().apply(p), [0.0, 0.0, 2.0]);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidTransform {
    rotation: Mat3,
    translation: Vec3,
}

impl Default for RigidTransform {
    fn default() -> Self {
        Self::identity()
    }
}

impl RigidTransform {
    /// The transform that leaves every point where it is.
    pub const fn identity() -> Self {
        Self {
            rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            translation: [0.0; 3],
        }
    }

    /// A pure translation.
    pub const fn from_translation(t: Vec3) -> Self {
        let mut s = Self::identity();
        s.translation = t;
        s
    }

    /// Validates that `rotation` is orthonormal with determinant +1 (to 1e-4) and all values are finite.
    /// `field` names the source for the error message.
    pub fn new(rotation: Mat3, translation: Vec3, field: &str) -> Result<Self> {
        if rotation
            .iter()
            .flatten()
            .chain(translation.iter())
            .any(|v| !v.is_finite())
        {
            return Err(invalid(field, "non-finite value"));
        }
        let rt_r = mat_mul(&transpose(&rotation), &rotation);
        for (i, row) in rt_r.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                let want = if i == j { 1.0 } else { 0.0 };
                if (v - want).abs() > 1e-4 {
                    return Err(invalid(
                        field,
                        format!("rotation is not orthonormal (R^T R[{i}][{j}] = {v:.6})"),
                    ));
                }
            }
        }
        let det = det3(&rotation);
        if (det - 1.0).abs() > 1e-4 {
            return Err(invalid(
                field,
                format!("rotation has determinant {det:.6}, expected +1"),
            ));
        }
        Ok(Self {
            rotation,
            translation,
        })
    }

    /// Rotation from a Rodrigues vector (axis * angle in radians).
    pub fn from_rodrigues(r: Vec3, translation: Vec3) -> Self {
        Self {
            rotation: rodrigues(r),
            translation,
        }
    }

    /// `R`, row-major, orthonormal with determinant +1.
    pub fn rotation(&self) -> &Mat3 {
        &self.rotation
    }
    /// `t`, in metres in every Sunlit rig.
    pub fn translation(&self) -> &Vec3 {
        &self.translation
    }

    /// `R p + t`.
    #[inline]
    pub fn apply(&self, p: Vec3) -> Vec3 {
        let r = &self.rotation;
        [
            r[0][0] * p[0] + r[0][1] * p[1] + r[0][2] * p[2] + self.translation[0],
            r[1][0] * p[0] + r[1][1] * p[1] + r[1][2] * p[2] + self.translation[1],
            r[2][0] * p[0] + r[2][1] * p[1] + r[2][2] * p[2] + self.translation[2],
        ]
    }

    /// `R v` (directions do not translate).
    pub fn rotate(&self, v: Vec3) -> Vec3 {
        let r = &self.rotation;
        [
            r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
            r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
            r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
        ]
    }

    /// `b_from_a` from `a_from_b`.
    pub fn inverse(&self) -> Self {
        let rt = transpose(&self.rotation);
        let t = &self.translation;
        let ti = [
            -(rt[0][0] * t[0] + rt[0][1] * t[1] + rt[0][2] * t[2]),
            -(rt[1][0] * t[0] + rt[1][1] * t[1] + rt[1][2] * t[2]),
            -(rt[2][0] * t[0] + rt[2][1] * t[1] + rt[2][2] * t[2]),
        ];
        Self {
            rotation: rt,
            translation: ti,
        }
    }

    /// `a_from_c = self (a_from_b) ∘ b_from_c`.
    pub fn then(&self, b_from_c: &RigidTransform) -> Self {
        let rotation = mat_mul(&self.rotation, &b_from_c.rotation);
        let translation = self.apply(b_from_c.translation);
        Self {
            rotation,
            translation,
        }
    }

    /// The paper's relative extrinsics: from world-to-camera poses of both cameras,
    /// `R_r = R_c R_d⁻¹`, `T_r = T_c − R_r T_d`, i.e. `color_from_depth = color_from_world ∘ (depth_from_world)⁻¹`.
    pub fn relative(color_from_world: &RigidTransform, depth_from_world: &RigidTransform) -> Self {
        color_from_world.then(&depth_from_world.inverse())
    }
}

pub(crate) fn transpose(m: &Mat3) -> Mat3 {
    [
        [m[0][0], m[1][0], m[2][0]],
        [m[0][1], m[1][1], m[2][1]],
        [m[0][2], m[1][2], m[2][2]],
    ]
}

pub(crate) fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

pub(crate) fn det3(m: &Mat3) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// Rotation matrix of a Rodrigues vector.
pub(crate) fn rodrigues(r: Vec3) -> Mat3 {
    let theta = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    if theta < 1e-12 {
        return RigidTransform::identity().rotation;
    }
    let k = [r[0] / theta, r[1] / theta, r[2] / theta];
    let (s, c) = theta.sin_cos();
    let v = 1.0 - c;
    [
        [
            c + k[0] * k[0] * v,
            k[0] * k[1] * v - k[2] * s,
            k[0] * k[2] * v + k[1] * s,
        ],
        [
            k[1] * k[0] * v + k[2] * s,
            c + k[1] * k[1] * v,
            k[1] * k[2] * v - k[0] * s,
        ],
        [
            k[2] * k[0] * v - k[1] * s,
            k[2] * k[1] * v + k[0] * s,
            c + k[2] * k[2] * v,
        ],
    ]
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn rejects_non_orthonormal_and_nan() {
        let r = [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(RigidTransform::new(r, [0.0; 3], "calib_pose.yaml: rotation").is_err());
        let mirror = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let e = RigidTransform::new(mirror, [0.0; 3], "R").unwrap_err();
        assert!(e.to_string().contains("determinant"), "{e}");
        let e = RigidTransform::new(
            RigidTransform::identity().rotation,
            [f64::NAN, 0.0, 0.0],
            "T",
        )
        .unwrap_err();
        assert!(e.to_string().contains("`T`"), "{e}");
    }

    #[test]
    fn relative_matches_paper_formula() {
        let c = RigidTransform::from_rodrigues([0.1, -0.2, 0.05], [0.3, 0.1, -0.2]);
        let d = RigidTransform::from_rodrigues([-0.05, 0.1, 0.0], [0.25, 0.1, -0.2]);
        let rel = RigidTransform::relative(&c, &d);
        // R_r = R_c R_d^T, T_r = T_c - R_r T_d
        let rr = mat_mul(c.rotation(), &transpose(d.rotation()));
        let rtd = RigidTransform {
            rotation: rr,
            translation: [0.0; 3],
        }
        .apply(*d.translation());
        for i in 0..3 {
            assert!((rel.translation()[i] - (c.translation()[i] - rtd[i])).abs() < 1e-12);
            for j in 0..3 {
                assert!((rel.rotation()[i][j] - rr[i][j]).abs() < 1e-12);
            }
        }
    }

    proptest! {
        #[test]
        fn inverse_round_trips(rx in -3.0..3.0f64, ry in -3.0..3.0f64, rz in -3.0..3.0f64,
                               tx in -5.0..5.0f64, ty in -5.0..5.0f64, tz in -5.0..5.0f64,
                               px in -10.0..10.0f64, py in -10.0..10.0f64, pz in -10.0..10.0f64) {
            let t = RigidTransform::from_rodrigues([rx, ry, rz], [tx, ty, tz]);
            prop_assert!(RigidTransform::new(*t.rotation(), *t.translation(), "R").is_ok());
            let p = [px, py, pz];
            let q = t.inverse().apply(t.apply(p));
            for i in 0..3 { prop_assert!((q[i] - p[i]).abs() < 1e-9); }
            let id = t.then(&t.inverse());
            prop_assert!((id.apply(p)[0] - p[0]).abs() < 1e-9);
        }
    }
}
