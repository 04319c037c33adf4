//! Chessboard inner-corner detection: saddle-point response → candidates → grid growing → orientation → sub-pixel.
use std::collections::HashMap;

use sunlit_core::{Gray8, Image};

use crate::board::{BoardKind, BoardSpec};
use crate::error::invalid;
use crate::imgproc::Plane;
use crate::{subpix, CalibError, Result};

/// Options of the chessboard detector, validated by [`ChessSpec::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct ChessSpec {
    board: BoardSpec,
    blur_sigmas: Vec<f64>,
    subpix_half_window: usize,
}

impl ChessSpec {
    /// `subpix_half_window` is cornerSubPix's half size (5 = an 11x11 window, OpenCV samples' choice).
    /// Detection is tried at blur sigmas 1.5 then 3 px (the second for blurred or large boards).
    pub fn new(board: BoardSpec, subpix_half_window: usize) -> Result<Self> {
        if board.kind != BoardKind::Chessboard {
            return Err(invalid(
                "board kind",
                "the chessboard detector needs a chessboard spec",
            ));
        }
        if !(1..=30).contains(&subpix_half_window) {
            return Err(invalid(
                "sub-pixel window",
                format!("half size must be 1..=30 px, got {subpix_half_window}"),
            ));
        }
        Ok(Self {
            board,
            blur_sigmas: vec![1.5, 3.0],
            subpix_half_window,
        })
    }
    /// The board looked for.
    pub fn board(&self) -> &BoardSpec {
        &self.board
    }
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct Cand {
    pub x: f64,
    pub y: f64,
    pub r: f32,
    /// Direction of the Hessian's largest eigenvalue; it turns by 90° between neighbouring corners.
    pub theta: f64,
    /// Whether `theta` means anything (chess corners) or not (circle centres).
    pub polar: bool,
}

/// Finds the board's inner corners, row-major in OpenCV's order (`cols` per row; corner 0 is the one whose inner
/// square is black, with rows turning clockwise into columns in the image).
///
/// ```
/// use sunlit_calib::{BoardSpec, ChessSpec, find_chessboard, synth};
/// let board = BoardSpec::chessboard(7, 5, 0.03).unwrap();
/// let img = synth::fronto_board(&board, 640, 480, 40.0);
/// let corners = find_chessboard(&img, &ChessSpec::new(board, 5).unwrap()).unwrap();
/// assert_eq!(corners.len(), 35);
/// ```
pub fn find_chessboard(img: &Image<Gray8>, spec: &ChessSpec) -> Result<Vec<[f64; 2]>> {
    if img.width() < 16 || img.height() < 16 {
        return Err(CalibError::BoardNotFound {
            reason: format!("image {}x{} is too small", img.width(), img.height()),
        });
    }
    let plane = Plane::from_gray(img);
    // Large images: find the grid at half resolution (4x less work), refine at full resolution.
    let (coarse, scale) = if plane.w * plane.h > 1_000_000 {
        (plane.half(), 2.0)
    } else {
        (plane.clone(), 1.0)
    };
    let mut best_reason = String::from("no saddle points (chessboard corners) in the image");
    for &sigma in &spec.blur_sigmas {
        let blurred = coarse.blur(sigma);
        match detect_at(&blurred, &spec.board) {
            Ok(grid) => {
                let h = spec.subpix_half_window;
                let refined: Vec<[f64; 2]> = grid
                    .iter()
                    .map(|&p| {
                        let start = [
                            p[0] * scale + (scale - 1.0) / 2.0,
                            p[1] * scale + (scale - 1.0) / 2.0,
                        ];
                        subpix::refine(&plane, start, h, 40, 1e-3)
                    })
                    .collect();
                check_grid(&refined, &spec.board)?;
                return Ok(refined);
            }
            Err(reason) => best_reason = reason,
        }
    }
    Err(CalibError::BoardNotFound {
        reason: format!(
            "{best_reason}; expected {}x{} inner corners — make sure the whole board is visible, sharp and evenly lit",
            spec.board.cols, spec.board.rows
        ),
    })
}

fn candidates(b: &Plane) -> Vec<Cand> {
    let (w, h) = (b.w, b.h);
    let mut resp = vec![0f32; w * h];
    let mut theta = vec![0f32; w * h];
    let mut max_r = 0f32;
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let c = b.at(x, y);
            let ixx = b.at(x + 1, y) - 2.0 * c + b.at(x - 1, y);
            let iyy = b.at(x, y + 1) - 2.0 * c + b.at(x, y - 1);
            let ixy = (b.at(x + 1, y + 1) - b.at(x + 1, y - 1) - b.at(x - 1, y + 1)
                + b.at(x - 1, y - 1))
                * 0.25;
            let r = ixy * ixy - ixx * iyy;
            if r > 0.0 {
                resp[y * w + x] = r;
                theta[y * w + x] = 0.5 * (2.0 * ixy).atan2(ixx - iyy);
                max_r = max_r.max(r);
            }
        }
    }
    // Response grows with contrast squared: 1e-3 of the peak keeps corners at ~3% of the best corner's contrast.
    let thr = (max_r * 2e-3).max(0.01);
    let rad = 4usize;
    let mut out = Vec::new();
    for y in rad..h.saturating_sub(rad) {
        for x in rad..w.saturating_sub(rad) {
            let r = resp[y * w + x];
            if r <= thr {
                continue;
            }
            let row = y * w + x;
            if resp[row - 1] > r || resp[row + 1] > r || resp[row - w] > r || resp[row + w] > r {
                continue;
            }
            let mut is_max = true;
            'nms: for yy in y - rad..=y + rad {
                for xx in x - rad..=x + rad {
                    let o = resp[yy * w + xx];
                    if o > r || (o == r && (yy, xx) < (y, x)) {
                        is_max = false;
                        break 'nms;
                    }
                }
            }
            if is_max {
                out.push(Cand {
                    x: x as f64,
                    y: y as f64,
                    r,
                    theta: theta[y * w + x] as f64,
                    polar: true,
                });
            }
        }
    }
    out.sort_by(|a, b| b.r.total_cmp(&a.r));
    out.truncate(4000);
    out
}

