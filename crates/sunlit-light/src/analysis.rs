//! Per-frame lighting analysis: exposure, noise, clipped and crushed shares, veiling glare and glare regions,
//! and the condition they add up to.
//!
//! Cheap by design (well under a millisecond at 640x480): at most ~16k pixels are sampled on a regular grid into
//! an integer luma histogram; the noise estimate (Immerkær's Laplacian difference) uses every other sample; glare
//! regions are connected groups of coarse cells (4x4 samples each) that are mostly clipped.

use crate::color::{luma, srgb_to_linear_lut};
use crate::error::{check_range, nonempty, LightError};
use serde::{Deserialize, Serialize};
use sunlit_core::{BBox, Gray8, Image, ImageView, Rgb8};

/// What the light does to a colour camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LightingCondition {
    /// Too little light: gradients drown in shot and read noise.
    Dark,
    /// None of the others: what the detector was trained on.
    Normal,
    /// A bright source in or near the view (sun, lamp, sky behind the subject): clipped blobs, lifted blacks.
    Glare,
    /// Much of the image clipped.
    Overexposed,
}

impl LightingCondition {
    /// Every condition, in the order of per-condition arrays (e.g. `AdaptiveOptions::hit_offset`).
    pub const ALL: [LightingCondition; 4] = [
        LightingCondition::Dark,
        LightingCondition::Normal,
        LightingCondition::Glare,
        LightingCondition::Overexposed,
    ];
    /// The snake_case name serde writes (`"dark"`, `"normal"`, `"glare"`, `"overexposed"`).
    pub fn name(self) -> &'static str {
        match self {
            LightingCondition::Dark => "dark",
            LightingCondition::Normal => "normal",
            LightingCondition::Glare => "glare",
            LightingCondition::Overexposed => "overexposed",
        }
    }
    #[cfg(feature = "detector")]
    pub(crate) fn index(self) -> usize {
        self as usize
    }
}

/// A connected bright, clipped area (coarse: cells of a few pixels), in image pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GlareRegion {
    /// Bounding box of the region's cells, image pixels.
    pub bbox: BBox,
    /// Share of the image's cells that belong to the region.
    pub share: f64,
}

/// Lighting statistics of one frame. Luma is BT.601 (0..=255). Every value is finite, for any input.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LightingStats {
    /// Mean luma of the sampled pixels (0..=255).
    pub mean_luminance: f64,
    /// Exposure in stops relative to a mid-grey (18 %) mean in linear light: −3 is three stops under.
    pub exposure_ev: f64,
    /// 1st luma percentile.
    pub p01: f64,
    /// Median luma.
    pub p50: f64,
    /// 99th luma percentile.
    pub p99: f64,
    /// Noise σ of the luma in grey levels (Immerkær's estimate over the whole frame; texture adds to it).
    pub noise_sigma: f64,
    /// Sensor noise σ of the luma in grey levels, from the flattest tenth of the frame: Immerkær's estimate in
    /// small tiles (none with clipped or crushed pixels), their 10th percentile, scaled to read σ on pure noise.
    /// Texture hardly reaches it: a clean photograph reads well under 1, a camera's shot noise 1.5 and up.
    pub noise_floor: f64,
    /// The same estimate at twice the pixel scale (luma binned 2x2, the result doubled): white noise reads as
    /// `noise_floor`, noise a camera's demosaicing, noise reduction and JPEG have smeared over neighbouring
    /// pixels reads higher. A frame the camera's gain brightened after too little light is noisy here.
    pub noise_coarse: f64,
    /// Share of sampled pixels with a channel at ≥ 250 (clipped highlights).
    pub clipped_share: f64,
    /// Share of sampled pixels with luma ≤ 5 (crushed shadows).
    pub crushed_share: f64,
    /// Share of the image in [`GlareRegion`]s.
    pub glare_share: f64,
    /// The largest glare regions (at most 16), largest first.
    pub glare_regions: Vec<GlareRegion>,
    /// Width of the analysed image, pixels.
    pub width: usize,
    /// Height of the analysed image, pixels.
    pub height: usize,
    /// Pixels sampled.
    pub samples: usize,
    /// Which coarse cells are mostly clipped (for [`LightingStats::glare_overlap`]).
    #[serde(skip)]
    cells: CellMap,
}

