//! Whole validation images: held-out person crops pasted, with their own 96x160 context, into held-out
//! person-free photos at known places and sizes, so detectors can be scored by F1 with the full multi-scale
//! search and grouping.
//!
//! INRIA crops carry the photo they were cut from, and that context often holds other people (crowds, couples)
//! who are not labelled. Each scene therefore also lists the pasted rectangles ([`Scene::context`]); scoring
//! treats them as ignore regions (Caltech's rule): an unmatched detection lying mostly inside one is neither right
//! nor wrong. Detections on the background photo still count as false positives.

use crate::data::centre_origin;
use crate::features::resize_rgb;
use crate::rng::SplitMix64;
use crate::{Result, TrainError};
use sunlit_core::{BBox, Image, Rgb8};

/// An image and the detector windows of the people in it.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The composed image.
    pub image: Image<Rgb8>,
    /// Detector windows of the pasted people, image pixels.
    pub truth: Vec<BBox>,
    /// The pasted crops (each holds one labelled window and unlabelled context): ignore regions for scoring.
    pub context: Vec<BBox>,
}

/// Options of [`compose_scenes`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneOptions {
    /// Backgrounds are shrunk so their longer side is at most this.
    pub max_side: usize,
    /// Crops pasted into each background (fewer where they do not fit without overlap).
    pub people_per_image: usize,
    /// Paste scale range (1 = the crop's own size, window 64x128).
    pub min_scale: f64,
    /// Largest paste scale.
    pub max_scale: f64,
    /// Seed of the crop order, scales and positions.
    pub seed: u64,
    /// Share of the crop's margin (outside the labelled window) over which the paste fades into the background:
    /// a hard-edged rectangle is a pair of strong vertical edges that no real photo has, and HOG fires on them.
    pub feather: f64,
}

impl Default for SceneOptions {
    fn default() -> Self {
        Self {
            max_side: 640,
            people_per_image: 3,
            min_scale: 1.0,
            max_scale: 2.0,
            seed: 0,
            feather: 0.75,
        }
    }
}

/// Pastes `crops` (cycled in a seeded order) into `backgrounds`, without overlap.
pub fn compose_scenes(
    backgrounds: &[Image<Rgb8>],
    crops: &[Image<Rgb8>],
    window: (usize, usize),
    o: &SceneOptions,
) -> Result<Vec<Scene>> {
    if crops.is_empty() || backgrounds.is_empty() {
        return Err(TrainError::Empty {
            what: "scene inputs",
            hint: " (need crops and backgrounds)".into(),
        });
    }
    if !(o.min_scale > 0.0 && o.max_scale >= o.min_scale && o.max_scale.is_finite()) {
        return Err(TrainError::Invalid {
            field: "scene scale",
            reason: format!("{}..{}", o.min_scale, o.max_scale),
        });
    }
    let mut rng = SplitMix64::derive(o.seed, 0x5CE9E);
    let mut order: Vec<usize> = (0..crops.len()).collect();
    rng.shuffle(&mut order);
    let mut next = 0;
    let mut scenes = Vec::with_capacity(backgrounds.len());
    for bg in backgrounds {
        let (w, h) = bg.size();
        let f = (o.max_side as f64 / w.max(h) as f64).min(1.0);
        let (bw, bh) = (
            ((w as f64 * f).round() as usize).max(1),
            ((h as f64 * f).round() as usize).max(1),
        );
        let mut image = if f < 1.0 {
            resize_rgb(bg, bw, bh)?
        } else {
            bg.clone()
        };
        let mut placed: Vec<BBox> = Vec::new();
        let mut truth = Vec::new();
        for _ in 0..o.people_per_image {
            let crop = &crops[order[next % order.len()]];
            next += 1;
            let s = o.min_scale + rng.unit() * (o.max_scale - o.min_scale);
            let (cw, ch) = (
                (crop.width() as f64 * s).round() as usize,
                (crop.height() as f64 * s).round() as usize,
            );
            if cw == 0 || ch == 0 || cw > bw || ch > bh {
                continue;
            }
            for _attempt in 0..30 {
                let (x, y) = (rng.below(bw - cw + 1), rng.below(bh - ch + 1));
                let r = BBox::new(x as f64, y as f64, cw as f64, ch as f64);
                if placed.iter().any(|p| p.intersection(&r) > 0.0) {
                    continue;
                }
                let scaled = resize_rgb(crop, cw, ch)?;
                let (ox, oy) = centre_origin(crop.size(), window).unwrap_or((0, 0));
                // Feather inside the crop's margin only, so the labelled window itself is the crop's pixels.
                let ramp = (ox.min(oy) as f64 * s * o.feather).floor() as usize;
                paste(&mut image, &scaled, x, y, ramp);
                truth.push(BBox::new(
                    x as f64 + ox as f64 * s,
                    y as f64 + oy as f64 * s,
                    window.0 as f64 * s,
                    window.1 as f64 * s,
                ));
                placed.push(r);
                break;
            }
        }
        scenes.push(Scene {
            image,
            truth,
            context: placed,
        });
    }
    Ok(scenes)
}

