//! The depth check of a detection: is the box the size of a person at the depth it is seen at?
//!
//! Torso patch: a box **1/10 of the detection's width by 1/10 of its height** (1/100 of its area), centred on the
//! box's centre moved up by 30% of the box height, i.e. centred at `(x + w/2, y + 0.2 h)` — the upper chest of a
//! full-body box. "1/10 of the box" is read per side, not by area: an area of 1/10 (sides ×0.32) would reach from
//! the chin to the belt and, on a 0.4-wide person box, past the shoulders into the background, which is exactly what
//! the depth must not see. The patch is at least one pixel and clipped to the image.
//!
//! Height: `H = Z · h_px / f_y` (pinhole; `Z` the torso depth along the optical axis, `h_px` the box height, `f_y`
//! the focal length of the grid the box lives on). The paper states it as an angular extent; for the small angles of
//! a person this is the same number.

use crate::error::{check_image, check_range, input, spec};
use crate::PeopleError;
use serde::{Deserialize, Serialize};
use sunlit_camera::Intrinsics;
use sunlit_core::{BBox, DepthMm, Detection, Image};

/// Why a detection was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RejectReason {
    /// The implied physical height is below the accepted band.
    TooSmall,
    /// The implied physical height is above the accepted band.
    TooTall,
    /// No valid depth in the torso patch, or less than the required share of valid pixels.
    NoDepth,
    /// The torso is beyond the configured range (ToF depth there is too noisy to judge size).
    TooFar,
}

impl RejectReason {
    /// The snake_case name written in outputs (`"too_small"`, `"no_depth"`, ...).
    pub fn as_str(&self) -> &'static str {
        match self {
            RejectReason::TooSmall => "too_small",
            RejectReason::TooTall => "too_tall",
            RejectReason::NoDepth => "no_depth",
            RejectReason::TooFar => "too_far",
        }
    }
}

/// The rule a [`DepthFilter`] applies (validated; build it through [`DepthFilterSpec`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "rule", rename_all = "snake_case")]
pub enum DepthRule {
    /// The paper's rule: mean of the valid torso pixels, accept `|H − target| ≤ tolerance · target`.
    Paper {
        /// The set height, metres.
        target_height_m: f64,
        /// Accepted relative deviation from it.
        tolerance: f64,
    },
    /// Sunlit's rule: median of the valid torso pixels, accept `min ≤ H ≤ max`, require a share of valid pixels and
    /// a torso depth no further than `max_range_m`.
    Band {
        /// Smallest accepted height, metres.
        min_height_m: f64,
        /// Tallest accepted height, metres.
        max_height_m: f64,
        /// Share of the torso patch's pixels that must carry depth.
        min_valid_share: f64,
        /// Furthest accepted torso depth, metres.
        max_range_m: f64,
    },
    /// No size judgement: the torso depth and height are measured (median, as the band rule) and every detection
    /// with torso depth is kept; one without depth is still rejected ([`RejectReason::NoDepth`]), since it cannot
    /// be placed in 3D.
    Off,
}

/// Options for the depth filter, as read from a config file or the command line; validate with
/// [`DepthFilterSpec::new`]. Missing fields take Sunlit's defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DepthFilterOptions {
    /// `"band"` (Sunlit, default) or `"paper"`.
    pub rule: RuleName,
    /// Band rule: smallest accepted height (default 1.0 m: children from about four years).
    pub min_height_m: f64,
    /// Band rule: tallest accepted height (default 2.1 m).
    pub max_height_m: f64,
    /// Band rule: share of torso pixels that must carry depth (default 0.25).
    pub min_valid_share: f64,
    /// Band rule: furthest accepted torso depth (default 8 m, the Kinect v2's rated range).
    pub max_range_m: f64,
    /// Paper rule: the set height (default 1.7 m).
    pub target_height_m: f64,
    /// Paper rule: relative tolerance (default 0.10).
    pub tolerance: f64,
}

/// Which rule [`DepthFilterOptions`] selects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum RuleName {
    /// [`DepthRule::Band`].
    #[default]
    Band,
    /// [`DepthRule::Paper`].
    Paper,
}