#[derive(Debug, Clone, PartialEq, Default)]
struct CellMap {
    nx: usize,
    ny: usize,
    cell_px: f64,
    bright: Vec<bool>,
}

const MAX_SAMPLES: usize = 16_384;
/// Grey levels per unit of [`LightingSpec::confidence`].
const LEVELS: f64 = 16.0;
const CLIP: u8 = 250;
const CRUSH: u8 = 5;
/// Cells are CELL x CELL samples.
const CELL: usize = 4;

enum Src<'a> {
    Rgb(&'a [u8]),
    Gray(&'a [u8]),
}

impl Src<'_> {
    /// Luma of pixel `i`, and whether a channel of it is clipped.
    fn luma_clipped(&self, i: usize) -> (u8, bool) {
        match self {
            Src::Rgb(d) => {
                let p = &d[i * 3..i * 3 + 3];
                (luma(p[0], p[1], p[2]), p[0].max(p[1]).max(p[2]) >= CLIP)
            }
            Src::Gray(d) => (d[i], d[i] >= CLIP),
        }
    }
}

impl LightingStats {
    /// Measures a colour frame (errors only for an image with no pixels).
    ///
    /// ```
    /// use sunlit_core::{Image, Rgb8};
    /// use sunlit_light::{LightingCondition, LightingSpec, LightingStats};
    /// let night = Image::<Rgb8>::filled(640, 480, 3);
    /// let s = LightingStats::measure(&night).unwrap();
    /// assert_eq!((s.mean_luminance, s.crushed_share), (3.0, 1.0));
    /// assert_eq!(LightingSpec::default().classify(&s), LightingCondition::Dark);
    /// ```
    pub fn measure(image: &Image<Rgb8>) -> Result<Self, LightError> {
        Self::measure_view(image.view())
    }

    /// Measures a grey frame.
    pub fn measure_gray(image: &Image<Gray8>) -> Result<Self, LightError> {
        Self::measure_gray_view(image.view())
    }

    /// [`LightingStats::measure`] on borrowed pixels (read in place, not copied).
    pub fn measure_view(image: ImageView<'_, Rgb8>) -> Result<Self, LightError> {
        let (w, h) = image.size();
        nonempty("colour image for lighting", w, h)?;
        Ok(measure(Src::Rgb(image.as_slice()), w, h))
    }

    /// [`LightingStats::measure_gray`] on borrowed pixels (read in place, not copied).
    pub fn measure_gray_view(image: ImageView<'_, Gray8>) -> Result<Self, LightError> {
        let (w, h) = image.size();
        nonempty("grey image for lighting", w, h)?;
        Ok(measure(Src::Gray(image.as_slice()), w, h))
    }

    /// Noise the camera smeared into blotches, relative to the frame's range: coarse-scale noise beyond the
    /// whole frame's fine-scale activity, `max(noise_coarse − noise_sigma, 0) / (p99 − p01)`. Smoothing removes
    /// white noise (which reads about equal at both scales, so ≈ 0 here) but not blotches a few pixels wide.
    pub fn blotch_noise(&self) -> f64 {
        (self.noise_coarse - self.noise_sigma).max(0.0) / (self.p99 - self.p01).max(1.0)
    }

    /// Share of `b` (image pixels) that is glare: of the coarse cells whose centre lies in `b`, the share that
    /// is mostly clipped (0 for a box with no cell centre inside).
    pub fn glare_overlap(&self, b: &BBox) -> f64 {
        let m = &self.cells;
        if m.nx == 0 || !(b.w > 0.0 && b.h > 0.0) || m.cell_px <= 0.0 {
            return 0.0;
        }
        let first = |lo: f64| ((lo / m.cell_px - 0.5).ceil().max(0.0)) as usize;
        let last =
            |hi: f64, n: usize| (((hi / m.cell_px - 0.5).floor()) as isize).min(n as isize - 1);
        let (x0, x1) = (first(b.x), last(b.right(), m.nx));
        let (y0, y1) = (first(b.y), last(b.bottom(), m.ny));
        let (mut n, mut k) = (0usize, 0usize);
        for y in y0 as isize..=y1 {
            for x in x0 as isize..=x1 {
                n += 1;
                k += usize::from(m.bright[y as usize * m.nx + x as usize]);
            }
        }
        if n == 0 {
            0.0
        } else {
            k as f64 / n as f64
        }
    }
}