/// Whether the ring of radius `r` around `(x, y)` looks like a chessboard X-junction: four light/dark sectors,
/// point-symmetric. T-junctions at the board's edge (two sectors plus the white border) fail both tests.
fn x_junction(b: &Plane, x: f64, y: f64, r: f64) -> bool {
    const N: usize = 24;
    let mut v = [0f64; N];
    for (k, s) in v.iter_mut().enumerate() {
        let a = k as f64 * std::f64::consts::TAU / N as f64;
        *s = b.bilinear(x + r * a.cos(), y + r * a.sin());
    }
    let m = v.iter().sum::<f64>() / N as f64;
    let contrast = v.iter().map(|s| (s - m).abs()).sum::<f64>() / N as f64;
    if contrast < 0.5 {
        return false;
    }
    let asym = (0..N)
        .map(|k| (v[k] - v[(k + N / 2) % N]).abs())
        .sum::<f64>()
        / N as f64;
    let changes = (0..N)
        .filter(|&k| (v[k] > m) != (v[(k + 1) % N] > m))
        .count();
    changes == 4 && asym < 0.7 * contrast
}

fn opposite(a: &Cand, b: &Cand) -> bool {
    !a.polar || (2.0 * (a.theta - b.theta)).cos() < -0.5
}

fn same(a: &Cand, b: &Cand) -> bool {
    !a.polar || (2.0 * (a.theta - b.theta)).cos() > 0.5
}

/// Spatial buckets for nearest-candidate queries.
pub(crate) struct Buckets {
    cell: f64,
    nx: usize,
    ny: usize,
    lists: Vec<Vec<usize>>,
}

impl Buckets {
    pub(crate) fn new(c: &[Cand], w: usize, h: usize) -> Self {
        let cell = 16.0;
        let nx = (w as f64 / cell).ceil() as usize + 1;
        let ny = (h as f64 / cell).ceil() as usize + 1;
        let mut lists = vec![Vec::new(); nx * ny];
        for (i, p) in c.iter().enumerate() {
            let bx = ((p.x / cell) as usize).min(nx - 1);
            let by = ((p.y / cell) as usize).min(ny - 1);
            lists[by * nx + bx].push(i);
        }
        Self {
            cell,
            nx,
            ny,
            lists,
        }
    }