impl Default for DepthFilterOptions {
    fn default() -> Self {
        Self {
            rule: RuleName::Band,
            min_height_m: 1.0,
            max_height_m: 2.1,
            min_valid_share: 0.25,
            max_range_m: 8.0,
            target_height_m: 1.7,
            tolerance: 0.10,
        }
    }
}

/// A validated depth-filter configuration.
///
/// ```
/// use sunlit_people::{DepthFilterSpec, DepthRule};
/// let s = DepthFilterSpec::default();
/// assert!(matches!(s.rule(), DepthRule::Band { min_height_m, .. } if min_height_m == 1.0));
/// assert!(DepthFilterSpec::paper(1.7, 0.1).is_ok());
/// assert!(DepthFilterSpec::band(2.0, 1.0, 0.25, 8.0).is_err()); // min above max
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DepthFilterSpec {
    rule: DepthRule,
}

impl Default for DepthFilterSpec {
    fn default() -> Self {
        Self {
            rule: DepthRule::Band {
                min_height_m: 1.0,
                max_height_m: 2.1,
                min_valid_share: 0.25,
                max_range_m: 8.0,
            },
        }
    }
}

impl DepthFilterSpec {
    /// Validates options into a spec.
    pub fn new(o: &DepthFilterOptions) -> Result<Self, PeopleError> {
        match o.rule {
            RuleName::Band => Self::band(
                o.min_height_m,
                o.max_height_m,
                o.min_valid_share,
                o.max_range_m,
            ),
            RuleName::Paper => Self::paper(o.target_height_m, o.tolerance),
        }
    }

    /// The paper's rule: accept heights within `±tolerance` (relative) of `target_height_m`.
    pub fn paper(target_height_m: f64, tolerance: f64) -> Result<Self, PeopleError> {
        check_range("target_height_m", target_height_m, 0.1, 5.0)?;
        check_range("tolerance", tolerance, 0.0, 0.99)?;
        Ok(Self {
            rule: DepthRule::Paper {
                target_height_m,
                tolerance,
            },
        })
    }

    /// Sunlit's rule: accept heights in `[min_height_m, max_height_m]` with at least `min_valid_share` of the torso
    /// carrying depth, no further than `max_range_m`.
    pub fn band(
        min_height_m: f64,
        max_height_m: f64,
        min_valid_share: f64,
        max_range_m: f64,
    ) -> Result<Self, PeopleError> {
        check_range("min_height_m", min_height_m, 0.1, 5.0)?;
        check_range("max_height_m", max_height_m, 0.1, 5.0)?;
        if min_height_m >= max_height_m {
            return Err(spec(
                "min_height_m",
                format!("{min_height_m} must be below max_height_m {max_height_m}"),
            ));
        }
        check_range("min_valid_share", min_valid_share, 0.0, 1.0)?;
        check_range("max_range_m", max_range_m, 0.1, 65.0)?;
        Ok(Self {
            rule: DepthRule::Band {
                min_height_m,
                max_height_m,
                min_valid_share,
                max_range_m,
            },
        })
    }

    /// No depth rule: see [`DepthRule::Off`].
    pub fn off() -> Self {
        Self {
            rule: DepthRule::Off,
        }
    }

    /// The validated rule.
    pub fn rule(&self) -> DepthRule {
        self.rule
    }
}

/// The verdict on one detection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FilterOutcome {
    /// True when the detection passes the rule.
    pub kept: bool,
    /// Set exactly when `kept` is false.
    pub reason: Option<RejectReason>,
    /// Torso depth (mean or median of the valid patch pixels, metres); `None` without valid depth.
    pub torso_depth_m: Option<f64>,
    /// Physical height implied by the box and the torso depth (metres).
    pub height_m: Option<f64>,
    /// Share of patch pixels with depth (0..=1).
    pub valid_share: f64,
    /// The torso patch on the depth grid (clipped to the image; integer pixel bounds).
    pub torso_patch: BBox,
    /// Centre of the torso patch (pixel coordinates, OpenCV convention), the point [`crate::locate`] back-projects.
    pub torso_pixel: [f64; 2],
    /// The person box the verdict is about.
    pub person: BBox,
}