fn measure(src: Src<'_>, w: usize, h: usize) -> LightingStats {
    let stride = ((w * h) as f64 / MAX_SAMPLES as f64).sqrt().ceil().max(1.0) as usize;
    let at = |x: usize, y: usize| -> (i32, bool) {
        let (l, c) = src.luma_clipped(y * w + x);
        (l as i32, c)
    };
    let l_at = |x: usize, y: usize| at(x, y).0;
    // Samples start half a stride in, but never past a thin image's last pixel.
    let (sx, sy) = ((stride / 2).min(w - 1), (stride / 2).min(h - 1));
    let (nx, ny) = ((w - sx).div_ceil(stride), (h - sy).div_ceil(stride));
    let (cx, cy) = (nx.div_ceil(CELL), ny.div_ceil(CELL));
    let mut cell_clip = vec![0u16; cx * cy];
    let mut cell_n = vec![0u16; cx * cy];
    let mut hist = [0u32; 256];
    let (mut n, mut clipped) = (0usize, 0usize);
    let (mut lap_sum, mut lap_n) = (0u64, 0usize);
    for (iy, y) in (sy..h).step_by(stride).enumerate() {
        for (ix, x) in (sx..w).step_by(stride).enumerate() {
            let (l, c) = at(x, y);
            hist[l as usize] += 1;
            n += 1;
            clipped += usize::from(c);
            let k = (iy / CELL) * cx + ix / CELL;
            cell_clip[k] += u16::from(c);
            cell_n[k] += 1;
            // The noise estimate needs 9 pixels per sample: a quarter of the samples is plenty.
            if ix % 2 == 0 && iy % 2 == 0 && x >= 1 && y >= 1 && x + 1 < w && y + 1 < h && !c {
                let v = immerkaer(|dx, dy| l_at(x + dx - 1, y + dy - 1));
                lap_sum += v.unsigned_abs() as u64;
                lap_n += 1;
            }
        }
    }
    let nf = n.max(1) as f64;
    let lin = srgb_to_linear_lut();
    let (mut sum, mut sum_lin) = (0u64, 0f64);
    for (v, &c) in hist.iter().enumerate() {
        sum += v as u64 * c as u64;
        sum_lin += lin[v] as f64 * c as f64;
    }
    let pct = |q: f64| -> f64 {
        let target = (q * nf).ceil().max(1.0) as u64;
        let mut acc = 0u64;
        for (v, &c) in hist.iter().enumerate() {
            acc += c as u64;
            if acc >= target {
                return v as f64;
            }
        }
        255.0
    };
    let noise_sigma = if lap_n == 0 {
        0.0
    } else {
        (std::f64::consts::PI / 2.0).sqrt() / 6.0 * lap_sum as f64 / lap_n as f64
    };
    let bright: Vec<bool> = cell_clip
        .iter()
        .zip(&cell_n)
        .map(|(&c, &k)| k > 0 && 2 * c >= k)
        .collect();
    let regions = glare_regions(&bright, cx, cy, stride, w, h);
    let cells = (cx * cy).max(1) as f64;
    let glare_cells: usize = regions.iter().map(|r| r.1).sum();
    let mut glare_regions: Vec<GlareRegion> = regions
        .into_iter()
        .map(|(bbox, k)| GlareRegion {
            bbox,
            share: k as f64 / cells,
        })
        .collect();
    glare_regions.truncate(16);
    LightingStats {
        mean_luminance: sum as f64 / nf,
        // Floor at 1/4096 of full scale so a black frame has a finite exposure (−9.5 stops).
        exposure_ev: ((sum_lin / nf).max(1.0 / 4096.0) / 0.18).log2(),
        p01: pct(0.01),
        p50: pct(0.5),
        p99: pct(0.99),
        noise_sigma,
        noise_floor: noise_floor(&src, w, h, 1),
        noise_coarse: 2.0 * noise_floor(&src, w, h, 2),
        clipped_share: clipped as f64 / nf,
        crushed_share: hist[..=CRUSH as usize].iter().sum::<u32>() as f64 / nf,
        glare_share: glare_cells as f64 / cells,
        glare_regions,
        width: w,
        height: h,
        samples: n,
        cells: CellMap {
            nx: cx,
            ny: cy,
            cell_px: (CELL * stride) as f64,
            bright,
        },
    }
}

