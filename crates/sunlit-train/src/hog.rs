//! [`WindowFeatures`] over `sunlit-hog`'s OpenCV-compatible descriptor.
//!
//! Scanning (for mining and validation) is written against `sunlit-hog`'s block maps on OpenCV's pyramid
//! (bit-exact `INTER_LINEAR_EXACT` levels): each level's blocks are computed once and a window's score is the sum
//! of its blocks' dot products, so no descriptor is copied unless kept. Full detection is `sunlit_hog::Detector`.

use crate::features::{crop_rgb, pyramid_scales, Hit, Scan, WindowFeatures};
use crate::svm::{dot_f32, LinearSvm};
use crate::{Result, TrainError};
use sunlit_core::{BBox, Image, Rgb8};
use sunlit_hog::{BlockMap, HogParams, HogSpec};

/// HOG features with OpenCV's pyramid (`scale` step, window stride 8).
#[derive(Debug, Clone)]
pub struct HogFeatures {
    spec: HogSpec,
    scale_step: f64,
    /// Raw hits a group needs to be kept by [`WindowFeatures::detect`] (OpenCV's `groupThreshold`, 2).
    pub group_threshold: usize,
}

fn hog_err(e: sunlit_hog::HogError) -> TrainError {
    TrainError::Features(e.to_string())
}

impl HogFeatures {
    /// Features for `params` with pyramid step `scale_step` (OpenCV's default 1.05).
    pub fn new(params: &HogParams, scale_step: f64) -> Result<Self> {
        if !(scale_step.is_finite() && scale_step > 1.0) {
            return Err(TrainError::Invalid {
                field: "scale_step",
                reason: format!("must be > 1, got {scale_step}"),
            });
        }
        let spec = params.validate().map_err(hog_err)?;
        if spec.params().block_stride != (8, 8) {
            return Err(TrainError::Invalid {
                field: "hog.block_stride",
                reason: format!(
                    "training scans on an 8-pixel grid; {:?} is not supported",
                    spec.params().block_stride
                ),
            });
        }
        Ok(Self {
            spec,
            scale_step,
            group_threshold: 2,
        })
    }

    /// The descriptor geometry.
    pub fn spec(&self) -> &HogSpec {
        &self.spec
    }

    fn score_at(&self, map: &BlockMap, gx: usize, gy: usize, w: &[f32]) -> f64 {
        let (nbx, nby) = self.spec.blocks_per_window();
        let l = self.spec.block_len();
        let mut s = 0.0;
        for bx in 0..nbx {
            for by in 0..nby {
                if let Some(b) = map.block(gx + bx, gy + by) {
                    let o = (bx * nby + by) * l;
                    s += dot_f32(b, w.get(o..o + l).unwrap_or(&[]));
                }
            }
        }
        s
    }
}

impl WindowFeatures for HogFeatures {
    fn window(&self) -> (usize, usize) {
        self.spec.window()
    }

    fn dim(&self) -> usize {
        self.spec.descriptor_len()
    }

    fn descriptors(
        &self,
        image: &Image<Rgb8>,
        origins: &[(usize, usize)],
    ) -> Result<Vec<Vec<f32>>> {
        let (ww, wh) = self.window();
        let mut out = Vec::with_capacity(origins.len());
        for &(x, y) in origins {
            if x % 8 != 0 || y % 8 != 0 || x + ww > image.width() || y + wh > image.height() {
                return Err(TrainError::Invalid {
                    field: "window origin",
                    reason: format!(
                        "({x}, {y}) is off the 8-pixel grid or leaves the {}x{} image",
                        image.width(),
                        image.height()
                    ),
                });
            }
            // An 8-pixel margin keeps the window's gradients those of the full image at a fraction of the cost.
            let (x0, y0) = (x.saturating_sub(8), y.saturating_sub(8));
            let (x1, y1) = (
                (x + ww + 8).min(image.width()),
                (y + wh + 8).min(image.height()),
            );
            let region = crop_rgb(image, x0, y0, x1 - x0, y1 - y0)?;
            let map = self
                .spec
                .block_map_rgb(&region, (0, 0), (8, 8))
                .map_err(hog_err)?;
            let mut d = vec![0.0f32; self.dim()];
            map.window_descriptor(&self.spec, x - x0, y - y0, &mut d)
                .map_err(hog_err)?;
            out.push(d);
        }
        Ok(out)
    }

