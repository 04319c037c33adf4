//! Multi-scale detection: OpenCV's pyramid, one block map per level, SVM scoring as a dense correlation.
use rayon::prelude::*;
use sunlit_core::{BBox, Detection, Gray8, Image, ImageView, Rgb8};

use crate::error::{HogError, Result};
use crate::features::{block_map, reflect101, BlockMap, Region, Src};
use crate::group::{cv_round, group_meanshift, group_rectangles, nms, Hit, Rect};
use crate::model::Model;
use crate::params::gcd;
use crate::resize::{resize_u8, resize_u8_rect};
use crate::simd::{dot, dot4};

/// How raw multi-scale hits become detections.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Grouping {
    /// OpenCV's `groupRectangles` (HOG variant): clusters of more than `threshold` similar boxes (`eps`).
    OpenCv {
        /// A cluster needs more than this many hits to be kept (0 = no grouping: every hit kept).
        threshold: usize,
        /// Relative size and position difference under which two boxes are similar (> 0).
        eps: f64,
    },
    /// OpenCV's mean-shift grouping; modes with density above `threshold` are kept.
    MeanShift {
        /// A mode is kept when its density (the hits' scores, each weighted by a Gaussian of its distance) exceeds this.
        threshold: f64,
    },
    /// Greedy non-maximum suppression at IoU `iou`.
    Nms {
        /// A hit overlapping a kept (higher-scoring) hit by an IoU above this (0..=1) is dropped.
        iou: f64,
    },
    /// Raw hits, clipped to the image.
    None,
}

impl Default for Grouping {
    fn default() -> Self {
        Grouping::OpenCv {
            threshold: 2,
            eps: 0.2,
        }
    }
}

impl Grouping {
    /// The names [`Grouping::named`] takes.
    pub const NAMES: [&'static str; 4] = ["opencv", "meanshift", "nms", "none"];

    /// A grouping by name with its one parameter, or its default when `threshold` is `None`: `opencv`
    /// (clusters of more than `threshold` hits, a whole number; 2), `meanshift` (density; 2), `nms` (IoU; 0.5),
    /// `none`. The value is checked when the [`DetectorSpec`] is built.
    ///
    /// ```
    /// use sunlit_hog::Grouping;
    /// assert_eq!(Grouping::named("opencv", None).unwrap(), Grouping::default());
    /// assert_eq!(Grouping::named("nms", Some(0.3)).unwrap(), Grouping::Nms { iou: 0.3 });
    /// assert!(Grouping::named("opencv", Some(1.5)).is_err());
    /// assert!(Grouping::named("kmeans", None).is_err());
    /// ```
    pub fn named(name: &str, threshold: Option<f64>) -> Result<Self> {
        Ok(match name {
            "opencv" => {
                let t = threshold.unwrap_or(2.0);
                if !(t >= 0.0 && t.fract() == 0.0 && t <= 1e6) {
                    return Err(HogError::InvalidParam {
                        field: "grouping.threshold",
                        reason: format!("{t}: opencv grouping needs a whole number >= 0"),
                    });
                }
                Grouping::OpenCv {
                    threshold: t as usize,
                    eps: 0.2,
                }
            }
            "meanshift" => Grouping::MeanShift {
                threshold: threshold.unwrap_or(2.0),
            },
            "nms" => Grouping::Nms {
                iou: threshold.unwrap_or(0.5),
            },
            "none" => Grouping::None,
            other => {
                return Err(HogError::InvalidParam {
                    field: "grouping",
                    reason: format!("`{other}` is not one of {}", Self::NAMES.join(", ")),
                })
            }
        })
    }
}

/// A search region in input-image pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Roi {
    /// Left edge.
    pub x: usize,
    /// Top edge.
    pub y: usize,
    /// Width (> 0).
    pub w: usize,
    /// Height (> 0).
    pub h: usize,
}

/// Validated detection options (build with [`DetectorSpec::builder`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DetectorSpec {
    scale: f64,
    max_levels: usize,
    win_stride: (usize, usize),
    padding: (usize, usize),
    hit_threshold: f64,
    upscale: f64,
    roi: Option<Roi>,
    grouping: Grouping,
}

impl Default for DetectorSpec {
    /// OpenCV's `detectMultiScale` defaults: scale 1.05, 64 levels, stride 8x8, no padding, threshold 0, groupRectangles(2, 0.2).
    fn default() -> Self {
        Self {
            scale: 1.05,
            max_levels: 64,
            win_stride: (8, 8),
            padding: (0, 0),
            hit_threshold: 0.0,
            upscale: 1.0,
            roi: None,
            grouping: Grouping::default(),
        }
    }
}

/// Builder for [`DetectorSpec`]; every value is checked in [`DetectorSpecBuilder::build`].
///
/// ```
/// use sunlit_hog::{DetectorSpec, Grouping};
/// let spec = DetectorSpec::builder().scale(1.1).hit_threshold(0.3).grouping(Grouping::Nms { iou: 0.3 }).build().unwrap();
/// assert_eq!(spec.scale(), 1.1);
/// assert!(DetectorSpec::builder().hit_threshold(f64::NAN).build().is_err());
/// ```
#[derive(Debug, Clone, Default)]
pub struct DetectorSpecBuilder(DetectorSpec);