/// Immerkær's mask [1 −2 1; −2 4 −2; 1 −2 1] over the 3x3 neighbourhood `at(dx, dy)` (dx, dy in 0..3): blind to
/// linear gradients, so what it sees is noise (and texture). σ ≈ √(π/2) / 6 · mean |response|.
fn immerkaer(at: impl Fn(usize, usize) -> i32) -> i32 {
    at(0, 0) - 2 * at(1, 0) + at(2, 0) - 2 * at(0, 1) + 4 * at(1, 1) - 2 * at(2, 1) + at(0, 2)
        - 2 * at(1, 2)
        + at(2, 2)
}

/// Tile side of [`LightingStats::noise_floor`] and the number of tiles aimed at (a few hundred: the 10th
/// percentile is then stable, and the cost is ~20k pixels whatever the frame size).
const NOISE_TILE: usize = 8;
const NOISE_TILES: usize = 512;
/// On pure Gaussian noise the 10th percentile of 8x8-tile estimates reads 0.75 σ (36 correlated values each).
const NOISE_FLOOR_BIAS: f64 = 0.75;

/// Immerkær's estimate in tiles of `NOISE_TILE` x `NOISE_TILE` cells of `scale` x `scale` pixels (each cell the
/// sum of its pixels' luma, the estimate divided back to one pixel's units), the 10th percentile of the tiles.
fn noise_floor(src: &Src<'_>, w: usize, h: usize, scale: usize) -> f64 {
    const T: usize = NOISE_TILE;
    let side = T * scale;
    if w < side || h < side {
        return 0.0;
    }
    // About the same number of pixels read at every scale.
    let tiles = NOISE_TILES / (scale * scale);
    let spacing = (((w * h) as f64 / tiles as f64).sqrt().ceil() as usize).max(side);
    let mut tile = [0i32; T * T];
    let mut est = Vec::with_capacity(tiles * 2);
    for ty in (0..=h - side).step_by(spacing) {
        'tile: for tx in (0..=w - side).step_by(spacing) {
            for y in 0..T {
                for x in 0..T {
                    let mut sum = 0i32;
                    for dy in 0..scale {
                        for dx in 0..scale {
                            let (l, clip) =
                                src.luma_clipped((ty + y * scale + dy) * w + tx + x * scale + dx);
                            // Clipped and crushed pixels have lost their noise: such a tile would read flat.
                            if clip || l <= CRUSH {
                                continue 'tile;
                            }
                            sum += l as i32;
                        }
                    }
                    tile[y * T + x] = sum;
                }
            }
            let mut sum = 0u32;
            for y in 1..T - 1 {
                for x in 1..T - 1 {
                    sum += immerkaer(|dx, dy| tile[(y + dy - 1) * T + x + dx - 1]).unsigned_abs();
                }
            }
            est.push(sum as f64 / ((T - 2) * (T - 2) * scale * scale) as f64);
        }
    }
    if est.is_empty() {
        return 0.0;
    }
    let k = (est.len() - 1) / 10;
    let (_, tenth, _) = est.select_nth_unstable_by(k, f64::total_cmp);
    (std::f64::consts::PI / 2.0).sqrt() / 6.0 * *tenth / NOISE_FLOOR_BIAS
}