    fn scan(
        &self,
        image: &Image<Rgb8>,
        model: &LinearSvm,
        threshold: f64,
        keep_descriptors: usize,
    ) -> Result<Scan> {
        if model.weights.len() != self.dim() {
            return Err(TrainError::Dimension {
                what: "model",
                expected: self.dim(),
                actual: model.weights.len(),
            });
        }
        let (ww, wh) = self.window();
        let mut scan = Scan::default();
        let mut kept: Vec<Hit> = Vec::new();
        let scales = pyramid_scales(image.size(), (ww, wh), self.scale_step);
        if scales.is_empty() {
            return Err(TrainError::TooSmall {
                what: "scanned image".into(),
                width: image.width(),
                height: image.height(),
                window_width: ww,
                window_height: wh,
            });
        }
        for s in scales {
            let (lw, lh) = (
                (image.width() as f64 / s).round() as usize,
                (image.height() as f64 / s).round() as usize,
            );
            // OpenCV's bit-exact INTER_LINEAR_EXACT, as the detector's pyramid: mining sees the detector's levels.
            let level = if (lw, lh) == image.size() {
                image.clone()
            } else {
                sunlit_hog::resize_linear_exact_rgb(image, lw, lh)
            };
            let map = self
                .spec
                .block_map_rgb(&level, (0, 0), (8, 8))
                .map_err(hog_err)?;
            let (nx, ny) = ((lw - ww) / 8 + 1, (lh - wh) / 8 + 1);
            scan.windows += nx * ny;
            let mut level_hits: Vec<(f64, usize, usize)> = Vec::new();
            for gy in 0..ny {
                for gx in 0..nx {
                    let score = self.score_at(&map, gx, gy, &model.weights) + model.bias as f64;
                    if score >= threshold {
                        level_hits.push((score, gx, gy));
                    }
                }
            }
            level_hits.sort_by(|a, b| b.0.total_cmp(&a.0));
            for (rank, &(score, gx, gy)) in level_hits.iter().enumerate() {
                let (x, y) = (gx * 8, gy * 8);
                let window = BBox::new(
                    (x as f64 * s).round(),
                    (y as f64 * s).round(),
                    (ww as f64 * s).round(),
                    (wh as f64 * s).round(),
                );
                let descriptor = if rank < keep_descriptors {
                    let mut d = vec![0.0f32; self.dim()];
                    map.window_descriptor(&self.spec, x, y, &mut d)
                        .map_err(hog_err)?;
                    Some(d)
                } else {
                    None
                };
                kept.push(Hit {
                    window,
                    score,
                    descriptor,
                });
            }
        }
        kept.sort_by(|a, b| b.score.total_cmp(&a.score));
        for h in kept.iter_mut().skip(keep_descriptors) {
            h.descriptor = None;
        }
        scan.hits = kept;
        Ok(scan)
    }

    fn detect(&self, image: &Image<Rgb8>, model: &LinearSvm) -> Result<Vec<(BBox, f64)>> {
        // sunlit-hog's detector (what `sunlit detect` runs): threshold 0, OpenCV grouping, this pyramid step.
        let m = sunlit_hog::Model::new(
            self.spec.params().clone(),
            model.weights.clone(),
            model.bias,
        )
        .map_err(hog_err)?;
        let spec = sunlit_hog::DetectorSpec::builder()
            .scale(self.scale_step)
            .grouping(sunlit_hog::Grouping::OpenCv {
                threshold: self.group_threshold,
                eps: 0.2,
            })
            .build()
            .map_err(hog_err)?;
        let det = sunlit_hog::Detector::new(m, spec).map_err(hog_err)?;
        Ok(det
            .detect_rgb(image)
            .map_err(hog_err)?
            .into_iter()
            .map(|d| (d.window, d.score))
            .collect())
    }
}