impl DetectorSpecBuilder {
    /// Pyramid scale step (OpenCV `scale`, > 1; 1 = single scale).
    pub fn scale(mut self, s: f64) -> Self {
        self.0.scale = s;
        self
    }
    /// At most this many pyramid levels (OpenCV `nlevels`).
    pub fn max_levels(mut self, n: usize) -> Self {
        self.0.max_levels = n;
        self
    }
    /// Window step in level pixels (OpenCV `winStride`, 1..=512 each way).
    pub fn win_stride(mut self, x: usize, y: usize) -> Self {
        self.0.win_stride = (x, y);
        self
    }
    /// Reflect-101 padding around each level (rounded up to the feature grid step, as OpenCV).
    pub fn padding(mut self, x: usize, y: usize) -> Self {
        self.0.padding = (x, y);
        self
    }
    /// Minimum window score (SVM margin) of a raw hit (OpenCV `hitThreshold`; finite).
    pub fn hit_threshold(mut self, t: f64) -> Self {
        self.0.hit_threshold = t;
        self
    }
    /// Enlarge the input by this factor first (finds people smaller than the window); results are mapped back.
    pub fn upscale(mut self, f: f64) -> Self {
        self.0.upscale = f;
        self
    }
    /// Search only windows that lie inside this region of the input image.
    pub fn roi(mut self, roi: Option<Roi>) -> Self {
        self.0.roi = roi;
        self
    }
    /// How raw hits are grouped into detections.
    pub fn grouping(mut self, g: Grouping) -> Self {
        self.0.grouping = g;
        self
    }
    /// Checks every value (scale in [1, 4], levels 1..=1024, stride 1..=512, padding at most 1024, a finite
    /// threshold, upscale in [0.1, 8], a non-empty ROI, grouping parameters) or fails with
    /// [`HogError::InvalidParam`] naming the first bad one.
    pub fn build(self) -> Result<DetectorSpec> {
        let s = self.0;
        let bad =
            |field: &'static str, reason: String| Err(HogError::InvalidParam { field, reason });
        if !(s.scale.is_finite() && s.scale >= 1.0 && s.scale <= 4.0) {
            return bad("scale", format!("{} must be in [1, 4]", s.scale));
        }
        if s.max_levels == 0 || s.max_levels > 1024 {
            return bad(
                "max_levels",
                format!("{} must be in 1..=1024", s.max_levels),
            );
        }
        if s.win_stride.0 == 0
            || s.win_stride.1 == 0
            || s.win_stride.0 > 512
            || s.win_stride.1 > 512
        {
            return bad(
                "win_stride",
                format!("{:?} must be in 1..=512", s.win_stride),
            );
        }
        if s.padding.0 > 1024 || s.padding.1 > 1024 {
            return bad("padding", format!("{:?} must be at most 1024", s.padding));
        }
        if !s.hit_threshold.is_finite() {
            return bad(
                "hit_threshold",
                format!("{} must be finite", s.hit_threshold),
            );
        }
        if !(s.upscale.is_finite() && s.upscale >= 0.1 && s.upscale <= 8.0) {
            return bad("upscale", format!("{} must be in [0.1, 8]", s.upscale));
        }
        if let Some(r) = s.roi {
            if r.w == 0 || r.h == 0 {
                return bad("roi", format!("{r:?} is empty"));
            }
        }
        match s.grouping {
            Grouping::OpenCv { eps, .. } if !(eps.is_finite() && eps > 0.0) => {
                return bad("grouping.eps", format!("{eps} must be finite and positive"))
            }
            Grouping::MeanShift { threshold } if !threshold.is_finite() => {
                return bad("grouping.threshold", format!("{threshold} must be finite"))
            }
            Grouping::Nms { iou } if !(0.0..=1.0).contains(&iou) => {
                return bad("grouping.iou", format!("{iou} must be in [0, 1]"))
            }
            _ => {}
        }
        Ok(s)
    }
}

impl DetectorSpec {
    /// A builder starting from the defaults.
    pub fn builder() -> DetectorSpecBuilder {
        DetectorSpecBuilder::default()
    }
    /// A builder holding these options, to change some of them.
    pub fn to_builder(&self) -> DetectorSpecBuilder {
        DetectorSpecBuilder(self.clone())
    }
    /// Pyramid scale step.
    pub fn scale(&self) -> f64 {
        self.scale
    }
    /// Most pyramid levels searched.
    pub fn max_levels(&self) -> usize {
        self.max_levels
    }
    /// Window step `(x, y)`, level pixels.
    pub fn win_stride(&self) -> (usize, usize) {
        self.win_stride
    }
    /// Padding `(x, y)` around each level, pixels (before rounding to the grid step).
    pub fn padding(&self) -> (usize, usize) {
        self.padding
    }
    /// Minimum raw-hit score.
    pub fn hit_threshold(&self) -> f64 {
        self.hit_threshold
    }
    /// Factor the input is enlarged by before the pyramid (1 = none).
    pub fn upscale(&self) -> f64 {
        self.upscale
    }
    /// The search region in input-image pixels; `None` = the whole image.
    pub fn roi(&self) -> Option<Roi> {
        self.roi
    }
    /// How raw hits are grouped.
    pub fn grouping(&self) -> Grouping {
        self.grouping
    }
}

