//! Synthetic boards seen through a known camera, for tests, benchmarks and demos.
use sunlit_camera::{CameraModel, Distortion, Intrinsics, RigidTransform};
use sunlit_core::{Gray8, Image};

use crate::board::{BoardKind, BoardSpec};

/// Grey levels of the rendering.
const BLACK: f64 = 30.0;
const WHITE: f64 = 220.0;
const BACKGROUND: f64 = 110.0;

/// Renders `board` seen by `camera` at `camera_from_board` by inverse mapping each of `ss x ss` sub-samples per
/// pixel onto the board plane (anti-aliased). The board has one square of margin past the inner corners (chessboard)
/// or one spacing (circles), then a white border of 1.5 squares, on a grey background.
pub fn render_board(
    board: &BoardSpec,
    camera: &CameraModel,
    camera_from_board: &RigidTransform,
    ss: usize,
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
    let data: Vec<u8> = (0..w * h)
        .map(|i| {
            let (px, py) = ((i % w) as f64, (i / w) as f64);
            let mut acc = 0.0;
            for sy in 0..ss {
                for sx in 0..ss {
                    let u = px + (sx as f64 + 0.5) / ss as f64 - 0.5;
                    let v = py + (sy as f64 + 0.5) / ss as f64 - 0.5;
                    let (x, y) = ray(u, v);
                    // Ray (x, y, 1) in board coordinates: origin o, direction d; hit where z = 0.
                    let d = [
                        rot[0][0] * x + rot[0][1] * y + rot[0][2],
                        rot[1][0] * x + rot[1][1] * y + rot[1][2],
                        rot[2][0] * x + rot[2][1] * y + rot[2][2],
                    ];
                    let lambda = -o[2] / d[2];
                    acc += if lambda > 0.0 && lambda.is_finite() {
                        shade(board, o[0] + lambda * d[0], o[1] + lambda * d[1])
                    } else {
                        BACKGROUND
                    };
                }
            }
            (acc / (ss * ss) as f64).round().clamp(0.0, 255.0) as u8
        })
        .collect();
    Image::from_fn(w, h, |x, y| data[y * w + x])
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
    render_board(board, &cam, &RigidTransform::from_translation(t), 2)
}

/// Deterministic normal samples (SplitMix64 + Box–Muller) for reproducible synthetic noise.
#[derive(Debug, Clone)]
pub struct Gauss {
    state: u64,
}

impl Gauss {
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }
    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// Standard normal.
    pub fn normal(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}
