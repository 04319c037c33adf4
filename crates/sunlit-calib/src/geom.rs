//! Homographies, rotation logs and pose initialisation.
use nalgebra::{DMatrix, Matrix3, Vector3};
use sunlit_camera::{Mat3, RigidTransform};

/// Rodrigues vector of a rotation matrix.
pub(crate) fn rodrigues_log(r: &Mat3) -> [f64; 3] {
    let tr = r[0][0] + r[1][1] + r[2][2];
    let cos = ((tr - 1.0) / 2.0).clamp(-1.0, 1.0);
    let theta = cos.acos();
    let w = [r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]];
    if theta < 1e-9 {
        return [w[0] / 2.0, w[1] / 2.0, w[2] / 2.0];
    }
    if std::f64::consts::PI - theta < 1e-6 {
        // Near 180°: axis from the diagonal.
        let x = ((r[0][0] + 1.0) / 2.0).max(0.0).sqrt();
        let y = ((r[1][1] + 1.0) / 2.0)
            .max(0.0)
            .sqrt()
            .copysign(r[0][1] + r[1][0]);
        let z = ((r[2][2] + 1.0) / 2.0)
            .max(0.0)
            .sqrt()
            .copysign(r[0][2] + r[2][0]);
        return [x * theta, y * theta, z * theta];
    }
    let s = theta / (2.0 * theta.sin());
    [w[0] * s, w[1] * s, w[2] * s]
}

/// Rotation angle of `a · bᵀ`, degrees.
pub fn rotation_angle_deg(a: &Mat3, b: &Mat3) -> f64 {
    let mut tr = 0.0;
    for i in 0..3 {
        for k in 0..3 {
            tr += a[i][k] * b[i][k];
        }
    }
    ((tr - 1.0) / 2.0).clamp(-1.0, 1.0).acos().to_degrees()
}

/// Normalised DLT homography mapping board `(X, Y)` to image `(u, v)`.
pub(crate) fn homography(obj: &[[f64; 3]], img: &[[f64; 2]]) -> Option<Matrix3<f64>> {
    let n = obj.len();
    if n < 4 || img.len() != n {
        return None;
    }
    let norm = |pts: &mut dyn Iterator<Item = (f64, f64)>| -> Matrix3<f64> {
        let v: Vec<(f64, f64)> = pts.collect();
        let (mx, my) = v.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
        let (mx, my) = (mx / n as f64, my / n as f64);
        let d = v.iter().map(|p| (p.0 - mx).hypot(p.1 - my)).sum::<f64>() / n as f64;
        let s = if d > 0.0 {
            std::f64::consts::SQRT_2 / d
        } else {
            1.0
        };
        Matrix3::new(s, 0.0, -s * mx, 0.0, s, -s * my, 0.0, 0.0, 1.0)
    };
    let to = norm(&mut obj.iter().map(|p| (p[0], p[1])));
    let ti = norm(&mut img.iter().map(|p| (p[0], p[1])));
    let mut a = DMatrix::<f64>::zeros(2 * n, 9);
    for k in 0..n {
        let o = to * Vector3::new(obj[k][0], obj[k][1], 1.0);
        let i = ti * Vector3::new(img[k][0], img[k][1], 1.0);
        let (x, y, u, v) = (o[0], o[1], i[0], i[1]);
        let r0 = [x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y, -u];
        let r1 = [0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y, -v];
        for j in 0..9 {
            a[(2 * k, j)] = r0[j];
            a[(2 * k + 1, j)] = r1[j];
        }
    }
    let h = smallest_right_singular(&a)?;
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    let hm = ti.try_inverse()? * hn * to;
    let s = hm[(2, 2)];
    if !s.is_finite() || s.abs() < 1e-300 {
        return None;
    }
    Some(hm / s)
}

/// The unit vector minimising `|A x|` (via the eigen-decomposition of `AᵀA`).
pub(crate) fn smallest_right_singular(a: &DMatrix<f64>) -> Option<Vec<f64>> {
    let ata = a.transpose() * a;
    let eig = ata.symmetric_eigen();
    let (idx, _) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.total_cmp(y.1))?;
    let v = eig.eigenvectors.column(idx);
    Some(v.iter().copied().collect())
}

/// Nearest rotation to `m` (orthonormalised by SVD, determinant +1).
pub(crate) fn nearest_rotation(m: &Matrix3<f64>) -> Option<Mat3> {
    let svd = m.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let mut r = u * vt;
    if r.determinant() < 0.0 {
        let mut u2 = u;
        u2.column_mut(2).neg_mut();
        r = u2 * vt;
    }
    Some([
        [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
        [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
        [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
    ])
}

/// Board pose from a homography and `K` (`camera_from_board`), board in front of the camera.
pub(crate) fn pose_from_homography(h: &Matrix3<f64>, k: &Matrix3<f64>) -> Option<RigidTransform> {
    let m = k.try_inverse()? * h;
    let (c1, c2, c3) = (m.column(0), m.column(1), m.column(2));
    let mut lambda = 2.0 / (c1.norm() + c2.norm());
    if c3[2] * lambda < 0.0 {
        lambda = -lambda;
    }
    let r1 = c1 * lambda;
    let r2 = c2 * lambda;
    let r3 = r1.cross(&r2);
    let rm = Matrix3::from_columns(&[r1, r2, r3]);
    let r = nearest_rotation(&rm)?;
    let t = c3 * lambda;
    RigidTransform::new(r, [t[0], t[1], t[2]], "board pose").ok()
}
