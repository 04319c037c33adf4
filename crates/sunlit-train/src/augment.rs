//! Data augmentation hook: every image of a set plus transformed copies of it (e.g. under simulated lighting,
//! `sunlit train --augment lighting`). Copies are named `name#tag`, so they share their source image's key
//! ([`crate::split::source_key`]) and land on the same side of the train/validation split.

use crate::train::{ImageSet, LoadFn};
use sunlit_core::{Image, Rgb8};

/// A transform of image `item` for copy `copy` (0-based; the caller seeds by both).
pub type AugmentFn<'a> = dyn Fn(Image<Rgb8>, usize, usize) -> Image<Rgb8> + Sync + 'a;

/// An image set and `tags.len()` transformed copies of each image.
pub struct Augmented<'a> {
    names: Vec<String>,
    base: &'a LoadFn<'a>,
    n: usize,
    f: &'a AugmentFn<'a>,
}

impl<'a> Augmented<'a> {
    /// The originals first (same indices as in `set`), then copy `c` of item `i` at `n · (c + 1) + i`.
    ///
    /// ```
    /// use sunlit_core::{Image, Rgb8};
    /// use sunlit_train::augment::Augmented;
    /// use sunlit_train::train::ImageSet;
    /// let load = |_i: usize| Ok(Image::<Rgb8>::filled(4, 4, 100));
    /// let set = ImageSet { names: vec!["crop001a.png".into()], load: &load };
    /// let halve = |img: Image<Rgb8>, _item: usize, _copy: usize| {
    ///     Image::from_vec(4, 4, img.as_slice().iter().map(|v| v / 2).collect()).unwrap()
    /// };
    /// let aug = Augmented::new(&set, &["dark"], &halve);
    /// assert_eq!(aug.names(), vec!["crop001a.png", "crop001a.png#dark"]);
    /// assert_eq!(aug.load(1).unwrap().as_slice()[0], 50);
    /// assert_eq!(sunlit_train::split::source_key(&aug.names()[1]), "crop001");
    /// ```
    pub fn new(set: &ImageSet<'a>, tags: &[&str], f: &'a AugmentFn<'a>) -> Self {
        let mut names = set.names.clone();
        for t in tags {
            names.extend(set.names.iter().map(|n| format!("{n}#{t}")));
        }
        Self {
            n: set.names.len(),
            names,
            base: set.load,
            f,
        }
    }

    /// Every name, originals first, then `name#tag` per tag.
    pub fn names(&self) -> Vec<String> {
        self.names.clone()
    }

    /// Loads image `i` of the augmented list.
    pub fn load(&self, i: usize) -> Result<Image<Rgb8>, String> {
        if self.n == 0 || i >= self.names.len() {
            return Err(format!("augmented image {i} out of range"));
        }
        let (copy, item) = (i / self.n, i % self.n);
        let img = (self.base)(item)?;
        Ok(if copy == 0 {
            img
        } else {
            (self.f)(img, item, copy - 1)
        })
    }
}
