//! Circle grids (symmetric and OpenCV's asymmetric layout): dark blobs → centroids → grid growing → ordering.
use std::collections::HashMap;

use sunlit_core::{Gray8, Image};

use crate::board::{BoardKind, BoardSpec};
use crate::chess::{grow, Buckets, Cand, Grid};
use crate::error::invalid;
use crate::imgproc::Plane;
use crate::{CalibError, Result};

/// Options of the circle-grid detector, validated by [`CircleSpec::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CircleSpec {
    board: BoardSpec,
}

impl CircleSpec {
    /// A detector for `board`; fails with [`crate::CalibError::Invalid`] for a chessboard spec.
    pub fn new(board: BoardSpec) -> Result<Self> {
        if board.kind == BoardKind::Chessboard {
            return Err(invalid(
                "board kind",
                "the circle-grid detector needs a circle-grid spec",
            ));
        }
        Ok(Self { board })
    }
    /// The board looked for.
    pub fn board(&self) -> &BoardSpec {
        &self.board
    }
}

/// Finds the centres of a grid of dark circles on a light board, row-major (`cols` per row) with rows turning
/// clockwise into columns in the image and, where the pattern is symmetric, the first point nearest the image's
/// top-left.
///
/// ```
/// use sunlit_calib::{find_circle_grid, synth, BoardKind, BoardSpec, CircleSpec};
/// let board = BoardSpec::new(BoardKind::SymmetricCircles, 6, 4, 0.03).unwrap();
/// let img = synth::fronto_board(&board, 640, 480, 60.0);
/// let centres = find_circle_grid(&img, &CircleSpec::new(board).unwrap()).unwrap();
/// assert_eq!(centres.len(), 24);
/// ```
pub fn find_circle_grid(img: &Image<Gray8>, spec: &CircleSpec) -> Result<Vec<[f64; 2]>> {
    let board = &spec.board;
    let not_found = |reason: String| {
        CalibError::BoardNotFound {
        reason: format!(
            "{reason}; expected a {}x{} circle grid — make sure the whole board is visible, sharp and evenly lit",
            board.cols, board.rows
        ),
    }
    };
    if img.width() < 16 || img.height() < 16 {
        return Err(not_found(format!(
            "image {}x{} is too small",
            img.width(),
            img.height()
        )));
    }
    let plane = Plane::from_gray(img).blur(1.0);
    let blobs = blobs(&plane);
    if blobs.len() < board.len() {
        return Err(not_found(format!("only {} round dark blobs", blobs.len())));
    }
    let cands: Vec<Cand> = blobs
        .iter()
        .map(|b| Cand {
            x: b[0],
            y: b[1],
            r: 1.0,
            theta: 0.0,
            polar: false,
        })
        .collect();
    let buckets = Buckets::new(&cands, plane.w, plane.h);
    let asym = board.kind == BoardKind::AsymmetricCircles;
    let limit = (board.cols + board.rows) as i32 + 2;
    let mut tried = vec![false; cands.len()];
    let mut best = 0usize;
    for seed in 0..cands.len() {
        if tried[seed] {
            continue;
        }
        let Some(grid) = grow(&cands, &buckets, seed, limit, &|_, _| true) else {
            tried[seed] = true;
            continue;
        };
        for &i in grid.values() {
            tried[i] = true;
        }
        best = best.max(grid.len());
        if grid.len() < board.len() {
            continue;
        }
        // The asymmetric layout's nearest neighbours are diagonal: lattice (a, b) is board (x, y) = (a + b, a - b).
        let grid: Grid = if asym {
            grid.into_iter()
                .map(|((a, b), i)| ((a + b, a - b), i))
                .collect()
        } else {
            grid
        };
        if let Some(out) = order(&grid, &cands, board) {
            return Ok(out);
        }
    }
    Err(not_found(format!(
        "largest grid of blobs has {best} circles"
    )))
}

