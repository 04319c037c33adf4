use crate::imgproc::Plane;

/// Iterative sub-pixel corner refinement (as `cv::cornerSubPix` behaves): in a `(2h+1)^2` window around the estimate,
/// every image gradient must be orthogonal to the vector from the corner to its pixel; the least-squares solution is
/// iterated until it moves less than `eps` px (at most `max_iter` times). A corner that would leave its window keeps
/// its start position.
pub(crate) fn refine(
    img: &Plane,
    start: [f64; 2],
    half: usize,
    max_iter: usize,
    eps: f64,
) -> [f64; 2] {
    let h = half as isize;
    let n = 2 * half + 3;
    let mut patch = vec![0f64; n * n];
    // Window weights exp(-(x^2 + y^2) / h^2).
    let wgt: Vec<f64> = (-h..=h)
        .map(|i| (-((i * i) as f64) / (half * half) as f64).exp())
        .collect();
    let mut c = start;
    for _ in 0..max_iter {
        for (j, row) in patch.chunks_exact_mut(n).enumerate() {
            let y = c[1] + j as f64 - (h + 1) as f64;
            for (i, v) in row.iter_mut().enumerate() {
                *v = img.bilinear(c[0] + i as f64 - (h + 1) as f64, y);
            }
        }
        let (mut a, mut b, mut cc, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for yy in -h..=h {
            let py = (yy + h + 1) as usize;
            for xx in -h..=h {
                let px = (xx + h + 1) as usize;
                let m = wgt[(yy + h) as usize] * wgt[(xx + h) as usize];
                let gx = (patch[py * n + px + 1] - patch[py * n + px - 1]) * 0.5;
                let gy = (patch[(py + 1) * n + px] - patch[(py - 1) * n + px]) * 0.5;
                let gxx = gx * gx * m;
                let gxy = gx * gy * m;
                let gyy = gy * gy * m;
                a += gxx;
                b += gxy;
                cc += gyy;
                b1 += gxx * xx as f64 + gxy * yy as f64;
                b2 += gxy * xx as f64 + gyy * yy as f64;
            }
        }
        let det = a * cc - b * b;
        if det.abs() < 1e-12 {
            break;
        }
        let dx = (cc * b1 - b * b2) / det;
        let dy = (a * b2 - b * b1) / det;
        c = [c[0] + dx, c[1] + dy];
        if (c[0] - start[0]).abs() > half as f64 || (c[1] - start[1]).abs() > half as f64 {
            return start;
        }
        if dx * dx + dy * dy < eps * eps {
            break;
        }
    }
    c
}