/// Connected (4-neighbour) groups of cells at least half clipped: (bbox in pixels, cells), largest first.
fn glare_regions(
    bright: &[bool],
    cx: usize,
    cy: usize,
    stride: usize,
    w: usize,
    h: usize,
) -> Vec<(BBox, usize)> {
    let mut seen = vec![false; bright.len()];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    let cell_px = (CELL * stride) as f64;
    for start in 0..bright.len() {
        if !bright[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let (mut x0, mut y0, mut x1, mut y1, mut count) = (usize::MAX, usize::MAX, 0, 0, 0);
        while let Some(k) = stack.pop() {
            let (x, y) = (k % cx, k / cx);
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            count += 1;
            let mut push = |j: usize| {
                if bright[j] && !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            };
            if x > 0 {
                push(k - 1);
            }
            if x + 1 < cx {
                push(k + 1);
            }
            if y > 0 {
                push(k - cx);
            }
            if y + 1 < cy {
                push(k + cx);
            }
        }
        let bx = x0 as f64 * cell_px;
        let by = y0 as f64 * cell_px;
        let bw = ((x1 + 1) as f64 * cell_px).min(w as f64) - bx;
        let bh = ((y1 + 1) as f64 * cell_px).min(h as f64) - by;
        out.push((BBox::new(bx, by, bw.max(1.0), bh.max(1.0)), count));
    }
    out.sort_by_key(|r| std::cmp::Reverse(r.1));
    out
}

/// Thresholds of [`LightingCondition`] and the colour weight per condition, as read from a config file;
/// validate with [`LightingSpec::new`]. IR, actively lit, always weighs 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LightingOptions {
    /// Overexposed when more than this share is clipped ...
    pub overexposed_share: f64,
    /// ... or the median luma is above this.
    pub overexposed_median: f64,
    /// Dark when the exposure is below this many stops (relative to mid-grey) ...
    pub dark_ev: f64,
    /// ... and the 99th percentile is below this (a frame with bright highlights is not dark) ...
    pub dark_p99: f64,
    /// ... or it is photon-starved however bright it looks: the camera's gain made up for too little light and its
    /// noise reduction smeared the noise into blotches, leaving coarse noise ([`LightingStats::noise_coarse`])
    /// above `dark_noise` and at least `dark_smear` times the frame's fine-scale activity (`noise_sigma`, which
    /// the noise reduction flattened). White sensor noise reads about equal at both scales, texture more at the
    /// fine one. The gain brings a starved frame up to mid grey at most, so it is no brighter than
    /// `dark_noise_ev` stops.
    pub dark_noise: f64,
    /// See `dark_noise`: the least ratio of coarse noise to fine-scale activity of a photon-starved frame.
    pub dark_smear: f64,
    /// See `dark_noise`: the most exposure (stops relative to mid-grey) of a photon-starved frame.
    pub dark_noise_ev: f64,
    /// Glare when blacks are lifted by veiling glare (1st percentile above this) ...
    pub veil_p01: f64,
    /// ... and a bright source is in view: more than this share clipped ...
    pub glare_share: f64,
    /// ... or the 99th percentile at least this. (Flat overcast light lifts blacks too, but has no highlights.)
    pub glare_p99: f64,
    /// Colour's weight (0..=1) in a dark frame; 0 skips colour detection there.
    pub color_weight_dark: f64,
    /// Colour's weight (0..=1) in a glare frame.
    pub color_weight_glare: f64,
    /// Colour's weight (0..=1) in an overexposed frame.
    pub color_weight_overexposed: f64,
}

impl Default for LightingOptions {
    fn default() -> Self {
        Self {
            // Fitted on the simulated validation set (`sunlit eval --simulate all`, seed 0, first 40 images);
            // checked on other images and seeds.
            overexposed_share: 0.25,
            overexposed_median: 190.0,
            dark_ev: -1.5,
            dark_p99: 150.0,
            // Set so that white noise (model A: coarse / fine ≤ 1.3 on its training scenes) and texture (raw
            // photographs ≤ 1.5) never pass; model B's training night frames pass 56 of 60. The exposure bound
            // (model B's night frames ≤ +0.14 stops) keeps out bright, coarsely textured photos (OpenCV's aloeR,
            // +1.2 stops, reads 2.8).
            dark_noise: 1.0,
            dark_smear: 2.5,
            dark_noise_ev: 0.5,
            veil_p01: 35.0,
            glare_share: 0.005,
            glare_p99: 240.0,
            // Tuned on the training-split scenes with the adaptive colour detector (`sunlit eval --simulate all
            // --ir`): it beats or nearly matches IR in every simulated condition, and the pair is best with
            // colour at full weight throughout (RESULTS.md).
            // Set the dark weight to 0 to skip colour detection in the dark when CPU is short.
            color_weight_dark: 1.0,
            color_weight_glare: 1.0,
            color_weight_overexposed: 1.0,
        }
    }
}