/// Centroids of dark, round connected components (grey-weighted, so edges count by coverage).
fn blobs(p: &Plane) -> Vec<[f64; 2]> {
    let mut sorted: Vec<f32> = p.d.iter().step_by(7).copied().collect();
    sorted.sort_by(f32::total_cmp);
    let pct = |q: f64| sorted[((sorted.len() - 1) as f64 * q) as usize];
    let (black, white) = (pct(0.02), pct(0.98));
    if white - black < 20.0 {
        return Vec::new();
    }
    let thr = (black + white) / 2.0;
    let (w, h) = (p.w, p.h);
    let mut label = vec![0u32; w * h];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    let mut next = 1u32;
    for start in 0..w * h {
        if label[start] != 0 || p.d[start] >= thr {
            continue;
        }
        let mut pix = Vec::new();
        label[start] = next;
        stack.push(start);
        let mut touches = false;
        while let Some(i) = stack.pop() {
            pix.push(i);
            let (x, y) = (i % w, i / w);
            touches |= x == 0 || y == 0 || x == w - 1 || y == h - 1;
            let mut visit = |j: usize| {
                if label[j] == 0 && p.d[j] < thr {
                    label[j] = next;
                    stack.push(j);
                }
            };
            if x > 0 {
                visit(i - 1);
            }
            if x + 1 < w {
                visit(i + 1);
            }
            if y > 0 {
                visit(i - w);
            }
            if y + 1 < h {
                visit(i + w);
            }
        }
        next += 1;
        let n = pix.len();
        if touches || n < 12 || n > w * h / 50 {
            continue;
        }
        let (mut sx, mut sy) = (0.0, 0.0);
        for &i in &pix {
            sx += (i % w) as f64;
            sy += (i / w) as f64;
        }
        let (mx, my) = (sx / n as f64, sy / n as f64);
        let (mut cxx, mut cxy, mut cyy) = (0.0, 0.0, 0.0);
        for &i in &pix {
            let (dx, dy) = ((i % w) as f64 - mx, (i / w) as f64 - my);
            cxx += dx * dx;
            cxy += dx * dy;
            cyy += dy * dy;
        }
        let (cxx, cxy, cyy) = (cxx / n as f64, cxy / n as f64, cyy / n as f64);
        let tr = cxx + cyy;
        let disc = ((cxx - cyy).powi(2) / 4.0 + cxy * cxy).sqrt();
        let (l1, l2) = (tr / 2.0 + disc, tr / 2.0 - disc);
        if l2 <= 0.0 || l1 / l2 > 9.0 {
            continue;
        }
        // A filled ellipse has area 4π√(λ1 λ2).
        let fill = n as f64 / (4.0 * std::f64::consts::PI * (l1 * l2).sqrt());
        if !(0.8..=1.25).contains(&fill) {
            continue;
        }
        // Grey-weighted centroid over a window one radius larger than the blob.
        let rad = (2.0 * l1.sqrt() + 2.0).ceil() as isize;
        let (mut wx, mut wy, mut ws) = (0.0, 0.0, 0.0);
        for yy in (my as isize - rad).max(0)..=(my as isize + rad).min(h as isize - 1) {
            for xx in (mx as isize - rad).max(0)..=(mx as isize + rad).min(w as isize - 1) {
                let j = yy as usize * w + xx as usize;
                let l = label[j];
                // Skip other blobs reaching into the window.
                if l != 0 && l != next - 1 {
                    continue;
                }
                let v = ((white - p.d[j]) / (white - black)).clamp(0.0, 1.0) as f64;
                wx += v * xx as f64;
                wy += v * yy as f64;
                ws += v;
            }
        }
        if ws > 0.0 {
            out.push([wx / ws, wy / ws]);
        }
    }
    out
}

/// Maps a grown grid onto the board's layout and order; `None` unless exactly one placement fits.
fn order(grid: &Grid, c: &[Cand], board: &BoardSpec) -> Option<Vec<[f64; 2]>> {
    let asym = board.kind == BoardKind::AsymmetricCircles;
    let (cols, rows) = (board.cols as i32, board.rows as i32);
    // Board cell (x, y) of point (row i, col j).
    let cell = |i: i32, j: i32| if asym { (2 * j + i % 2, i) } else { (j, i) };
    let (xmax, ymax) = if asym {
        (2 * cols - 1, rows - 1)
    } else {
        (cols - 1, rows - 1)
    };
    let mut options = Vec::new();
    for transpose in [false, true] {
        for fx in [false, true] {
            for fy in [false, true] {
                let map: HashMap<(i32, i32), usize> = grid
                    .iter()
                    .map(|(&(a, b), &i)| {
                        let (a, b) = if transpose { (b, a) } else { (a, b) };
                        ((if fx { -a } else { a }, if fy { -b } else { b }), i)
                    })
                    .collect();
                let (x0, y0) = map
                    .keys()
                    .fold((i32::MAX, i32::MAX), |m, k| (m.0.min(k.0), m.1.min(k.1)));
                // The asymmetric layout must start on an even column at row 0.
                for (ox, oy) in [(x0, y0), (x0 - 1, y0)] {
                    let mut pts = Vec::with_capacity(board.len());
                    for i in 0..rows {
                        for j in 0..cols {
                            let (x, y) = cell(i, j);
                            match map.get(&(x + ox, y + oy)) {
                                Some(&k) => pts.push([c[k].x, c[k].y]),
                                None => break,
                            }
                        }
                    }
                    if pts.len() != board.len() {
                        continue;
                    }
                    let used = pts.len();
                    let extra = map
                        .keys()
                        .filter(|k| {
                            k.0 - ox < 0 || k.0 - ox > xmax || k.1 - oy < 0 || k.1 - oy > ymax
                        })
                        .count();
                    if extra > 0 || used != map.len() {
                        continue;
                    }
                    let cc = board.cols;
                    let (o, a, d) = (pts[0], pts[1], pts[cc]);
                    let cross = (a[0] - o[0]) * (d[1] - o[1]) - (a[1] - o[1]) * (d[0] - o[0]);
                    if cross > 0.0 {
                        options.push(pts);
                    }
                }
            }
        }
    }
    // Symmetric layouts fit twice (180° apart): take the one starting nearest the top-left.
    options
        .into_iter()
        .min_by(|a, b| (a[0][0] + a[0][1]).total_cmp(&(b[0][0] + b[0][1])))
}