    /// Nearest candidate to `(x, y)` within `rad` accepted by `ok`.
    fn nearest(
        &self,
        c: &[Cand],
        x: f64,
        y: f64,
        rad: f64,
        ok: impl Fn(usize) -> bool,
    ) -> Option<usize> {
        let x0 = ((x - rad) / self.cell).floor().max(0.0) as usize;
        let y0 = ((y - rad) / self.cell).floor().max(0.0) as usize;
        let x1 = (((x + rad) / self.cell).floor().max(0.0) as usize).min(self.nx - 1);
        let y1 = (((y + rad) / self.cell).floor().max(0.0) as usize).min(self.ny - 1);
        let mut best = None;
        let mut best_d = rad * rad;
        for by in y0..=y1 {
            for bx in x0..=x1 {
                for &i in &self.lists[by * self.nx + bx] {
                    let d = (c[i].x - x).powi(2) + (c[i].y - y).powi(2);
                    if d <= best_d && ok(i) {
                        best_d = d;
                        best = Some(i);
                    }
                }
            }
        }
        best
    }
}

pub(crate) type Grid = HashMap<(i32, i32), usize>;

fn detect_at(b: &Plane, board: &BoardSpec) -> std::result::Result<Vec<[f64; 2]>, String> {
    let c = candidates(b);
    if c.len() < board.len() {
        return Err(format!("only {} corner candidates", c.len()));
    }
    let buckets = Buckets::new(&c, b.w, b.h);
    let mut tried = vec![false; c.len()];
    let mut best: (usize, usize, usize) = (0, 0, 0);
    for seed in 0..c.len().min(200) {
        if tried[seed] {
            continue;
        }
        let x_corner =
            |i: usize, spacing: f64| x_junction(b, c[i].x, c[i].y, (0.25 * spacing).max(2.0));
        let Some(grid) = grow(
            &c,
            &buckets,
            seed,
            board.cols.max(board.rows) as i32 + 2,
            &x_corner,
        ) else {
            tried[seed] = true;
            continue;
        };
        for &i in grid.values() {
            tried[i] = true;
        }
        let (ni, nj) = extent(&grid);
        if grid.len() > best.0 {
            best = (grid.len(), ni, nj);
        }
        if grid.len() < board.len() {
            continue;
        }
        // A grid with stray extra cells (a saddle in the background next to the board) still holds the board if
        // exactly one full window of the board's size fits in it; two would be ambiguous.
        let windows = full_windows(&grid, board);
        if windows.len() == 1 {
            if let Some(out) = orient(&windows[0], &c, b, board) {
                return Ok(out);
            }
        } else if windows.len() > 1 {
            return Err(format!(
                "found a {ni}x{nj} corner grid ({} corners) holding several {}x{} boards",
                grid.len(),
                board.cols,
                board.rows
            ));
        }
    }
    if best.0 == 0 {
        Err("no grid of chessboard corners".into())
    } else {
        Err(format!(
            "largest corner grid found is {}x{} ({} corners)",
            best.1, best.2, best.0
        ))
    }
}

pub(crate) fn full_windows(g: &Grid, board: &BoardSpec) -> Vec<Grid> {
    let (i0, j0) = g
        .keys()
        .fold((i32::MAX, i32::MAX), |a, k| (a.0.min(k.0), a.1.min(k.1)));
    let (ni, nj) = extent(g);
    let mut out = Vec::new();
    let mut shapes = vec![(board.cols, board.rows)];
    if board.cols != board.rows {
        shapes.push((board.rows, board.cols));
    }
    for (w, h) in shapes {
        if w > ni || h > nj {
            continue;
        }
        for oj in 0..=(nj - h) as i32 {
            for oi in 0..=(ni - w) as i32 {
                let mut win = Grid::new();
                let full = (0..h as i32).all(|dj| {
                    (0..w as i32).all(|di| {
                        let k = (i0 + oi + di, j0 + oj + dj);
                        g.get(&k).map(|&v| win.insert(k, v)).is_some()
                    })
                });
                if full {
                    out.push(win);
                }
            }
        }
    }
    out
}

pub(crate) fn extent(g: &Grid) -> (usize, usize) {
    let (mut i0, mut i1, mut j0, mut j1) = (i32::MAX, i32::MIN, i32::MAX, i32::MIN);
    for &(i, j) in g.keys() {
        i0 = i0.min(i);
        i1 = i1.max(i);
        j0 = j0.min(j);
        j1 = j1.max(j);
    }
    ((i1 - i0 + 1) as usize, (j1 - j0 + 1) as usize)
}