/// OpenCV's `groupRectangles` rule (as the peer notes describe it): boxes closer than `eps` are clustered; a
/// cluster's box is the members' mean, its score their maximum; clusters with at most `group_threshold` members
/// are dropped, as are small clusters inside a stronger one.
pub fn group_rectangles(raw: &[(BBox, f64)], group_threshold: usize, eps: f64) -> Vec<(BBox, f64)> {
    if group_threshold == 0 {
        return raw.to_vec();
    }
    let n = raw.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let similar = |a: &BBox, b: &BBox| {
        let d = eps * (a.w.min(b.w) + a.h.min(b.h)) * 0.5;
        (a.x - b.x).abs() <= d
            && (a.y - b.y).abs() <= d
            && (a.right() - b.right()).abs() <= d
            && (a.bottom() - b.bottom()).abs() <= d
    };
    for i in 0..n {
        for j in (i + 1)..n {
            if similar(&raw[i].0, &raw[j].0) {
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                if a != b {
                    parent[a.max(b)] = a.min(b);
                }
            }
        }
    }
    let mut sums: std::collections::BTreeMap<usize, ([f64; 4], usize, f64)> =
        std::collections::BTreeMap::new();
    for (i, (b, s)) in raw.iter().enumerate() {
        let r = find(&mut parent, i);
        let e = sums.entry(r).or_insert(([0.0; 4], 0, f64::NEG_INFINITY));
        e.0[0] += b.x;
        e.0[1] += b.y;
        e.0[2] += b.w;
        e.0[3] += b.h;
        e.1 += 1;
        e.2 = e.2.max(*s);
    }
    let clusters: Vec<(BBox, usize, f64)> = sums
        .values()
        .map(|(s, c, w)| {
            let k = *c as f64;
            (
                BBox::new(
                    (s[0] / k).round(),
                    (s[1] / k).round(),
                    (s[2] / k).round(),
                    (s[3] / k).round(),
                ),
                *c,
                *w,
            )
        })
        .collect();
    let mut out = Vec::new();
    for (i, (r1, n1, w1)) in clusters.iter().enumerate() {
        if *n1 <= group_threshold {
            continue;
        }
        let inside = clusters.iter().enumerate().any(|(j, (r2, n2, _))| {
            if i == j || *n2 <= group_threshold {
                return false;
            }
            let (dx, dy) = ((r2.w * eps).round(), (r2.h * eps).round());
            (*n2 > (*n1).max(3) || *n1 < 3)
                && r1.x >= r2.x - dx
                && r1.y >= r2.y - dy
                && r1.right() <= r2.right() + dx
                && r1.bottom() <= r2.bottom() + dy
        });
        if !inside {
            out.push((*r1, *w1));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grouping_keeps_clusters_of_three_or_more() {
        let b = |x: f64| (BBox::new(x, 0.0, 64.0, 128.0), x / 10.0);
        let raw = [b(0.0), b(2.0), b(4.0), b(300.0), b(302.0)];
        let g = group_rectangles(&raw, 2, 0.2);
        assert_eq!(g, vec![(BBox::new(2.0, 0.0, 64.0, 128.0), 0.4)]);
        assert_eq!(group_rectangles(&raw, 0, 0.2).len(), 5);
    }

    #[test]
    fn descriptor_of_a_window_matches_the_full_image_map() {
        let f = HogFeatures::new(&HogParams::default(), 1.05).unwrap();
        let img = Image::<Rgb8>::from_vec(
            96,
            160,
            (0..96 * 160 * 3)
                .map(|i| ((i * 7919) % 251) as u8)
                .collect(),
        )
        .unwrap();
        let d = f.descriptors(&img, &[(16, 16)]).unwrap().remove(0);
        let map = f.spec().block_map_rgb(&img, (0, 0), (8, 8)).unwrap();
        let mut full = vec![0.0; 3780];
        map.window_descriptor(f.spec(), 16, 16, &mut full).unwrap();
        assert_eq!(d, full);
        // The scan's score of that window equals w·d + b.
        let svm = LinearSvm {
            weights: (0..3780).map(|i| ((i % 13) as f32 - 6.0) * 0.01).collect(),
            bias: -0.5,
        };
        let scan = f.scan(&img, &svm, f64::NEG_INFINITY, 0).unwrap();
        assert_eq!(
            scan.windows,
            5 * 5
                + pyramid_scales((96, 160), (64, 128), 1.05)[1..]
                    .iter()
                    .map(|s| {
                        let (lw, lh) = ((96.0 / s).round() as usize, (160.0 / s).round() as usize);
                        ((lw - 64) / 8 + 1) * ((lh - 128) / 8 + 1)
                    })
                    .sum::<usize>()
        );
        let hit = scan
            .hits
            .iter()
            .find(|h| h.window == BBox::new(16.0, 16.0, 64.0, 128.0))
            .unwrap();
        assert!(
            (hit.score - svm.score(&d)).abs() < 1e-4,
            "{} {}",
            hit.score,
            svm.score(&d)
        );
        assert!(f.descriptors(&img, &[(4, 0)]).is_err());
    }
}
