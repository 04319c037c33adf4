//! Synthetic boards seen through a known camera, for tests, benchmarks and demos.
use sunlit_camera::{CameraModel, Distortion, Intrinsics, RigidTransform};
use sunlit_core::{Gray8, Image};

use crate::board::{BoardKind, BoardSpec};
use crate::imgproc::Plane;

/// Grey levels of the rendering.
const BLACK: f64 = 30.0;
const WHITE: f64 = 220.0;
const BACKGROUND: f64 = 110.0;

/// Renders `board` seen by `camera` at `camera_from_board` by inverse mapping each of `ss x ss` sub-samples per
/// pixel onto the board plane (anti-aliased), then blurs with a lens-like Gaussian PSF of `psf_sigma` px (0 = none;
/// 0.7 is typical: perfectly sharp edges bias every gradient-based corner refiner by up to 0.2 px). The board has one square of margin past the inner corners (chessboard)
/// or one spacing (circles), then a white border of 1.5 squares, on a grey background.
pub fn render_board(
    board: &BoardSpec,
    camera: &CameraModel,
    camera_from_board: &RigidTransform,
    ss: usize,
    psf_sigma: f64,
) -> Image<Gray8> {
    let (w, h) = (camera.width(), camera.height());
    let ss = ss.max(1);
    // Undistorted rays on a coarse lattice, interpolated: undistorting every sub-sample would dominate the cost.
    let step = 4usize;
    let gw = w / step + 2;
    let gh = h / step + 2;
    let mut rays = vec![(0.0, 0.0); gw * gh];
    for gy in 0..gh {
        for gx in 0..gw {
            rays[gy * gw + gx] = camera.ray((gx * step) as f64, (gy * step) as f64);
        }
    }
    let ray = |u: f64, v: f64| {
        let fx = (u / step as f64).clamp(0.0, (gw - 1) as f64 - 1e-9);
        let fy = (v / step as f64).clamp(0.0, (gh - 1) as f64 - 1e-9);
        let (x0, y0) = (fx.floor() as usize, fy.floor() as usize);
        let (tx, ty) = (fx - x0 as f64, fy - y0 as f64);
        let r = |x: usize, y: usize| rays[y.min(gh - 1) * gw + x.min(gw - 1)];
        let (a, b, c, d) = (r(x0, y0), r(x0 + 1, y0), r(x0, y0 + 1), r(x0 + 1, y0 + 1));
        let l = |p: f64, q: f64, s: f64| p * (1.0 - s) + q * s;
        (
            l(l(a.0, b.0, tx), l(c.0, d.0, tx), ty),
            l(l(a.1, b.1, tx), l(c.1, d.1, tx), ty),
        )
    };
    let board_from_camera = camera_from_board.inverse();
    let rot = board_from_camera.rotation();
    let o = *board_from_camera.translation();
    // Board-plane point seen at pixel (u, v); ray (x, y, 1) in board coordinates hits z = 0.
    let hit = |u: f64, v: f64| -> Option<[f64; 2]> {
        let (x, y) = ray(u, v);
        let d = [
            rot[0][0] * x + rot[0][1] * y + rot[0][2],
            rot[1][0] * x + rot[1][1] * y + rot[1][2],
            rot[2][0] * x + rot[2][1] * y + rot[2][2],
        ];
        let lambda = -o[2] / d[2];
        (lambda > 0.0 && lambda.is_finite()).then(|| [o[0] + lambda * d[0], o[1] + lambda * d[1]])
    };
    let data: Vec<f32> = if board.kind == BoardKind::Chessboard {
        // Analytic edges: supersampling quantises edge positions (1/ss px), which biases corner refiners.
        let hits: Vec<Option<[f64; 2]>> = (0..w * h)
            .map(|i| hit((i % w) as f64, (i / w) as f64))
            .collect();
        let sigma = psf_sigma.max(0.4);
        (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let Some(p) = hits[i] else {
                    return BACKGROUND as f32;
                };
                let at = |xx: usize, yy: usize| hits[yy * w + xx];
                let (xl, xr) = (x.saturating_sub(1), (x + 1).min(w - 1));
                let (yu, yd) = (y.saturating_sub(1), (y + 1).min(h - 1));
                let (Some(l), Some(r), Some(u), Some(d)) =
                    (at(xl, y), at(xr, y), at(x, yu), at(x, yd))
                else {
                    return BACKGROUND as f32;
                };
                let du = [
                    (r[0] - l[0]) / (xr - xl).max(1) as f64,
                    (r[1] - l[1]) / (xr - xl).max(1) as f64,
                ];
                let dv = [
                    (d[0] - u[0]) / (yd - yu).max(1) as f64,
                    (d[1] - u[1]) / (yd - yu).max(1) as f64,
                ];
                shade_chess(board, p, [du[0].hypot(dv[0]), du[1].hypot(dv[1])], sigma) as f32
            })
            .collect()
    } else {
        (0..w * h)
            .map(|i| {
                let (px, py) = ((i % w) as f64, (i / w) as f64);
                let mut acc = 0.0;
                for sy in 0..ss {
                    for sx in 0..ss {
                        let (jx, jy) = jitter(i, sy * ss + sx);
                        let u = px + (sx as f64 + jx) / ss as f64 - 0.5;
                        let v = py + (sy as f64 + jy) / ss as f64 - 0.5;
                        acc += hit(u, v).map_or(BACKGROUND, |q| shade(board, q[0], q[1]));
                    }
                }
                (acc / (ss * ss) as f64) as f32
            })
            .collect()
    };
    let mut plane = Plane { w, h, d: data };
    if psf_sigma > 0.0 && psf_sigma.is_finite() && board.kind != BoardKind::Chessboard {
        plane = plane.blur(psf_sigma);
    }
    Image::from_fn(w, h, |x, y| {
        plane.d[y * w + x].round().clamp(0.0, 255.0) as u8
    })
}