/// Applies a [`DepthFilterSpec`].
///
/// ```
/// use sunlit_people::{DepthFilter, DepthFilterSpec, RejectReason};
/// use sunlit_camera::Intrinsics;
/// use sunlit_core::{BBox, DepthMm, Detection, Image};
/// let k = Intrinsics::new(512, 424, 365.0, 365.0, 256.0, 212.0).unwrap();
/// let depth = Image::<DepthMm>::filled(512, 424, 3000); // everything at 3 m
/// let f = DepthFilter::new(DepthFilterSpec::default());
/// // A 1.7 m person at 3 m is 1.7 * 365 / 3 = 207 px tall.
/// let person = Detection { window: BBox::new(200.0, 80.0, 104.0, 277.0), person: BBox::new(215.0, 110.0, 74.0, 207.0), score: 1.0 };
/// let out = f.apply(&person, &depth, &k).unwrap();
/// assert!(out.kept && (out.height_m.unwrap() - 1.7).abs() < 0.01);
/// // A figure 60 px tall at 3 m would be a 0.5 m person: a poster or a toy.
/// let poster = Detection { person: BBox::new(215.0, 110.0, 22.0, 60.0), ..person };
/// assert_eq!(f.apply(&poster, &depth, &k).unwrap().reason, Some(RejectReason::TooSmall));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthFilter {
    spec: DepthFilterSpec,
}

impl DepthFilter {
    /// A filter applying `spec`'s rule.
    pub fn new(spec: DepthFilterSpec) -> Self {
        Self { spec }
    }

    /// The rule it applies.
    pub fn spec(&self) -> &DepthFilterSpec {
        &self.spec
    }

    /// Judges `detection` (its `person` box) against `depth` on the same grid as the box, whose camera is
    /// `intrinsics`. `depth` must already carry any calibrated depth shift. Errors only for a depth image that does
    /// not match `intrinsics` or a non-finite box; every other problem is a rejection with a reason.
    pub fn apply(
        &self,
        detection: &Detection,
        depth: &Image<DepthMm>,
        intrinsics: &Intrinsics,
    ) -> Result<FilterOutcome, PeopleError> {
        check_image(
            "depth for the depth filter",
            depth,
            intrinsics.width,
            intrinsics.height,
        )?;
        let b = detection.person;
        if !b.is_valid() {
            return Err(input(
                "detection box",
                format!("{b:?} is not a finite box with positive size"),
            ));
        }
        let (patch, centre) = torso_patch(&b, depth.width(), depth.height());
        let mut values = Vec::new();
        let mut total = 0usize;
        if let Some([x0, y0, x1, y1]) = patch {
            for y in y0..y1 {
                if let Some(row) = depth.row(y) {
                    for &d in row.get(x0..x1).unwrap_or(&[]) {
                        total += 1;
                        if d > 0 {
                            values.push(d);
                        }
                    }
                }
            }
        }
        let valid_share = if total == 0 {
            0.0
        } else {
            values.len() as f64 / total as f64
        };
        let torso_patch = match patch {
            Some([x0, y0, x1, y1]) => {
                BBox::new(x0 as f64, y0 as f64, (x1 - x0) as f64, (y1 - y0) as f64)
            }
            None => BBox::new(centre[0], centre[1], 0.0, 0.0),
        };
        let mut out = FilterOutcome {
            kept: false,
            reason: Some(RejectReason::NoDepth),
            torso_depth_m: None,
            height_m: None,
            valid_share,
            torso_patch,
            torso_pixel: centre,
            person: b,
        };
        if values.is_empty() {
            return Ok(out);
        }
        let z = match self.spec.rule {
            DepthRule::Paper { .. } => {
                values.iter().map(|&d| d as f64).sum::<f64>() / values.len() as f64 / 1000.0
            }
            DepthRule::Band { .. } | DepthRule::Off => median_mm(&mut values) / 1000.0,
        };
        let h = z * b.h / intrinsics.fy;
        out.torso_depth_m = Some(z);
        out.height_m = Some(h);
        out.reason = match self.spec.rule {
            DepthRule::Paper {
                target_height_m,
                tolerance,
            } => {
                if h < target_height_m * (1.0 - tolerance) {
                    Some(RejectReason::TooSmall)
                } else if h > target_height_m * (1.0 + tolerance) {
                    Some(RejectReason::TooTall)
                } else {
                    None
                }
            }
            DepthRule::Band {
                min_height_m,
                max_height_m,
                min_valid_share,
                max_range_m,
            } => {
                if valid_share < min_valid_share {
                    Some(RejectReason::NoDepth)
                } else if z > max_range_m {
                    Some(RejectReason::TooFar)
                } else if h < min_height_m {
                    Some(RejectReason::TooSmall)
                } else if h > max_height_m {
                    Some(RejectReason::TooTall)
                } else {
                    None
                }
            }
            DepthRule::Off => None,
        };
        out.kept = out.reason.is_none();
        Ok(out)
    }
}

