//! Whole validation images: held-out person crops pasted, with their own 96x160 context, into held-out
//! person-free photos at known places and sizes, so detectors can be scored by F1 with the full multi-scale
//! search and grouping.

use crate::data::centre_origin;
use crate::features::resize_rgb;
use crate::rng::SplitMix64;
use crate::{Result, TrainError};
use sunlit_core::{BBox, Image, Rgb8};

/// An image and the detector windows of the people in it.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub image: Image<Rgb8>,
    pub truth: Vec<BBox>,
}

/// Options of [`compose_scenes`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneOptions {
    /// Backgrounds are shrunk so their longer side is at most this.
    pub max_side: usize,
    pub people_per_image: usize,
    /// Paste scale range (1 = the crop's own size, window 64x128).
    pub min_scale: f64,
    pub max_scale: f64,
    pub seed: u64,
}

impl Default for SceneOptions {
    fn default() -> Self {
        Self {
            max_side: 640,
            people_per_image: 3,
            min_scale: 1.0,
            max_scale: 2.0,
            seed: 0,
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
                paste(&mut image, &scaled, x, y);
                let (ox, oy) = centre_origin(crop.size(), window).unwrap_or((0, 0));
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
        scenes.push(Scene { image, truth });
    }
    Ok(scenes)
}

fn paste(dst: &mut Image<Rgb8>, src: &Image<Rgb8>, x: usize, y: usize) {
    let w = src.width();
    for (j, row) in src.rows().enumerate() {
        if let Some(d) = dst.row_mut(y + j) {
            if let Some(slot) = d.get_mut(x * 3..(x + w) * 3) {
                slot.copy_from_slice(row);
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
        assert!(compose_scenes(&[], &[], (64, 128), &o).is_err());
    }
}