/// `accept(i, spacing)` vets a candidate once the local grid spacing is known.
pub(crate) fn grow(
    c: &[Cand],
    buckets: &Buckets,
    seed: usize,
    limit: i32,
    accept: &dyn Fn(usize, f64) -> bool,
) -> Option<Grid> {
    let s = c[seed];
    // Nearest opposite-polarity neighbour, then the nearest one roughly perpendicular to it.
    let near = |rad: f64, ok: &dyn Fn(usize) -> bool| {
        buckets.nearest(c, s.x, s.y, rad, |i| i != seed && ok(i))
    };
    let rad = 200.0;
    // Weak responses beside strong corners are edge side-lobes, not corners.
    let strong = |i: usize| c[i].r >= 0.45 * s.r;
    let a = near(rad, &|i| strong(i) && opposite(&s, &c[i]))?;
    let (ax, ay) = (c[a].x - s.x, c[a].y - s.y);
    let la = ax.hypot(ay);
    let b = near(la * 2.0, &|i| {
        if !strong(i) || !opposite(&s, &c[i]) {
            return false;
        }
        let (bx, by) = (c[i].x - s.x, c[i].y - s.y);
        let lb = bx.hypot(by);
        let cos = (ax * bx + ay * by) / (la * lb);
        cos.abs() < 0.6 && lb < la * 2.0
    })?;
    let lb = (c[b].x - s.x).hypot(c[b].y - s.y);
    let sp = la.min(lb);
    if !(accept(seed, sp) && accept(a, sp) && accept(b, sp)) {
        return None;
    }
    let mut grid: Grid = HashMap::new();
    let mut used = vec![false; c.len()];
    for (k, i) in [((0, 0), seed), ((1, 0), a), ((0, 1), b)] {
        grid.insert(k, i);
        used[i] = true;
    }
    loop {
        let mut frontier: Vec<(i32, i32)> = Vec::new();
        for &(i, j) in grid.keys() {
            for d in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                let k = (i + d.0, j + d.1);
                if !grid.contains_key(&k) && !frontier.contains(&k) {
                    frontier.push(k);
                }
            }
        }
        frontier.sort();
        let mut added = false;
        for k in frontier {
            let Some((px, py, spacing, local_r)) = predict(&grid, c, k) else {
                continue;
            };
            let parity_same = (k.0 + k.1).rem_euclid(2) == 0;
            let tol = 0.3 * spacing;
            let found = buckets.nearest(c, px, py, tol, |i| {
                // T-junctions at the board's edge respond at a quarter of a real corner's strength.
                let polarity = if parity_same {
                    same(&s, &c[i])
                } else {
                    opposite(&s, &c[i])
                };
                !used[i] && c[i].r >= 0.45 * local_r && polarity
            });
            if let Some(i) = found.filter(|&i| accept(i, spacing)) {
                grid.insert(k, i);
                used[i] = true;
                added = true;
            }
        }
        let (ni, nj) = extent(&grid);
        if !added || ni as i32 > limit || nj as i32 > limit {
            break;
        }
    }
    Some(grid)
}

/// Predicted image position of grid cell `k` from an affine fit of the filled cells within two steps.
fn predict(grid: &Grid, c: &[Cand], k: (i32, i32)) -> Option<(f64, f64, f64, f32)> {
    let mut pts = Vec::new();
    let mut rs = Vec::new();
    for dj in -2..=2 {
        for di in -2..=2 {
            if let Some(&i) = grid.get(&(k.0 + di, k.1 + dj)) {
                pts.push((di as f64, dj as f64, c[i].x, c[i].y));
                rs.push(c[i].r);
            }
        }
    }
    if pts.len() < 3 {
        return None;
    }
    // Least squares x = a0 + a1 di + a2 dj (and y likewise); nearer cells weigh more.
    let mut m = [[0f64; 3]; 3];
    let mut rx = [0f64; 3];
    let mut ry = [0f64; 3];
    for &(di, dj, x, y) in &pts {
        let w = 1.0 / (di.abs().max(dj.abs()));
        let v = [1.0, di, dj];
        for r in 0..3 {
            for q in 0..3 {
                m[r][q] += w * v[r] * v[q];
            }
            rx[r] += w * v[r] * x;
            ry[r] += w * v[r] * y;
        }
    }
    let ax = solve3(&m, &rx)?;
    let ay = solve3(&m, &ry)?;
    let s1 = ax[1].hypot(ay[1]);
    let s2 = ax[2].hypot(ay[2]);
    let spacing = s1.min(s2);
    if spacing.is_nan() || spacing <= 2.0 {
        return None;
    }
    rs.sort_by(f32::total_cmp);
    Some((ax[0], ay[0], spacing, rs[rs.len() / 2]))
}