/// One pyramid level: its scale and size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Level {
    /// Input size divided by the level size (1 = level 0).
    pub scale: f64,
    /// Level width, pixels.
    pub width: usize,
    /// Level height, pixels.
    pub height: usize,
}

/// OpenCV's pyramid rule: scales 1, s, s^2, ... (repeated double multiplication) while the rounded level is at
/// least the window, at most `max_levels` levels; level size `cvRound(W/scale) x cvRound(H/scale)`.
///
/// ```
/// let l = sunlit_hog::pyramid_levels(640, 480, (64, 128), 1.05, 64);
/// assert_eq!(l.len(), 28);
/// assert_eq!((l[27].width, l[27].height), (171, 129));
/// ```
pub fn pyramid_levels(
    width: usize,
    height: usize,
    window: (usize, usize),
    scale0: f64,
    max_levels: usize,
) -> Vec<Level> {
    let mut scales = Vec::new();
    let mut s = 1.0f64;
    let mut broke = false;
    for _ in 0..max_levels {
        scales.push(s);
        if cv_round(width as f64 / s) < window.0 as i64
            || cv_round(height as f64 / s) < window.1 as i64
            || scale0 <= 1.0
        {
            broke = true;
            break;
        }
        s *= scale0;
    }
    if broke {
        scales.pop(); // the level that failed the test
    }
    if scales.is_empty() {
        scales.push(1.0);
    }
    scales
        .into_iter()
        .map(|s| Level {
            scale: s,
            width: cv_round(width as f64 / s).max(0) as usize,
            height: cv_round(height as f64 / s).max(0) as usize,
        })
        .collect()
}

/// Scores of every window of one level (row-major `ny x nx`), as OpenCV's `compute` + dot on that level.
#[derive(Debug, Clone, PartialEq)]
pub struct ScoreMap {
    /// Windows per row.
    pub nx: usize,
    /// Rows of windows.
    pub ny: usize,
    /// Image coordinate of window (0, 0)'s top-left in the level (negative inside the padding).
    pub origin: (isize, isize),
    /// `nx * ny` window scores (SVM margins), row-major; window `(i, j)` sits at `origin + (i, j) * win_stride`.
    pub scores: Vec<f32>,
}

/// A raw hit before grouping: window in input-image pixels (OpenCV's integer rectangle, then undone upscale).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RawHit {
    /// The window, input-image pixels.
    pub window: BBox,
    /// Its score (SVM margin).
    pub score: f64,
    /// Scale of the pyramid level it was found at (1 = level 0, the input after upscale).
    pub scale: f64,
}

/// How far around a known person box [`Detector::score_around_rgb`] looks, and at how many pyramid levels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AroundSpec {
    margin: f64,
    levels: usize,
}

impl Default for AroundSpec {
    /// A quarter of the window each side, the two levels that bracket the box's scale.
    fn default() -> Self {
        Self {
            margin: 0.25,
            levels: 2,
        }
    }
}

impl AroundSpec {
    /// `margin`: how far windows may sit from where the box puts them, as a share of the window size (0–2);
    /// `levels`: 1 (the level nearest the box's scale) or 2 (the two that bracket it).
    pub fn new(margin: f64, levels: usize) -> Result<Self> {
        if !(margin.is_finite() && (0.0..=2.0).contains(&margin)) {
            return Err(HogError::InvalidParam {
                field: "around.margin",
                reason: format!("{margin} must be in [0, 2]"),
            });
        }
        if !(1..=2).contains(&levels) {
            return Err(HogError::InvalidParam {
                field: "around.levels",
                reason: format!("{levels} must be 1 or 2"),
            });
        }
        Ok(Self { margin, levels })
    }
    /// How far windows may sit from the box's position, as a share of the window size.
    pub fn margin(&self) -> f64 {
        self.margin
    }
    /// Pyramid levels scored: 1 or 2.
    pub fn levels(&self) -> usize {
        self.levels
    }
}

/// The windows scored at one pyramid level around a box: `map` holds them (its origin in level pixels), and
/// window `(i, j)` of `map` is window `(first.0 + i, first.1 + j)` of the whole level's grid
/// ([`Detector::level_scores_rgb`]), with the same score.
#[derive(Debug, Clone, PartialEq)]
pub struct AroundLevel {
    /// Index of the pyramid level.
    pub level: usize,
    /// Its scale (as [`Level::scale`]).
    pub scale: f64,
    /// Grid position `(column, row)` in the whole level of the map's window (0, 0).
    pub first: (usize, usize),
    /// The scores of the windows around the box.
    pub map: ScoreMap,
}

/// What HOG says around one box: the best window (input-image pixels; `None` when no window fits there) and
/// every window scored.
#[derive(Debug, Clone, PartialEq)]
pub struct AroundScores {
    /// The highest-scoring window (input-image pixels); `None` when no window fits around the box.
    pub best: Option<RawHit>,
    /// The windows scored, one entry per level looked at.
    pub levels: Vec<AroundLevel>,
}

