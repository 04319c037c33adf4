use serde::{Deserialize, Serialize};

/// An axis-aligned box in pixel coordinates: top-left corner `(x, y)`, size `(w, h)`.
///
/// ```
/// use sunlit_core::BBox;
/// let a = BBox::new(0.0, 0.0, 10.0, 10.0);
/// let b = BBox::new(5.0, 0.0, 10.0, 10.0);
/// assert!((a.iou(&b) - 50.0 / 150.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct BBox {
    /// Left edge, pixels.
    pub x: f64,
    /// Top edge, pixels.
    pub y: f64,
    /// Width, pixels.
    pub w: f64,
    /// Height, pixels.
    pub h: f64,
}

impl BBox {
    /// Box from its top-left corner and size (pixels). Not checked: see [`BBox::is_valid`].
    pub const fn new(x: f64, y: f64, w: f64, h: f64) -> Self {
        Self { x, y, w, h }
    }
    /// Box from its centre and size.
    pub fn from_center(cx: f64, cy: f64, w: f64, h: f64) -> Self {
        Self::new(cx - w / 2.0, cy - h / 2.0, w, h)
    }
    /// Right edge (`x + w`), exclusive.
    pub fn right(&self) -> f64 {
        self.x + self.w
    }
    /// Bottom edge (`y + h`), exclusive.
    pub fn bottom(&self) -> f64 {
        self.y + self.h
    }
    /// Centre `(x, y)`.
    pub fn center(&self) -> (f64, f64) {
        (self.x + self.w / 2.0, self.y + self.h / 2.0)
    }
    /// Area; 0 for degenerate (negative or zero) sizes.
    pub fn area(&self) -> f64 {
        self.w.max(0.0) * self.h.max(0.0)
    }
    /// True when the box has a positive, finite size and a finite position.
    pub fn is_valid(&self) -> bool {
        self.x.is_finite()
            && self.y.is_finite()
            && self.w.is_finite()
            && self.h.is_finite()
            && self.w > 0.0
            && self.h > 0.0
    }
    /// True when the point lies inside the box (left and top edges included, right and bottom excluded).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.x && x < self.right() && y >= self.y && y < self.bottom()
    }
    /// Area of the overlap with `other`.
    pub fn intersection(&self, other: &BBox) -> f64 {
        let w = self.right().min(other.right()) - self.x.max(other.x);
        let h = self.bottom().min(other.bottom()) - self.y.max(other.y);
        if w <= 0.0 || h <= 0.0 {
            0.0
        } else {
            w * h
        }
    }
    /// Share of this box's area that lies inside `region` (Caltech's intersection-over-area rule for ignore
    /// regions); 0 for an empty box.
    pub fn intersection_over_area(&self, region: &BBox) -> f64 {
        let a = self.area();
        if a <= 0.0 {
            0.0
        } else {
            self.intersection(region) / a
        }
    }
    /// Intersection over union; 0 when both are empty.
    pub fn iou(&self, other: &BBox) -> f64 {
        let inter = self.intersection(other);
        let union = self.area() + other.area() - inter;
        if union <= 0.0 {
            0.0
        } else {
            inter / union
        }
    }
    /// The part of the box inside `[0, width) x [0, height)`; `None` if nothing remains.
    pub fn clip(&self, width: f64, height: f64) -> Option<BBox> {
        let x0 = self.x.max(0.0);
        let y0 = self.y.max(0.0);
        let x1 = self.right().min(width);
        let y1 = self.bottom().min(height);
        if x1 > x0 && y1 > y0 {
            Some(BBox::new(x0, y0, x1 - x0, y1 - y0))
        } else {
            None
        }
    }
    /// The box scaled about the origin (e.g. to undo an image resize).
    pub fn scaled(&self, s: f64) -> BBox {
        BBox::new(self.x * s, self.y * s, self.w * s, self.h * s)
    }
    /// `[x, y, w, h]`.
    pub fn to_array(&self) -> [f64; 4] {
        [self.x, self.y, self.w, self.h]
    }
}

/// One detected person.
///
/// `window` is the detector window that fired; `person` is the tight box of the person inside it
/// (for INRIA-style 64x128 models, the central 96 px of height).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// The detector window that fired, in the image's pixels.
    pub window: BBox,
    /// The tight box of the person inside `window` (`"box"` in JSON).
    #[serde(rename = "box")]
    pub person: BBox,
    /// Detector score (the SVM margin for HOG: higher is surer, 0 is the decision boundary).
    pub score: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn iou_cases() {
        let a = BBox::new(0.0, 0.0, 10.0, 10.0);
        assert!(a.contains(0.0, 9.9) && !a.contains(10.0, 5.0) && !a.contains(5.0, -0.1));
        assert_eq!(
            a.intersection_over_area(&BBox::new(5.0, 0.0, 100.0, 100.0)),
            0.5
        );
        assert_eq!(
            BBox::new(0.0, 0.0, 0.0, 5.0).intersection_over_area(&a),
            0.0
        );
        assert_eq!(a.iou(&a), 1.0);
        assert_eq!(a.iou(&BBox::new(10.0, 0.0, 5.0, 5.0)), 0.0);
        assert_eq!(a.iou(&BBox::new(0.0, 0.0, 0.0, 0.0)), 0.0);
        assert_eq!(BBox::default().iou(&BBox::default()), 0.0);
        assert!((a.iou(&BBox::new(0.0, 0.0, 5.0, 10.0)) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn clip_cases() {
        let b = BBox::new(-5.0, -5.0, 10.0, 10.0);
        assert_eq!(b.clip(100.0, 100.0), Some(BBox::new(0.0, 0.0, 5.0, 5.0)));
        assert_eq!(BBox::new(200.0, 0.0, 5.0, 5.0).clip(100.0, 100.0), None);
    }

    proptest! {
        #[test]
        fn iou_is_symmetric_and_bounded(x in -50.0..50.0f64, y in -50.0..50.0f64, w in 0.1..40.0f64, h in 0.1..40.0f64,
                                        x2 in -50.0..50.0f64, y2 in -50.0..50.0f64, w2 in 0.1..40.0f64, h2 in 0.1..40.0f64) {
            let a = BBox::new(x, y, w, h);
            let b = BBox::new(x2, y2, w2, h2);
            let i = a.iou(&b);
            prop_assert!((0.0..=1.0 + 1e-12).contains(&i));
            prop_assert!((i - b.iou(&a)).abs() < 1e-12);
            prop_assert!(a.intersection(&b) <= a.area().min(b.area()) + 1e-9);
        }
    }
}