/// A validated lighting configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct LightingSpec {
    o: LightingOptions,
}

/// How much each modality counts in a frame (0 = ignore, and no need to run its detector).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ModalityWeights {
    /// Weight of the colour camera's detections, 0..=1.
    pub color: f64,
    /// Weight of the IR detections, 0..=1 (always 1: the ToF camera lights its own scene).
    pub ir: f64,
}

impl LightingSpec {
    /// Checks every threshold (luma in 0..=255, shares and weights in 0..=1, stops in −12..=12).
    pub fn new(o: LightingOptions) -> Result<Self, LightError> {
        check_range("overexposed_median", o.overexposed_median, 0.0, 255.0)?;
        check_range("dark_p99", o.dark_p99, 0.0, 255.0)?;
        check_range("veil_p01", o.veil_p01, 0.0, 255.0)?;
        check_range("glare_p99", o.glare_p99, 0.0, 256.0)?;
        check_range("dark_ev", o.dark_ev, -12.0, 12.0)?;
        check_range("dark_noise", o.dark_noise, 0.01, 255.0)?;
        check_range("dark_smear", o.dark_smear, 0.01, 1e3)?;
        check_range("dark_noise_ev", o.dark_noise_ev, -12.0, 12.0)?;
        for (f, v) in [
            ("overexposed_share", o.overexposed_share),
            ("glare_share", o.glare_share),
            ("color_weight_dark", o.color_weight_dark),
            ("color_weight_glare", o.color_weight_glare),
            ("color_weight_overexposed", o.color_weight_overexposed),
        ] {
            check_range(f, v, 0.0, 1.0)?;
        }
        if o.glare_share > o.overexposed_share {
            return Err(LightError::InvalidSpec {
                field: "glare_share",
                reason: "must not exceed overexposed_share".into(),
            });
        }
        Ok(Self { o })
    }

    /// The validated thresholds and weights.
    pub fn options(&self) -> &LightingOptions {
        &self.o
    }

    /// The condition of a frame with statistics `s`.
    pub fn classify(&self, s: &LightingStats) -> LightingCondition {
        self.decide(s).0
    }

    /// How sure [`LightingSpec::classify`] is: the distance of the deciding statistics from the thresholds they
    /// were compared with, each in its own unit (a stop of exposure, 16 grey levels, a factor of 2 in a share
    /// or a noise level), the smallest over the tests that decided (0 on a threshold). A frame at 0.1 is a
    /// tenth of a stop, or 1.6 grey levels, from being called something else.
    pub fn confidence(&self, s: &LightingStats) -> f64 {
        self.decide(s).1
    }

    /// Dark by light (exposure and highlights), not only by noise: the frames whose tones need stretching.
    pub fn dim(&self, s: &LightingStats) -> bool {
        self.dark_by_light(s) > 0.0
    }

    fn dark_by_light(&self, s: &LightingStats) -> f64 {
        let o = &self.o;
        (o.dark_ev - s.exposure_ev).min((o.dark_p99 - s.p99) / LEVELS)
    }

    /// The condition and its confidence. Every test is a margin, positive when it holds; `and` is the
    /// smaller, `or` the larger margin, so the margin's size is the distance to the test's flipping.
    fn decide(&self, s: &LightingStats) -> (LightingCondition, f64) {
        let o = &self.o;
        let stops = |v: f64, t: f64| (v.max(1e-6) / t).log2();
        let over = stops(s.clipped_share, o.overexposed_share)
            .max((s.p50 - o.overexposed_median) / LEVELS);
        let starved = stops(s.noise_coarse, o.dark_noise)
            .min(stops(
                s.noise_coarse / s.noise_sigma.max(1e-3),
                o.dark_smear,
            ))
            .min(o.dark_noise_ev - s.exposure_ev);
        let dark = self.dark_by_light(s).max(starved);
        // "At least glare_p99": p99 is a whole grey level.
        let glare = ((s.p01 - o.veil_p01) / LEVELS)
            .min(stops(s.clipped_share, o.glare_share).max((s.p99 - o.glare_p99 + 0.5) / LEVELS));
        let mut sure = f64::INFINITY;
        for (m, c) in [
            (over, LightingCondition::Overexposed),
            (dark, LightingCondition::Dark),
            (glare, LightingCondition::Glare),
        ] {
            sure = sure.min(m.abs());
            if m > 0.0 {
                return (c, sure);
            }
        }
        (LightingCondition::Normal, sure)
    }