/// A people detector: a [`Model`] and a [`DetectorSpec`].
///
/// ```
/// use sunlit_core::{Image, Gray8};
/// use sunlit_hog::{Detector, DetectorSpec, Model};
/// let det = Detector::new(Model::builtin("opencv-default").unwrap(), DetectorSpec::default()).unwrap();
/// let img = Image::<Gray8>::from_fn(160, 200, |x, y| ((x * 31 + y * 17) % 251) as u8);
/// let found = det.detect_gray(&img).unwrap();
/// assert!(found.len() < 5);
/// assert!(det.detect_gray(&Image::<Gray8>::new(32, 32)).is_err());
/// ```
#[derive(Debug, Clone)]
pub struct Detector {
    model: Model,
    spec: DetectorSpec,
    /// Weights re-laid row-major by block (`by`, `bx`, value) so a window row is one contiguous dot.
    rows: Vec<f32>,
    step: (usize, usize),
    padding: (usize, usize),
}

enum Input<'a> {
    Gray(&'a Image<Gray8>),
    Rgb(&'a Image<Rgb8>),
    /// Borrowed pixels: the data, `(width, height)` and channels (1 grey, 3 RGB).
    Pixels(&'a [u8], (usize, usize), usize),
}

impl Input<'_> {
    fn size(&self) -> (usize, usize) {
        match self {
            Input::Gray(i) => i.size(),
            Input::Rgb(i) => i.size(),
            Input::Pixels(_, size, _) => *size,
        }
    }
    fn data(&self) -> (&[u8], usize) {
        match self {
            Input::Gray(i) => (i.as_slice(), 1),
            Input::Rgb(i) => (i.as_slice(), 3),
            Input::Pixels(d, _, ch) => (d, *ch),
        }
    }
}

fn src(data: &[u8], ch: usize) -> Src<'_> {
    if ch == 1 {
        Src::Gray(data)
    } else {
        Src::Rgb(data)
    }
}

impl Detector {
    /// A detector of `model` searching as `spec` says (the padding rounded up to the feature grid step).
    pub fn new(model: Model, spec: DetectorSpec) -> Result<Self> {
        let hs = model.spec();
        let bs = hs.params().block_stride;
        let step = (gcd(spec.win_stride.0, bs.0), gcd(spec.win_stride.1, bs.1));
        let align = |p: usize, s: usize| p.div_ceil(s) * s;
        let padding = (align(spec.padding.0, step.0), align(spec.padding.1, step.1));
        let (nbx, nby) = hs.blocks_per_window();
        let l = hs.block_len();
        let w = model.weights();
        let mut rows = vec![0f32; w.len()];
        for by in 0..nby {
            for bx in 0..nbx {
                let s = (bx * nby + by) * l;
                let d = (by * nbx + bx) * l;
                rows[d..d + l].copy_from_slice(&w[s..s + l]);
            }
        }
        Ok(Self {
            model,
            spec,
            rows,
            step,
            padding,
        })
    }

    /// The SVM model.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// The search options.
    pub fn spec(&self) -> &DetectorSpec {
        &self.spec
    }

    /// People in a grey image (input-image coordinates).
    pub fn detect_gray(&self, img: &Image<Gray8>) -> Result<Vec<Detection>> {
        self.detect(Input::Gray(img))
    }
    /// People in a colour image (per pixel, the channel with the strongest gradient is used).
    pub fn detect_rgb(&self, img: &Image<Rgb8>) -> Result<Vec<Detection>> {
        self.detect(Input::Rgb(img))
    }
    /// [`Detector::detect_gray`] on borrowed pixels (read in place, not copied).
    pub fn detect_gray_view(&self, img: ImageView<'_, Gray8>) -> Result<Vec<Detection>> {
        self.detect(Input::Pixels(img.as_slice(), img.size(), 1))
    }
    /// [`Detector::detect_rgb`] on borrowed pixels (read in place, not copied).
    pub fn detect_rgb_view(&self, img: ImageView<'_, Rgb8>) -> Result<Vec<Detection>> {
        self.detect(Input::Pixels(img.as_slice(), img.size(), 3))
    }
    /// Raw multi-scale hits (no grouping, not clipped), level by level.
    pub fn raw_hits_gray(&self, img: &Image<Gray8>) -> Result<Vec<RawHit>> {
        self.raw(Input::Gray(img))
    }
    /// [`Detector::raw_hits_gray`] on a colour image.
    pub fn raw_hits_rgb(&self, img: &Image<Rgb8>) -> Result<Vec<RawHit>> {
        self.raw(Input::Rgb(img))
    }
    /// Window scores of pyramid level `level` (0 = the input, after upscale), no ROI.
    pub fn level_scores_gray(&self, img: &Image<Gray8>, level: usize) -> Result<ScoreMap> {
        self.level_scores(Input::Gray(img), level)
    }
    /// [`Detector::level_scores_gray`] on a colour image.
    pub fn level_scores_rgb(&self, img: &Image<Rgb8>, level: usize) -> Result<ScoreMap> {
        self.level_scores(Input::Rgb(img), level)
    }
    /// Scores only the windows around `person` (the tight box of one person in input-image pixels, e.g. a depth
    /// candidate's body box moved into this image) at the one or two pyramid levels whose scale matches its height,
    /// instead of the whole pyramid. Each score equals the full detector's score for that window
    /// ([`Detector::level_scores_rgb`]): the same level image values, block histograms and dot products. The
    /// level image is made only where these windows read it.
    ///
    /// ```
    /// use sunlit_core::{BBox, Image, Rgb8};
    /// use sunlit_hog::{AroundSpec, Detector, DetectorSpec, Model};
    /// let det = Detector::new(Model::builtin("opencv-default").unwrap(), DetectorSpec::default()).unwrap();
    /// let img = Image::<Rgb8>::from_fn(320, 240, |x, y| ((x * 7 + y * 3) % 200) as u8);
    /// let around = det.score_around_rgb(&img, &BBox::new(120.0, 40.0, 60.0, 150.0), &AroundSpec::default()).unwrap();
    /// assert!(around.levels.len() <= 2 && around.best.is_some());
    /// let lv = &around.levels[0];
    /// let full = det.level_scores_rgb(&img, lv.level).unwrap();
    /// assert_eq!(lv.map.scores[0], full.scores[lv.first.1 * full.nx + lv.first.0]);
    /// ```
    pub fn score_around_rgb(
        &self,
        img: &Image<Rgb8>,
        person: &BBox,
        around: &AroundSpec,
    ) -> Result<AroundScores> {
        self.score_around(Input::Rgb(img), person, around)
    }
    /// [`Detector::score_around_rgb`] on a grey image.
    pub fn score_around_gray(
        &self,
        img: &Image<Gray8>,
        person: &BBox,
        around: &AroundSpec,
    ) -> Result<AroundScores> {
        self.score_around(Input::Gray(img), person, around)
    }