/// The chessboard seen through a Gaussian PSF of `sigma` px at board point `p`, where `grad` holds |∇bx|, |∇by|
/// (board metres per pixel): each edge family is an erf of its pixel distance, and their product is point-symmetric
/// about every corner, so the corners stay exact.
fn shade_chess(board: &BoardSpec, p: [f64; 2], grad: [f64; 2], sigma: f64) -> f64 {
    let s = board.spacing_m;
    let (cx, cy) = (p[0] / s, p[1] / s);
    let (cols, rows) = (board.cols as f64, board.rows as f64);
    if !(cx >= -1.0 && cx < cols && cy >= -1.0 && cy < rows) {
        return if cx >= -2.5 && cx < cols + 1.5 && cy >= -2.5 && cy < rows + 1.5 {
            WHITE
        } else {
            BACKGROUND
        };
    }
    let smooth = |c: f64, g: f64| {
        let sign = if (c.floor() as i64).rem_euclid(2) == 0 {
            1.0
        } else {
            -1.0
        };
        let dist_px = (c - c.round()).abs() * s / g.max(1e-12);
        sign * erf(dist_px / (sigma * std::f64::consts::SQRT_2))
    };
    let v = smooth(cx, grad[0]) * smooth(cy, grad[1]);
    (WHITE + BLACK) / 2.0 - (WHITE - BLACK) / 2.0 * v
}

/// Abramowitz–Stegun 7.1.26 (|error| < 1.5e-7).
fn erf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let y = 1.0
        - (((((1.061_405_429 * t - 1.453_152_027) * t) + 1.421_413_741) * t - 0.284_496_736) * t
            + 0.254_829_592)
            * t
            * (-x * x).exp();
    y.copysign(x)
}

/// Two deterministic pseudo-random offsets in [0, 1) for sub-sample `k` of pixel `i`.
fn jitter(i: usize, k: usize) -> (f64, f64) {
    let mut z = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (k as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (
        (z & 0xFFFF_FFFF) as f64 / 4_294_967_296.0,
        (z >> 32) as f64 / 4_294_967_296.0,
    )
}

fn shade(board: &BoardSpec, bx: f64, by: f64) -> f64 {
    let s = board.spacing_m;
    let (cx, cy) = (bx / s, by / s);
    let (cols, rows) = (board.cols as f64, board.rows as f64);
    match board.kind {
        BoardKind::Chessboard => {
            if cx >= -1.0 && cx < cols && cy >= -1.0 && cy < rows {
                let parity = (cx.floor() as i64 + cy.floor() as i64).rem_euclid(2);
                if parity == 0 {
                    BLACK
                } else {
                    WHITE
                }
            } else if cx >= -2.5 && cx < cols + 1.5 && cy >= -2.5 && cy < rows + 1.5 {
                WHITE
            } else {
                BACKGROUND
            }
        }
        BoardKind::SymmetricCircles | BoardKind::AsymmetricCircles => {
            let xmax = match board.kind {
                BoardKind::AsymmetricCircles => 2.0 * cols - 1.0,
                _ => cols - 1.0,
            };
            if cx < -1.5 || cx > xmax + 1.5 || cy < -1.5 || cy > rows + 0.5 {
                return BACKGROUND;
            }
            let r = 0.3;
            let ry = cy.round();
            let rx = match board.kind {
                BoardKind::AsymmetricCircles => {
                    let off = (ry as i64).rem_euclid(2) as f64;
                    ((cx - off) / 2.0).round() * 2.0 + off
                }
                _ => cx.round(),
            };
            let inside = ry >= 0.0 && ry < rows && rx >= 0.0 && rx <= xmax;
            if inside && (cx - rx).hypot(cy - ry) < r {
                BLACK
            } else {
                WHITE
            }
        }
    }
}

/// A fronto-parallel board centred in a `width x height` image with `px_per_square` pixels per square.
pub fn fronto_board(
    board: &BoardSpec,
    width: usize,
    height: usize,
    px_per_square: f64,
) -> Image<Gray8> {
    let f = 800.0;
    let (cx, cy) = ((width as f64 - 1.0) / 2.0, (height as f64 - 1.0) / 2.0);
    let Ok(k) = Intrinsics::new(width.max(1), height.max(1), f, f, cx, cy) else {
        return Image::new(width, height);
    };
    let cam = CameraModel::new(k, Distortion::default());
    let z = f * board.spacing_m / px_per_square;
    let s = board.spacing_m;
    let ext = board
        .object_points()
        .iter()
        .fold([0f64; 2], |m, p| [m[0].max(p[0]), m[1].max(p[1])]);
    let t = [-ext[0] / 2.0 - 0.3 * s, -ext[1] / 2.0 - 0.2 * s, z];
    render_board(board, &cam, &RigidTransform::from_translation(t), 2, 0.7)
}

/// Deterministic normal samples (Sunlit's seeded generator + Box–Muller) for reproducible synthetic noise.
#[derive(Debug, Clone)]
pub struct Gauss(sunlit_core::rng::SplitMix64);

impl Gauss {
    /// The samples of `seed`.
    pub fn new(seed: u64) -> Self {
        Self(sunlit_core::rng::SplitMix64::new(seed))
    }
    /// Uniform in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0.unit_open()
    }
    /// Standard normal.
    pub fn normal(&mut self) -> f64 {
        self.0.normal()
    }
}