    /// Modality weights for condition `c`.
    pub fn weights(&self, c: LightingCondition) -> ModalityWeights {
        let o = &self.o;
        let color = match c {
            LightingCondition::Dark => o.color_weight_dark,
            LightingCondition::Normal => 1.0,
            LightingCondition::Glare => o.color_weight_glare,
            LightingCondition::Overexposed => o.color_weight_overexposed,
        };
        ModalityWeights { color, ir: 1.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg_noise(w: usize, h: usize, base: f64, sigma: f64) -> Image<Rgb8> {
        let mut s = 12345u64;
        let mut u = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut data = Vec::with_capacity(w * h * 3);
        for _ in 0..w * h {
            let g: f64 = (0..12).map(|_| u()).sum::<f64>() - 6.0;
            let v = (base + sigma * g).round().clamp(0.0, 255.0) as u8;
            data.extend_from_slice(&[v, v, v]);
        }
        Image::from_vec(w, h, data).unwrap()
    }

    #[test]
    fn noise_floor_reads_sensor_noise_and_ignores_texture() {
        for sigma in [2.0, 8.0] {
            let s = LightingStats::measure(&lcg_noise(320, 240, 120.0, sigma)).unwrap();
            assert!(
                (s.noise_floor - sigma).abs() < 0.15 * sigma + 0.3,
                "{sigma}: {s:?}"
            );
        }
        // Texture without noise over the right half. The whole-frame estimate sees it, the floor (the flat
        // left half) does not.
        let mut bars = lcg_noise(320, 240, 100.0, 0.0);
        for y in 0..240 {
            for x in 160..320 {
                let v = 60 + 20 * ((x * x * 7 + y * y * 13 + x * y * 3) % 7) as u8;
                bars.as_mut_slice()[(y * 320 + x) * 3..][..3].fill(v);
            }
        }
        let s = LightingStats::measure(&bars).unwrap();
        assert!(s.noise_sigma > 5.0 && s.noise_floor < 0.1, "{s:?}");
        // Clipped and crushed tiles are left out; all of them gone leaves 0; tiny frames read 0.
        let white = LightingStats::measure(&Image::<Rgb8>::filled(64, 64, 255)).unwrap();
        assert_eq!(white.noise_floor, 0.0);
        assert_eq!(
            LightingStats::measure(&Image::<Rgb8>::filled(5, 3, 90))
                .unwrap()
                .noise_floor,
            0.0
        );
    }

    #[test]
    fn noise_estimate_is_close() {
        for sigma in [2.0, 8.0] {
            let s = LightingStats::measure(&lcg_noise(320, 240, 120.0, sigma)).unwrap();
            assert!(
                (s.noise_sigma - sigma).abs() < 0.15 * sigma + 0.3,
                "{sigma}: {s:?}"
            );
            assert!((s.mean_luminance - 120.0).abs() < 1.0);
        }
        let ramp = Image::<Rgb8>::from_vec(
            256,
            8,
            (0..256 * 8).flat_map(|i| [(i % 256) as u8; 3]).collect(),
        )
        .unwrap();
        assert!(LightingStats::measure(&ramp).unwrap().noise_sigma < 0.5);
    }

    #[test]
    fn percentiles_exposure_and_shares() {
        let mid = LightingStats::measure(&Image::filled(100, 100, 118)).unwrap();
        assert_eq!((mid.p01, mid.p50, mid.p99), (118.0, 118.0, 118.0));
        assert!(mid.exposure_ev.abs() < 0.05, "{}", mid.exposure_ev);
        let black = LightingStats::measure(&Image::filled(64, 64, 0)).unwrap();
        assert!(black.exposure_ev.is_finite() && black.exposure_ev < -9.0);
        assert_eq!(black.crushed_share, 1.0);
        let white = LightingStats::measure_gray(&Image::filled(64, 64, 255)).unwrap();
        assert_eq!(white.clipped_share, 1.0);
        assert_eq!(white.glare_regions.len(), 1);
        assert!((white.glare_share - 1.0).abs() < 1e-9);
        assert!(LightingStats::measure(&Image::new(0, 4)).is_err());
    }

    #[test]
    fn a_clipped_blob_is_one_glare_region_where_it_is() {
        let img = Image::<Rgb8>::from_vec(
            640,
            480,
            (0..640 * 480)
                .flat_map(|i| {
                    let (x, y) = (i % 640, i / 640);
                    let sun = (x as i64 - 500).pow(2) + (y as i64 - 100).pow(2) < 40 * 40;
                    if sun {
                        [255u8; 3]
                    } else {
                        [100, 110, 90]
                    }
                })
                .collect(),
        )
        .unwrap();
        let s = LightingStats::measure(&img).unwrap();
        assert_eq!(s.glare_regions.len(), 1, "{s:?}");
        let g = s.glare_regions[0].bbox;
        let (cx, cy) = g.center();
        assert!(
            (cx - 500.0).abs() < 20.0 && (cy - 100.0).abs() < 20.0,
            "{g:?}"
        );
        assert!(s.glare_overlap(&BBox::new(480.0, 80.0, 40.0, 40.0)) > 0.99);
        assert!(s.glare_overlap(&g) > 0.5);
        assert_eq!(s.glare_overlap(&BBox::new(0.0, 300.0, 50.0, 100.0)), 0.0);
        assert_eq!(
            LightingSpec::default().classify(&s),
            LightingCondition::Glare
        );
    }

    #[test]
    fn confidence_is_the_distance_to_the_nearest_threshold() {
        let spec = LightingSpec::default();
        let at = |v: u8| {
            let s = LightingStats::measure(&Image::filled(64, 64, v)).unwrap();
            (spec.classify(&s), spec.confidence(&s))
        };
        // Median 191 and 200 against the overexposed median 190: 1 and 10 grey levels, in units of 16.
        assert_eq!(at(191), (LightingCondition::Overexposed, 1.0 / 16.0));
        assert_eq!(at(200), (LightingCondition::Overexposed, 10.0 / 16.0));
        // Mid grey: normal, and the nearest threshold is the exposure, 1.5 stops away from dark.
        let (c, k) = at(118);
        assert_eq!(c, LightingCondition::Normal);
        assert!((k - 1.5).abs() < 0.02, "{k}");
    }

    #[test]
    fn conditions_and_weights() {
        let spec = LightingSpec::default();
        let half = Image::<Rgb8>::from_vec(
            200,
            100,
            (0..200 * 100)
                .flat_map(|i| if i % 200 < 100 { [255u8; 3] } else { [90; 3] })
                .collect(),
        )
        .unwrap();
        let s = LightingStats::measure(&half).unwrap();
        assert!((s.clipped_share - 0.5).abs() < 0.03, "{s:?}");
        assert_eq!(spec.classify(&s), LightingCondition::Overexposed);
        assert_eq!(spec.weights(LightingCondition::Overexposed).color, 1.0);
        let no_color_in_the_dark = LightingSpec::new(LightingOptions {
            color_weight_dark: 0.0,
            ..LightingOptions::default()
        })
        .unwrap();
        assert_eq!(
            no_color_in_the_dark.weights(LightingCondition::Dark).color,
            0.0
        );
        assert_eq!(
            no_color_in_the_dark
                .weights(LightingCondition::Normal)
                .color,
            1.0
        );
        assert_eq!(
            spec.classify(&LightingStats::measure(&Image::filled(50, 50, 118)).unwrap()),
            LightingCondition::Normal
        );
        let defaults = LightingOptions::default();
        assert!(LightingSpec::new(LightingOptions {
            glare_share: 0.5,
            ..defaults
        })
        .is_err());
        assert!(LightingSpec::new(LightingOptions {
            dark_ev: f64::NAN,
            ..defaults
        })
        .is_err());
    }
}