    fn score_around(
        &self,
        input: Input<'_>,
        person: &BBox,
        around: &AroundSpec,
    ) -> Result<AroundScores> {
        if !person.is_valid() {
            return Err(HogError::InvalidParam {
                field: "person box",
                reason: format!("{person:?} must have a finite position and a positive size"),
            });
        }
        let (data, w, h, ch) = self.working(&input)?;
        let levels = pyramid_levels(
            w,
            h,
            self.model.window(),
            self.spec.scale,
            self.spec.max_levels,
        );
        let up = self.spec.upscale;
        let (win_w, win_h) = self.model.window();
        let pb = self.model.person_box();
        // Window pixels per model pixel that make the model's person box as tall as this person.
        let f = person.h * up / pb.h;
        let above = levels
            .iter()
            .position(|l| l.scale > f)
            .unwrap_or(levels.len());
        let chosen: Vec<usize> = match (above, around.levels) {
            (0, _) => vec![0],
            (a, _) if a == levels.len() => vec![levels.len() - 1],
            (a, 2) => vec![a - 1, a],
            (a, _) => {
                // The nearer of the two in log scale.
                if (f / levels[a - 1].scale).ln() <= (levels[a].scale / f).ln() {
                    vec![a - 1]
                } else {
                    vec![a]
                }
            }
        };
        // Where the window goes, in working-image pixels.
        let wx = (person.x + person.w / 2.0) * up - (pb.x + pb.w / 2.0) * f;
        let wy = person.y * up - pb.y * f;
        let (sx, sy) = self.spec.win_stride;
        let mut out = AroundScores {
            best: None,
            levels: Vec::new(),
        };
        for li in chosen {
            let lv = levels[li];
            let ls = lv.scale;
            let (ww, wh) = (win_w as f64 * f / ls, win_h as f64 * f / ls);
            let (mx, my) = (around.margin * win_w as f64, around.margin * win_h as f64);
            let roi = (
                wx / ls - mx,
                wy / ls - my,
                ww.max(win_w as f64) + 2.0 * mx,
                wh.max(win_h as f64) + 2.0 * my,
            );
            let Some((full, full_nx, _)) = self.level_region(lv.width, lv.height, None) else {
                continue;
            };
            let Some((reg, nx, ny)) = self.level_region(lv.width, lv.height, Some(roi)) else {
                continue;
            };
            // Align the first column to the scorer's groups of four windows and end on a group (or the row's
            // end), so every window takes the same arithmetic path as in the whole level.
            let (px, _) = self.padding;
            let i0 = ((reg.x0 - full.x0) as usize) / sx;
            let j0 = ((reg.y0 - full.y0) as usize) / sy;
            let _ = px;
            let i0a = i0 - i0 % 4;
            let mut n = (i0 + nx - i0a).div_ceil(4) * 4;
            if i0a + n >= full_nx {
                n = full_nx - i0a;
            }
            let region = Region {
                x0: full.x0 + (i0a * sx) as isize,
                y0: reg.y0,
                w: (n - 1) * sx + win_w,
                h: reg.h,
            };
            // The level image only where the block histograms read it (one pixel around, reflected at its edges).
            let span = |a: isize, len: usize, size: usize| {
                let (mut lo, mut hi) = (usize::MAX, 0usize);
                for k in a - 1..a + len as isize + 1 {
                    let r = reflect101(k, size);
                    lo = lo.min(r);
                    hi = hi.max(r);
                }
                (lo, hi + 1)
            };
            let (cx0, cx1) = span(region.x0, region.w, lv.width);
            let (cy0, cy1) = span(region.y0, region.h, lv.height);
            let img: std::borrow::Cow<[u8]> = if (lv.width, lv.height) == (w, h) {
                std::borrow::Cow::Borrowed(&data)
            } else {
                std::borrow::Cow::Owned(resize_u8_rect(
                    &data,
                    (w, h, ch),
                    (lv.width, lv.height),
                    (cx0, cy0, cx1, cy1),
                ))
            };
            let map = block_map(
                self.model.spec(),
                src(&img, ch),
                lv.width,
                lv.height,
                region,
                self.step,
            )?;
            let scores = self.score_windows(&map, n, ny);
            for (k, &sc) in scores.iter().enumerate() {
                if out.best.is_none_or(|b| sc as f64 > b.score) {
                    let x = region.x0 as f64 + ((k % n) * sx) as f64;
                    let y = region.y0 as f64 + ((k / n) * sy) as f64;
                    out.best = Some(RawHit {
                        window: self.to_input(&Rect {
                            x: cv_round(x * ls),
                            y: cv_round(y * ls),
                            w: cv_round(win_w as f64 * ls),
                            h: cv_round(win_h as f64 * ls),
                        }),
                        score: sc as f64,
                        scale: ls,
                    });
                }
            }
            out.levels.push(AroundLevel {
                level: li,
                scale: ls,
                first: (i0a, j0),
                map: ScoreMap {
                    nx: n,
                    ny,
                    origin: (region.x0, region.y0),
                    scores,
                },
            });
        }
        Ok(out)
    }

