//! Which boxes of two sets overlap: a uniform grid over one set, so a frame of n boxes costs about n times the
//! boxes near each one, not n² (every matching rule here needs a positive intersection: IoU ≥ a threshold > 0,
//! intersection over area ≥ a threshold > 0).

use sunlit_core::{BBox, Limit, LimitExceeded};

/// A box covering more cells than this is tested against every box of the other set instead of being gridded.
const MAX_CELLS_PER_BOX: i64 = 64;

fn cell_span(b: &BBox, s: f64) -> Option<(i64, i64, i64, i64)> {
    // float → int casts saturate, so absurd coordinates become a huge span, i.e. a "big" box
    let (x0, y0) = ((b.x / s).floor() as i64, (b.y / s).floor() as i64);
    let (x1, y1) = (
        (b.right() / s).floor() as i64,
        (b.bottom() / s).floor() as i64,
    );
    let n = (x1.saturating_sub(x0) + 1).saturating_mul(y1.saturating_sub(y0) + 1);
    (b.is_valid() && n <= MAX_CELLS_PER_BOX).then_some((x0, y0, x1, y1))
}

fn overlaps(a: &BBox, b: &BBox) -> bool {
    a.intersection(b) > 0.0
}

/// A grid over a set of boxes, asked which of them overlap a given box.
pub(crate) struct Grid<'a> {
    boxes: &'a [BBox],
    s: f64,
    cells: std::collections::HashMap<(i64, i64), Vec<u32>>,
    big: Vec<u32>,
    stamp: Vec<u32>,
    query: u32,
}

impl<'a> Grid<'a> {
    pub(crate) fn new(boxes: &'a [BBox]) -> Self {
        // cell size: the median box extent, so a typical box covers a few cells
        let mut ext: Vec<f64> = boxes
            .iter()
            .filter(|x| x.is_valid())
            .map(|x| x.w.max(x.h))
            .collect();
        let s = if ext.is_empty() {
            1.0
        } else {
            let mid = ext.len() / 2;
            *ext.select_nth_unstable_by(mid, f64::total_cmp).1
        }
        .max(1e-9);
        let mut cells: std::collections::HashMap<(i64, i64), Vec<u32>> = Default::default();
        let mut big = Vec::new();
        for (j, bb) in boxes.iter().enumerate() {
            match cell_span(bb, s) {
                Some((x0, y0, x1, y1)) => {
                    for cy in y0..=y1 {
                        for cx in x0..=x1 {
                            cells.entry((cx, cy)).or_default().push(j as u32);
                        }
                    }
                }
                None => big.push(j as u32),
            }
        }
        Grid {
            boxes,
            s,
            cells,
            big,
            stamp: vec![u32::MAX; boxes.len()],
            query: 0,
        }
    }

    /// The boxes overlapping `q` with positive area, ascending, into `out` (cleared first).
    pub(crate) fn overlapping(&mut self, q: &BBox, out: &mut Vec<u32>) {
        out.clear();
        self.query = self.query.wrapping_add(1);
        if self.query == u32::MAX {
            self.stamp.iter_mut().for_each(|v| *v = u32::MAX);
            self.query = 0;
        }
        let (boxes, stamp, query) = (self.boxes, &mut self.stamp, self.query);
        let mut try_one = |j: u32, out: &mut Vec<u32>| {
            if stamp[j as usize] != query {
                stamp[j as usize] = query;
                if overlaps(q, &boxes[j as usize]) {
                    out.push(j);
                }
            }
        };
        match cell_span(q, self.s) {
            Some((x0, y0, x1, y1)) => {
                for cy in y0..=y1 {
                    for cx in x0..=x1 {
                        if let Some(v) = self.cells.get(&(cx, cy)) {
                            for &j in v {
                                try_one(j, out);
                            }
                        }
                    }
                }
                for &j in &self.big {
                    try_one(j, out);
                }
            }
            None => {
                for j in 0..boxes.len() as u32 {
                    try_one(j, out);
                }
            }
        }
        out.sort_unstable();
    }
}

/// For each box of `a`, the indexes of the boxes of `b` it overlaps with positive area, ascending. At most
/// `max_pairs` pairs in all (more is an error: a pile-up of boxes whose matching cannot be bounded).
pub(crate) fn overlapping(
    a: &[BBox],
    b: &[BBox],
    max_pairs: u64,
) -> Result<Vec<Vec<u32>>, LimitExceeded> {
    let mut out = vec![Vec::new(); a.len()];
    if b.is_empty() {
        return Ok(out);
    }
    let mut grid = Grid::new(b);
    let mut pairs = 0u64;
    for (ab, hits) in a.iter().zip(out.iter_mut()) {
        grid.overlapping(ab, hits);
        pairs += hits.len() as u64;
        if pairs > max_pairs {
            return Err(LimitExceeded {
                limit: Limit::AssignmentSteps,
                amount: pairs,
                max: max_pairs,
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(a: &[BBox], b: &[BBox]) -> Vec<Vec<u32>> {
        a.iter()
            .map(|x| {
                (0..b.len() as u32)
                    .filter(|&j| x.intersection(&b[j as usize]) > 0.0)
                    .collect()
            })
            .collect()
    }

    #[test]
    fn finds_exactly_the_overlapping_pairs() {
        let mut s = 99u64;
        let mut rnd = |m: f64| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s % 10_000) as f64 / 10_000.0 * m
        };
        for _ in 0..20 {
            let mut mk = |n: usize| -> Vec<BBox> {
                (0..n)
                    .map(|k| {
                        if k % 17 == 0 {
                            // a few huge boxes and a degenerate one
                            BBox::new(rnd(100.0) - 50.0, rnd(100.0), 900.0, 700.0)
                        } else if k % 23 == 0 {
                            BBox::new(rnd(500.0), rnd(500.0), 0.0, 10.0)
                        } else {
                            BBox::new(rnd(500.0), rnd(400.0), 5.0 + rnd(60.0), 5.0 + rnd(120.0))
                        }
                    })
                    .collect()
            };
            let (a, b) = (mk(120), mk(90));
            assert_eq!(overlapping(&a, &b, u64::MAX).unwrap(), brute(&a, &b));
        }
        let one = [BBox::new(0.0, 0.0, 10.0, 10.0)];
        assert!(overlapping(&one, &[], 0).unwrap()[0].is_empty());
        let pile = vec![BBox::new(0.0, 0.0, 10.0, 10.0); 50];
        let e = overlapping(&pile, &pile, 1000).unwrap_err();
        assert!(e.amount > 1000);
    }
}