/// Copies `src` to (x, y), blending linearly into `dst` over the outer `ramp` pixels.
fn paste(dst: &mut Image<Rgb8>, src: &Image<Rgb8>, x: usize, y: usize, ramp: usize) {
    let (w, h) = src.size();
    let weight = |d: usize| {
        if d >= ramp {
            1.0
        } else {
            (d as f64 + 0.5) / ramp as f64
        }
    };
    for (j, row) in src.rows().enumerate() {
        let wy = weight(j.min(h - 1 - j));
        if let Some(d) = dst.row_mut(y + j) {
            if let Some(slot) = d.get_mut(x * 3..(x + w) * 3) {
                for (i, (dp, sp)) in slot
                    .chunks_exact_mut(3)
                    .zip(row.chunks_exact(3))
                    .enumerate()
                {
                    let a = wy.min(weight(i.min(w - 1 - i)));
                    for (dv, &sv) in dp.iter_mut().zip(sp) {
                        *dv = (a * sv as f64 + (1.0 - a) * *dv as f64).round() as u8;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pasted_people_are_where_the_truth_says() {
        let bg = Image::<Rgb8>::filled(1280, 960, 0);
        let crop = Image::<Rgb8>::filled(96, 160, 200);
        let o = SceneOptions {
            people_per_image: 2,
            min_scale: 1.5,
            max_scale: 1.5,
            ..SceneOptions::default()
        };
        let s = compose_scenes(&[bg], &[crop], (64, 128), &o).unwrap();
        assert_eq!(s[0].image.size(), (640, 480));
        assert_eq!(s[0].truth.len(), 2);
        for t in &s[0].truth {
            assert_eq!((t.w, t.h), (96.0, 192.0));
            let (cx, cy) = t.center();
            assert_eq!(
                s[0].image.pixel(cx as usize, cy as usize),
                Some(&[200u8, 200, 200][..])
            );
        }
        assert!(s[0].truth[0].intersection(&s[0].truth[1]) == 0.0);
        assert_eq!(s[0].context.len(), 2);
        for (t, c) in s[0].truth.iter().zip(&s[0].context) {
            assert_eq!((c.w, c.h), (144.0, 240.0));
            assert!(t.intersection(c) == t.area());
            // The paste fades in over its margin: the outer pixel is mostly background, the window is all crop.
            let edge = s[0].image.pixel(c.x as usize, c.y as usize + 100).unwrap()[0];
            let inner = s[0].image.pixel(t.x as usize, t.y as usize).unwrap()[0];
            assert!(edge > 0 && edge < 20, "{edge}");
            assert_eq!(inner, 200);
        }
        assert!(compose_scenes(&[], &[], (64, 128), &o).is_err());
    }
}