    /// The pyramid levels this detector uses for an input of `width x height` (after upscale).
    pub fn levels(&self, width: usize, height: usize) -> Vec<Level> {
        let (w, h) = self.working_size(width, height);
        pyramid_levels(
            w,
            h,
            self.model.window(),
            self.spec.scale,
            self.spec.max_levels,
        )
    }

    fn working_size(&self, w: usize, h: usize) -> (usize, usize) {
        if self.spec.upscale == 1.0 {
            (w, h)
        } else {
            (
                cv_round(w as f64 * self.spec.upscale).max(1) as usize,
                cv_round(h as f64 * self.spec.upscale).max(1) as usize,
            )
        }
    }

    /// The working image (input, upscaled if asked) as owned-or-borrowed bytes.
    fn working<'a>(
        &self,
        input: &'a Input<'_>,
    ) -> Result<(std::borrow::Cow<'a, [u8]>, usize, usize, usize)> {
        let (w, h) = input.size();
        if w == 0 || h == 0 {
            return Err(HogError::EmptyImage {
                what: "detector input",
            });
        }
        let (data, ch) = input.data();
        let (ww, wh) = self.working_size(w, h);
        let (win_w, win_h) = self.model.window();
        if ww < win_w || wh < win_h {
            return Err(HogError::ImageTooSmall {
                what: "detector input (after upscale)",
                width: ww,
                height: wh,
                win_width: win_w,
                win_height: win_h,
            });
        }
        if (ww, wh) == (w, h) {
            Ok((std::borrow::Cow::Borrowed(data), w, h, ch))
        } else {
            Ok((
                std::borrow::Cow::Owned(resize_u8(data, w, h, ch, ww, wh)),
                ww,
                wh,
                ch,
            ))
        }
    }

    /// Window-grid region of one level restricted to the ROI (level pixels); `None` when no window fits.
    fn level_region(
        &self,
        lw: usize,
        lh: usize,
        roi: Option<(f64, f64, f64, f64)>,
    ) -> Option<(Region, usize, usize)> {
        let (win_w, win_h) = self.model.window();
        let (px, py) = self.padding;
        let (sx, sy) = self.spec.win_stride;
        let (pw, ph) = (lw + 2 * px, lh + 2 * py);
        if pw < win_w || ph < win_h {
            return None;
        }
        let (nwx, nwy) = ((pw - win_w) / sx + 1, (ph - win_h) / sy + 1);
        let (mut i0, mut i1, mut j0, mut j1) = (0i64, nwx as i64 - 1, 0i64, nwy as i64 - 1);
        if let Some((rx, ry, rw, rh)) = roi {
            // Windows whose padded-image span lies inside the ROI.
            i0 = i0.max(((rx + px as f64) / sx as f64).ceil() as i64);
            j0 = j0.max(((ry + py as f64) / sy as f64).ceil() as i64);
            i1 = i1.min(((rx + rw + px as f64 - win_w as f64) / sx as f64).floor() as i64);
            j1 = j1.min(((ry + rh + py as f64 - win_h as f64) / sy as f64).floor() as i64);
        }
        if i1 < i0 || j1 < j0 {
            return None;
        }
        let (nx, ny) = ((i1 - i0 + 1) as usize, (j1 - j0 + 1) as usize);
        let region = Region {
            x0: i0 as isize * sx as isize - px as isize,
            y0: j0 as isize * sy as isize - py as isize,
            w: (nx - 1) * sx + win_w,
            h: (ny - 1) * sy + win_h,
        };
        Some((region, nx, ny))
    }

    fn score_windows(&self, map: &BlockMap, nx: usize, ny: usize) -> Vec<f32> {
        let hs = self.model.spec();
        let (nbx, nby) = hs.blocks_per_window();
        let l = hs.block_len();
        let bs = hs.params().block_stride;
        let (bsx, bsy) = (bs.0 / self.step.0, bs.1 / self.step.1);
        let (wsx, wsy) = (
            self.spec.win_stride.0 / self.step.0,
            self.spec.win_stride.1 / self.step.1,
        );
        let bias = self.model.bias() as f64;
        let row_len = nbx * l;
        let mut scores = vec![0f32; nx * ny];
        scores
            .par_chunks_mut(nx.max(1))
            .enumerate()
            .for_each(|(j, out)| {
                let gy = j * wsy;
                let mut i = 0;
                // Four neighbouring windows at a time share every weight load; with AVX-512 the sums stay in
                // registers over all block rows and are reduced once per window.
                #[cfg(target_arch = "x86_64")]
                while bsx == 1 && i + 4 <= out.len() && crate::simd::has_avx512() {
                    let off = [
                        i * wsx * l,
                        (i + 1) * wsx * l,
                        (i + 2) * wsx * l,
                        (i + 3) * wsx * l,
                    ];
                    let rows: [&[f32]; 32] = std::array::from_fn(|by| {
                        if by < nby {
                            map.row(gy + by * bsy)
                        } else {
                            &[]
                        }
                    });
                    let Some(d) = crate::simd::window_dots4(&self.rows, row_len, &rows[..nby], off)
                    else {
                        break;
                    };
                    for k in 0..4 {
                        out[i + k] = (bias + d[k] as f64) as f32;
                    }
                    i += 4;
                }
                while bsx == 1 && i + 4 <= out.len() {
                    let mut s = [bias; 4];
                    for by in 0..nby {
                        let brow = map.row(gy + by * bsy);
                        let w = &self.rows[by * row_len..(by + 1) * row_len];
                        let off = [
                            i * wsx * l,
                            (i + 1) * wsx * l,
                            (i + 2) * wsx * l,
                            (i + 3) * wsx * l,
                        ];
                        let d = dot4(w, brow, off);
                        for k in 0..4 {
                            s[k] += d[k] as f64;
                        }
                    }
                    for k in 0..4 {
                        out[i + k] = s[k] as f32;
                    }
                    i += 4;
                }
                for (i, o) in out.iter_mut().enumerate().skip(i) {
                    let gx = i * wsx;
                    let mut s = bias;
                    for by in 0..nby {
                        let brow = map.row(gy + by * bsy);
                        let w = &self.rows[by * row_len..(by + 1) * row_len];
                        if bsx == 1 {
                            s += dot(&brow[gx * l..(gx + nbx) * l], w) as f64;
                        } else {
                            for bx in 0..nbx {
                                let b = (gx + bx * bsx) * l;
                                s += dot(&brow[b..b + l], &w[bx * l..(bx + 1) * l]) as f64;
                            }
                        }
                    }
                    *o = s as f32;
                }
            });
        scores
    }

    fn level_image<'a>(
        data: &'a [u8],
        w: usize,
        h: usize,
        ch: usize,
        lv: &Level,
    ) -> std::borrow::Cow<'a, [u8]> {
        if (lv.width, lv.height) == (w, h) {
            std::borrow::Cow::Borrowed(data)
        } else {
            std::borrow::Cow::Owned(resize_u8(data, w, h, ch, lv.width, lv.height))
        }
    }

    fn level_scores(&self, input: Input<'_>, level: usize) -> Result<ScoreMap> {
        let (data, w, h, ch) = self.working(&input)?;
        let levels = pyramid_levels(
            w,
            h,
            self.model.window(),
            self.spec.scale,
            self.spec.max_levels,
        );
        let lv = levels.get(level).ok_or(HogError::InvalidParam {
            field: "level",
            reason: format!("{level} >= {} levels", levels.len()),
        })?;
        let img = Self::level_image(&data, w, h, ch, lv);
        let Some((region, nx, ny)) = self.level_region(lv.width, lv.height, None) else {
            return Ok(ScoreMap {
                nx: 0,
                ny: 0,
                origin: (0, 0),
                scores: Vec::new(),
            });
        };
        let map = block_map(
            self.model.spec(),
            src(&img, ch),
            lv.width,
            lv.height,
            region,
            self.step,
        )?;
        Ok(ScoreMap {
            nx,
            ny,
            origin: (region.x0, region.y0),
            scores: self.score_windows(&map, nx, ny),
        })
    }

    /// Raw hits in working-image integer rectangles (OpenCV's convention).
    fn hits(&self, input: &Input<'_>) -> Result<(Vec<Hit>, usize, usize)> {
        let (data, w, h, ch) = self.working(input)?;
        let levels = pyramid_levels(
            w,
            h,
            self.model.window(),
            self.spec.scale,
            self.spec.max_levels,
        );
        let up = self.spec.upscale;
        let (win_w, win_h) = self.model.window();
        let per_level: Vec<Result<Vec<Hit>>> = levels
            .par_iter()
            .map(|lv| {
                let roi = self.spec.roi.map(|r| {
                    (
                        r.x as f64 * up / lv.scale,
                        r.y as f64 * up / lv.scale,
                        r.w as f64 * up / lv.scale,
                        r.h as f64 * up / lv.scale,
                    )
                });
                let Some((region, nx, ny)) = self.level_region(lv.width, lv.height, roi) else {
                    return Ok(Vec::new());
                };
                let img = Self::level_image(&data, w, h, ch, lv);
                let map = block_map(
                    self.model.spec(),
                    src(&img, ch),
                    lv.width,
                    lv.height,
                    region,
                    self.step,
                )?;
                let scores = self.score_windows(&map, nx, ny);
                let (sx, sy) = self.spec.win_stride;
                let (ww, wh) = (
                    cv_round(win_w as f64 * lv.scale),
                    cv_round(win_h as f64 * lv.scale),
                );
                Ok(scores
                    .iter()
                    .enumerate()
                    .filter(|(_, &s)| s as f64 >= self.spec.hit_threshold)
                    .map(|(k, &s)| {
                        let x = region.x0 as f64 + ((k % nx) * sx) as f64;
                        let y = region.y0 as f64 + ((k / nx) * sy) as f64;
                        let _ = ny;
                        Hit {
                            rect: Rect {
                                x: cv_round(x * lv.scale),
                                y: cv_round(y * lv.scale),
                                w: ww,
                                h: wh,
                            },
                            score: s as f64,
                            scale: lv.scale,
                        }
                    })
                    .collect())
            })
            .collect();
        let mut hits = Vec::new();
        for l in per_level {
            hits.extend(l?);
        }
        Ok((hits, w, h))
    }

    fn to_input(&self, r: &Rect) -> BBox {
        let up = self.spec.upscale;
        BBox::new(
            r.x as f64 / up,
            r.y as f64 / up,
            r.w as f64 / up,
            r.h as f64 / up,
        )
    }

    fn raw(&self, input: Input<'_>) -> Result<Vec<RawHit>> {
        let (hits, _, _) = self.hits(&input)?;
        Ok(hits
            .iter()
            .map(|h| RawHit {
                window: self.to_input(&h.rect),
                score: h.score,
                scale: h.scale,
            })
            .collect())
    }

    fn detect(&self, input: Input<'_>) -> Result<Vec<Detection>> {
        let (hits, w, h) = self.hits(&input)?;
        let grouped = match self.spec.grouping {
            Grouping::OpenCv { threshold, eps } => group_rectangles(&hits, threshold, eps),
            Grouping::MeanShift { threshold } => {
                group_meanshift(&hits, threshold, self.model.window())
            }
            Grouping::Nms { iou } => nms(&hits, iou),
            Grouping::None => hits.iter().map(|h| (h.rect, h.score)).collect(),
        };
        let (win_w, win_h) = self.model.window();
        let pb = self.model.person_box();
        let (iw, ih) = input.size();
        let _ = (w, h);
        Ok(grouped
            .iter()
            .filter_map(|(r, score)| {
                let win = self.to_input(r);
                let (fx, fy) = (win.w / win_w as f64, win.h / win_h as f64);
                let person = BBox::new(win.x + pb.x * fx, win.y + pb.y * fy, pb.w * fx, pb.h * fy);
                // OpenCV's clipObjects: boxes cut to the image, empty ones dropped.
                let window = win.clip(iw as f64, ih as f64)?;
                let person = person.clip(iw as f64, ih as f64).unwrap_or(window);
                Some(Detection {
                    window,
                    person,
                    score: *score,
                })
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pyramid_counts_match_opencv() {
        let l = pyramid_levels(1920, 1080, (64, 128), 1.05, 64);
        assert_eq!(l.len(), 44);
        assert_eq!((l[43].width, l[43].height), (236, 133));
        let l = pyramid_levels(512, 424, (64, 128), 1.05, 64);
        assert_eq!(l.len(), 25);
        assert_eq!((l[24].width, l[24].height), (159, 131));
        assert_eq!(pyramid_levels(640, 480, (64, 128), 1.0, 64).len(), 1);
        assert_eq!(pyramid_levels(640, 480, (64, 128), 1.05, 3).len(), 3);
    }

    #[test]
    fn windows_scored_match_opencv_counts() {
        let det = Detector::new(
            Model::builtin("opencv-default").unwrap(),
            DetectorSpec::default(),
        )
        .unwrap();
        let n: usize = det
            .levels(640, 480)
            .iter()
            .filter_map(|l| det.level_region(l.width, l.height, None))
            .map(|(_, nx, ny)| nx * ny)
            .sum();
        assert_eq!(n, 25_132);
    }

    #[test]
    fn spec_rejects_bad_values() {
        assert!(DetectorSpec::builder().scale(0.9).build().is_err());
        assert!(DetectorSpec::builder().win_stride(0, 8).build().is_err());
        assert!(DetectorSpec::builder()
            .upscale(f64::INFINITY)
            .build()
            .is_err());
        assert!(DetectorSpec::builder()
            .grouping(Grouping::Nms { iou: 2.0 })
            .build()
            .is_err());
        assert!(DetectorSpec::builder()
            .roi(Some(Roi {
                x: 0,
                y: 0,
                w: 0,
                h: 5
            }))
            .build()
            .is_err());
    }
}
