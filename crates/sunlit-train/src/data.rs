//! Training windows: positives from person crops (window at the crop's centre), random negative windows from
//! person-free images at random scales.

use crate::features::{mirror_rgb, pyramid_scales, WindowFeatures};
use crate::rng::SplitMix64;
use crate::{Result, TrainError};
use std::collections::HashMap;
use sunlit_core::{Image, Rgb8};

/// Top-left corner of a `window` centred in an image of `size`, rounded down to the 8-pixel grid HOG scans on.
/// `None` if the image is smaller than the window.
pub fn centre_origin(size: (usize, usize), window: (usize, usize)) -> Option<(usize, usize)> {
    if size.0 < window.0 || size.1 < window.1 {
        return None;
    }
    let snap = |v: usize| v / 8 * 8;
    Some((snap((size.0 - window.0) / 2), snap((size.1 - window.1) / 2)))
}

/// For each crop, whether its left–right mirror image is *not* already among the crops of the same source group
/// (INRIA's training positives ship mirrored pairs; mirroring them again would double-count every person).
pub fn needs_mirror(crops: &[&Image<Rgb8>], groups: &[&str]) -> Vec<bool> {
    let key = |img: &Image<Rgb8>| {
        // FNV-1a over size and pixels: cheap, and equal images collide by construction.
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in (img.width() as u64)
            .to_le_bytes()
            .iter()
            .chain(&(img.height() as u64).to_le_bytes())
            .chain(img.as_slice())
        {
            h = (h ^ *b as u64).wrapping_mul(0x100_0000_01b3);
        }
        h
    };
    let mut by_group: HashMap<(&str, u64), Vec<usize>> = HashMap::new();
    for (i, (c, g)) in crops.iter().zip(groups).enumerate() {
        by_group.entry((g, key(c))).or_default().push(i);
    }
    crops
        .iter()
        .zip(groups)
        .map(|(c, g)| {
            let m = mirror_rgb(c);
            let found = by_group
                .get(&(g, key(&m)))
                .is_some_and(|ids| ids.iter().any(|&j| crops.get(j).is_some_and(|o| **o == m)));
            !found
        })
        .collect()
}

/// Descriptor of the centre window of a positive crop, and of its mirror when `mirror` is set.
pub fn positive_descriptors(
    features: &dyn WindowFeatures,
    crop: &Image<Rgb8>,
    name: &str,
    mirror: bool,
) -> Result<Vec<Vec<f32>>> {
    let window = features.window();
    let origin = centre_origin(crop.size(), window).ok_or_else(|| TrainError::TooSmall {
        what: name.to_string(),
        width: crop.width(),
        height: crop.height(),
        window_width: window.0,
        window_height: window.1,
    })?;
    let mut out = features.descriptors(crop, &[origin])?;
    if mirror {
        let m = mirror_rgb(crop);
        let o = centre_origin(m.size(), window).unwrap_or(origin);
        out.extend(features.descriptors(&m, &[o])?);
    }
    Ok(out)
}

/// `count` random negative windows of `image`: a log-uniform random scale (1 .. the largest that still holds the
/// window), then a random grid position on that pyramid level. Seeded per image, so order of processing does not
/// matter.
pub fn random_negative_descriptors(
    features: &dyn WindowFeatures,
    image: &Image<Rgb8>,
    name: &str,
    count: usize,
    seed: u64,
) -> Result<Vec<Vec<f32>>> {
    let window = features.window();
    let scales = pyramid_scales(image.size(), window, 1.05);
    let Some(&max_scale) = scales.last() else {
        return Err(TrainError::TooSmall {
            what: name.to_string(),
            width: image.width(),
            height: image.height(),
            window_width: window.0,
            window_height: window.1,
        });
    };
    let mut rng = SplitMix64::new(seed);
    let mut out = Vec::with_capacity(count);
    for _ in 0..count {
        let s = (rng.unit() * max_scale.ln()).exp();
        let lw = ((image.width() as f64 / s).round() as usize).max(window.0);
        let lh = ((image.height() as f64 / s).round() as usize).max(window.1);
        let level = if (lw, lh) == image.size() {
            image.clone()
        } else {
            sunlit_hog::resize_linear_exact_rgb(image, lw, lh)
        };
        let x = rng.below((lw - window.0) / 8 + 1) * 8;
        let y = rng.below((lh - window.1) / 8 + 1) * 8;
        out.extend(features.descriptors(&level, &[(x, y)])?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_of_inria_crop_is_16_16() {
        assert_eq!(centre_origin((96, 160), (64, 128)), Some((16, 16)));
        assert_eq!(centre_origin((64, 128), (64, 128)), Some((0, 0)));
        assert_eq!(centre_origin((70, 140), (64, 128)), Some((0, 0)));
        assert_eq!(centre_origin((63, 128), (64, 128)), None);
    }

    #[test]
    fn mirrored_pairs_are_recognised() {
        let a = Image::<Rgb8>::from_vec(2, 1, vec![1, 2, 3, 4, 5, 6]).unwrap();
        let b = mirror_rgb(&a);
        let c = Image::<Rgb8>::from_vec(2, 1, vec![9, 9, 9, 1, 1, 1]).unwrap();
        // a and b are a pair in group g; c has no mirror; b alone in group h has none either.
        let need = needs_mirror(&[&a, &b, &c, &b], &["g", "g", "g", "h"]);
        assert_eq!(need, vec![false, false, true, true]);
        // A symmetric crop is its own mirror.
        let s = Image::<Rgb8>::from_vec(2, 1, vec![7, 7, 7, 7, 7, 7]).unwrap();
        assert_eq!(needs_mirror(&[&s], &["x"]), vec![false]);
    }
}