fn solve3(m: &[[f64; 3]; 3], r: &[f64; 3]) -> Option<[f64; 3]> {
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    let scale = m[0][0] * m[1][1] * m[2][2];
    if det.is_nan() || det.abs() <= 1e-9 * scale.abs().max(1e-12) {
        return None;
    }
    let mut out = [0f64; 3];
    for (col, o) in out.iter_mut().enumerate() {
        let mut mm = *m;
        for row in 0..3 {
            mm[row][col] = r[row];
        }
        let d = mm[0][0] * (mm[1][1] * mm[2][2] - mm[1][2] * mm[2][1])
            - mm[0][1] * (mm[1][0] * mm[2][2] - mm[1][2] * mm[2][0])
            + mm[0][2] * (mm[1][0] * mm[2][1] - mm[1][1] * mm[2][0]);
        *o = d / det;
    }
    Some(out)
}

/// Picks, among the grid's symmetries, the order with `cols` per row, rows turning clockwise into columns and a
/// black square inside corner 0. Where the pattern cannot tell (cols + rows even), the first row is the upper one.
fn orient(grid: &Grid, c: &[Cand], b: &Plane, board: &BoardSpec) -> Option<Vec<[f64; 2]>> {
    let (i0, j0) = grid
        .keys()
        .fold((i32::MAX, i32::MAX), |a, k| (a.0.min(k.0), a.1.min(k.1)));
    let (ni, nj) = extent(grid);
    let (cols, rows) = (board.cols, board.rows);
    let mut options: Vec<(bool, Vec<[f64; 2]>)> = Vec::new();
    for transpose in [false, true] {
        let (w, h) = if transpose { (nj, ni) } else { (ni, nj) };
        if w != cols || h != rows {
            continue;
        }
        for flip_c in [false, true] {
            for flip_r in [false, true] {
                let at = |r: usize, col: usize| -> Option<[f64; 2]> {
                    let cc = if flip_c { cols - 1 - col } else { col };
                    let rr = if flip_r { rows - 1 - r } else { r };
                    let (gi, gj) = if transpose { (rr, cc) } else { (cc, rr) };
                    grid.get(&(i0 + gi as i32, j0 + gj as i32))
                        .map(|&k| [c[k].x, c[k].y])
                };
                let mut pts = Vec::with_capacity(cols * rows);
                for r in 0..rows {
                    for col in 0..cols {
                        pts.push(at(r, col)?);
                    }
                }
                let p = |r: usize, col: usize| pts[r * cols + col];
                let (o, a, d) = (p(0, 0), p(0, 1), p(1, 0));
                let cross = (a[0] - o[0]) * (d[1] - o[1]) - (a[1] - o[1]) * (d[0] - o[0]);
                if cross <= 0.0 {
                    continue;
                }
                let centre = |r: usize, col: usize| {
                    let q = [p(r, col), p(r, col + 1), p(r + 1, col), p(r + 1, col + 1)];
                    let x = q.iter().map(|v| v[0]).sum::<f64>() / 4.0;
                    let y = q.iter().map(|v| v[1]).sum::<f64>() / 4.0;
                    b.bilinear(x, y)
                };
                let dark = centre(0, 0) < centre(0, 1);
                options.push((dark, pts));
            }
        }
    }
    let dark: Vec<_> = options.iter().filter(|o| o.0).collect();
    let pick = match dark.len() {
        1 => dark[0],
        _ => options
            .iter()
            .find(|o| o.1[(rows - 1) * cols][1] >= o.1[0][1])
            .or(options.first())?,
    };
    Some(pick.1.clone())
}

/// Rejects grids whose refined corners collapsed onto each other or fold over.
fn check_grid(pts: &[[f64; 2]], board: &BoardSpec) -> Result<()> {
    let (cols, rows) = (board.cols, board.rows);
    for r in 0..rows {
        for col in 0..cols {
            let p = pts[r * cols + col];
            if !(p[0].is_finite() && p[1].is_finite()) {
                return Err(CalibError::BoardNotFound {
                    reason: "refined corner is not finite".into(),
                });
            }
            for (dr, dc) in [(0usize, 1usize), (1, 0)] {
                if r + dr < rows && col + dc < cols {
                    let q = pts[(r + dr) * cols + col + dc];
                    if (p[0] - q[0]).hypot(p[1] - q[1]) < 2.0 {
                        return Err(CalibError::BoardNotFound {
                            reason: "neighbouring corners collapsed after refinement (board too small in the image)"
                                .into(),
                        });
                    }
                }
            }
        }
    }
    Ok(())
}