/// Pixel bounds `[x0, y0, x1, y1)` of the torso patch inside a `width x height` image, and its centre.
pub(crate) fn torso_patch(b: &BBox, width: usize, height: usize) -> (Option<[usize; 4]>, [f64; 2]) {
    let (cx, cy) = b.center();
    let cy = cy - 0.3 * b.h;
    let pw = (b.w / 10.0).max(1.0);
    let ph = (b.h / 10.0).max(1.0);
    // Box coordinates index pixels (a 64-wide window at x covers pixels x..x+63), so round the edges.
    let x0 = (cx - pw / 2.0).round();
    let y0 = (cy - ph / 2.0).round();
    let x1 = (x0 + pw.round()).min(width as f64);
    let y1 = (y0 + ph.round()).min(height as f64);
    let x0 = x0.max(0.0);
    let y0 = y0.max(0.0);
    let centre = [cx - 0.5, cy - 0.5];
    if x1 <= x0 || y1 <= y0 {
        return (None, centre);
    }
    (
        Some([x0 as usize, y0 as usize, x1 as usize, y1 as usize]),
        centre,
    )
}

/// Median (mean of the two middle values for an even count). `values` must not be empty.
fn median_mm(values: &mut [u16]) -> f64 {
    let n = values.len();
    let mid = n / 2;
    let (lower, m, _) = values.select_nth_unstable(mid);
    let hi = *m as f64;
    if n % 2 == 1 {
        hi
    } else {
        let lo = lower.iter().copied().max().map_or(hi, |v| v as f64);
        (lo + hi) / 2.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k() -> Intrinsics {
        Intrinsics::new(512, 424, 365.0, 365.0, 256.0, 212.0).unwrap()
    }

    #[test]
    fn patch_is_a_tenth_per_side_moved_up() {
        let (p, c) = torso_patch(&BBox::new(100.0, 50.0, 80.0, 200.0), 512, 424);
        assert_eq!(p, Some([136, 80, 144, 100]));
        assert_eq!(c, [139.5, 89.5]);
        // A tiny box still gets one pixel; one outside the image gets none.
        assert_eq!(
            torso_patch(&BBox::new(10.0, 10.0, 3.0, 5.0), 512, 424).0,
            Some([11, 11, 12, 12])
        );
        assert_eq!(
            torso_patch(&BBox::new(600.0, 10.0, 30.0, 50.0), 512, 424).0,
            None
        );
    }

    #[test]
    fn median_handles_even_and_odd() {
        assert_eq!(median_mm(&mut [5, 1, 3]), 3.0);
        assert_eq!(median_mm(&mut [4, 1, 3, 2]), 2.5);
        assert_eq!(median_mm(&mut [7]), 7.0);
    }

    #[test]
    fn reasons() {
        let f = DepthFilter::new(DepthFilterSpec::default());
        let det = |h: f64| Detection {
            window: BBox::new(0.0, 0.0, 1.0, 1.0),
            person: BBox::new(200.0, 50.0, h * 0.4, h),
            score: 0.0,
        };
        let far = Image::<DepthMm>::filled(512, 424, 9000);
        assert_eq!(
            f.apply(&det(70.0), &far, &k()).unwrap().reason,
            Some(RejectReason::TooFar)
        );
        let near = Image::<DepthMm>::filled(512, 424, 2000);
        // 2 m: 1.0..2.1 m is 182.5..383 px.
        assert_eq!(
            f.apply(&det(150.0), &near, &k()).unwrap().reason,
            Some(RejectReason::TooSmall)
        );
        assert_eq!(f.apply(&det(200.0), &near, &k()).unwrap().reason, None);
        assert!(f.apply(&det(390.0), &near, &k()).unwrap().reason == Some(RejectReason::TooTall));
        let none = Image::<DepthMm>::new(512, 424);
        let o = f.apply(&det(200.0), &none, &k()).unwrap();
        assert_eq!(
            (o.reason, o.valid_share, o.torso_depth_m),
            (Some(RejectReason::NoDepth), 0.0, None)
        );
        assert!(f.apply(&det(200.0), &Image::new(10, 10), &k()).is_err());
        let nan = Detection {
            person: BBox::new(f64::NAN, 0.0, 1.0, 1.0),
            ..det(1.0)
        };
        assert!(f.apply(&nan, &near, &k()).is_err());
    }

    #[test]
    fn the_off_rule_keeps_any_size_but_not_a_detection_without_depth() {
        let f = DepthFilter::new(DepthFilterSpec::off());
        let det = |h: f64| Detection {
            window: BBox::new(0.0, 0.0, 1.0, 1.0),
            person: BBox::new(200.0, 50.0, h * 0.4, h),
            score: 0.0,
        };
        let near = Image::<DepthMm>::filled(512, 424, 2000);
        for h in [20.0, 200.0, 400.0] {
            let o = f.apply(&det(h), &near, &k()).unwrap();
            assert!(o.kept && o.reason.is_none(), "{h}: {o:?}");
            assert_eq!(o.torso_depth_m, Some(2.0));
            assert!((o.height_m.unwrap() - 2.0 * h / 365.0).abs() < 1e-12);
        }
        let far = Image::<DepthMm>::filled(512, 424, 60_000);
        assert!(f.apply(&det(70.0), &far, &k()).unwrap().kept);
        let o = f.apply(&det(200.0), &Image::new(512, 424), &k()).unwrap();
        assert_eq!(o.reason, Some(RejectReason::NoDepth));
    }

    #[test]
    fn median_ignores_a_minority_of_background() {
        // Torso at 2 m, but 40% of the patch (its left columns) sees a wall at 6 m.
        let b = BBox::new(200.0, 50.0, 100.0, 250.0); // patch 10x25 at x 245..255
        let depth = Image::<DepthMm>::from_fn(512, 424, |x, _| if x < 249 { 6000 } else { 2000 });
        let band = DepthFilter::new(DepthFilterSpec::default());
        let paper = DepthFilter::new(DepthFilterSpec::paper(2.5, 0.1).unwrap());
        let det = Detection {
            window: b,
            person: b,
            score: 0.0,
        };
        let ob = band.apply(&det, &depth, &k()).unwrap();
        assert_eq!(ob.torso_depth_m, Some(2.0));
        let op = paper.apply(&det, &depth, &k()).unwrap();
        assert!((op.torso_depth_m.unwrap() - 3.6).abs() < 1e-9, "{op:?}");
        let shares = DepthFilterSpec::band(1.0, 2.1, 0.8, 8.0).unwrap();
        let holes = Image::<DepthMm>::from_fn(512, 424, |x, _| if x % 2 == 0 { 0 } else { 2000 });
        assert_eq!(
            DepthFilter::new(shares)
                .apply(&det, &holes, &k())
                .unwrap()
                .reason,
            Some(RejectReason::NoDepth)
        );
    }

    #[test]
    fn options_round_trip_through_serde() {
        let o: DepthFilterOptions =
            serde_json::from_str(r#"{"rule":"paper","target_height_m":1.8}"#).unwrap();
        let s = DepthFilterSpec::new(&o).unwrap();
        assert_eq!(
            s.rule(),
            DepthRule::Paper {
                target_height_m: 1.8,
                tolerance: 0.1
            }
        );
        let bad = DepthFilterOptions {
            min_valid_share: f64::NAN,
            ..Default::default()
        };
        let e = DepthFilterSpec::new(&bad).unwrap_err();
        assert!(e.to_string().contains("min_valid_share"), "{e}");
        assert_eq!(
            serde_json::to_string(&RejectReason::TooSmall).unwrap(),
            "\"too_small\""
        );
    }
}
