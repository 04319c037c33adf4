//! Grouping of raw multi-scale hits: OpenCV's `groupRectangles` (HOG variant), mean-shift, greedy IoU NMS.
//!
//! Rectangles are integers in the working image, as OpenCV keeps them, so the grouped boxes match its output.

/// An integer rectangle `(x, y, w, h)` as OpenCV's `cv::Rect`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Rect {
    pub x: i64,
    pub y: i64,
    pub w: i64,
    pub h: i64,
}

/// A raw hit: rectangle in the working image, SVM score and pyramid scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Hit {
    pub rect: Rect,
    pub score: f64,
    pub scale: f64,
}

/// OpenCV's `cvRound` on doubles: round half to even.
pub(crate) fn cv_round(v: f64) -> i64 {
    v.round_ties_even() as i64
}

fn similar(a: &Rect, b: &Rect, eps: f64) -> bool {
    let delta = eps * ((a.w.min(b.w) + a.h.min(b.h)) as f64) * 0.5;
    ((a.x - b.x).abs() as f64) <= delta
        && ((a.y - b.y).abs() as f64) <= delta
        && ((a.x + a.w - b.x - b.w).abs() as f64) <= delta
        && ((a.y + a.h - b.y - b.h).abs() as f64) <= delta
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// `HOGDescriptor::groupRectangles`: equivalence classes of similar rectangles (eps), averaged, weight = max
/// member score; classes with `n <= threshold` dropped, and classes lying inside a stronger one.
#[allow(clippy::needless_range_loop)]
pub(crate) fn group_rectangles(hits: &[Hit], threshold: usize, eps: f64) -> Vec<(Rect, f64)> {
    if threshold == 0 {
        return hits.iter().map(|h| (h.rect, h.score)).collect();
    }
    let n = hits.len();
    let mut parent: Vec<usize> = (0..n).collect();
    for i in 0..n {
        for j in i + 1..n {
            if similar(&hits[i].rect, &hits[j].rect, eps) {
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                if a != b {
                    parent[b.max(a)] = a.min(b);
                }
            }
        }
    }
    // Class ids in order of first member, as OpenCV's partition numbers them.
    let mut label = vec![usize::MAX; n];
    let mut classes: Vec<([f64; 4], usize, f64)> = Vec::new();
    for i in 0..n {
        let r = find(&mut parent, i);
        if label[r] == usize::MAX {
            label[r] = classes.len();
            classes.push(([0.0; 4], 0, f64::MIN));
        }
        let c = &mut classes[label[r]];
        let rect = hits[i].rect;
        c.0[0] += rect.x as f64;
        c.0[1] += rect.y as f64;
        c.0[2] += rect.w as f64;
        c.0[3] += rect.h as f64;
        c.1 += 1;
        c.2 = c.2.max(hits[i].score);
    }
    let avg: Vec<(Rect, usize, f64)> = classes
        .iter()
        .map(|(s, k, w)| {
            let f = 1.0 / *k as f64;
            (
                Rect {
                    x: cv_round(s[0] * f),
                    y: cv_round(s[1] * f),
                    w: cv_round(s[2] * f),
                    h: cv_round(s[3] * f),
                },
                *k,
                *w,
            )
        })
        .collect();
    let mut out = Vec::new();
    for (i, &(r1, n1, w1)) in avg.iter().enumerate() {
        if n1 <= threshold {
            continue;
        }
        let inside = avg.iter().enumerate().any(|(j, &(r2, n2, _))| {
            if j == i || n2 <= threshold {
                return false;
            }
            let dx = cv_round(r2.w as f64 * eps);
            let dy = cv_round(r2.h as f64 * eps);
            r1.x >= r2.x - dx
                && r1.y >= r2.y - dy
                && r1.x + r1.w <= r2.x + r2.w + dx
                && r1.y + r1.h <= r2.y + r2.h + dy
                && (n2 > n1.max(3) || n1 < 3)
        });
        if !inside {
            out.push((r1, w1));
        }
    }
    out
}

/// Mean-shift grouping in (centre x, centre y, log scale) with OpenCV's kernel (8, 16, log 1.3), the x/y
/// widths growing with scale. Modes closer than 1 (scaled distance) merge; kept if their density > threshold.
pub(crate) fn group_meanshift(
    hits: &[Hit],
    threshold: f64,
    window: (usize, usize),
) -> Vec<(Rect, f64)> {
    let kernel = [8.0, 16.0, 1.3f64.ln()];
    let pts: Vec<[f64; 3]> = hits
        .iter()
        .map(|h| {
            let r = h.rect;
            [
                (r.x as f64 + (r.x + r.w) as f64) * 0.5,
                (r.y as f64 + (r.y + r.h) as f64) * 0.5,
                h.scale.ln(),
            ]
        })
        .collect();
    let sig = |z: f64| [kernel[0] * z.exp(), kernel[1] * z.exp(), kernel[2]];
    // Weighted mean of the points under kernels sized at each point's own scale.
    let shift = |p: [f64; 3]| -> [f64; 3] {
        let (mut num, mut den) = ([0.0; 3], [0.0; 3]);
        for (q, h) in pts.iter().zip(hits) {
            let s = sig(q[2]);
            let a = [q[0] / s[0], q[1] / s[1], q[2] / s[2]];
            let b = [p[0] / s[0], p[1] / s[1], p[2] / s[2]];
            let d2: f64 = (0..3).map(|k| (a[k] - b[k]).powi(2)).sum();
            let w = h.score * (-d2 / 2.0).exp() / (s[0] + s[1] + s[2]).sqrt();
            for k in 0..3 {
                num[k] += w * a[k];
                den[k] += w / s[k];
            }
        }
        [num[0] / den[0], num[1] / den[1], num[2] / den[2]]
    };
    let dist = |p: [f64; 3], q: [f64; 3]| -> f64 {
        let s = sig(q[2]);
        (0..3).map(|k| ((q[k] - p[k]) / s[k]).powi(2)).sum()
    };
    let mut modes: Vec<[f64; 3]> = Vec::new();
    for &p0 in &pts {
        let mut p = shift(p0);
        for _ in 0..100 {
            let q = shift(p);
            let done = dist(q, p) <= 1e-5;
            p = q;
            if done {
                break;
            }
        }
        if p.iter().all(|v| v.is_finite()) && !modes.iter().any(|m| dist(p, *m) < 1.0) {
            modes.push(p);
        }
    }
    let mut out = Vec::new();
    for m in modes {
        let weight: f64 = pts
            .iter()
            .zip(hits)
            .map(|(q, h)| {
                let s = sig(q[2]);
                let d2: f64 = (0..3).map(|k| ((q[k] - m[k]) / s[k]).powi(2)).sum();
                h.score * (-d2 / 2.0).exp() / (s[0] + s[1] + s[2]).sqrt()
            })
            .sum();
        let scale = m[2].exp();
        let (w, h) = (
            (window.0 as f64 * scale) as i64,
            (window.1 as f64 * scale) as i64,
        );
        let rect = Rect {
            x: (m[0] - (w / 2) as f64) as i64,
            y: (m[1] - (h / 2) as f64) as i64,
            w,
            h,
        };
        if weight > threshold {
            out.push((rect, weight));
        }
    }
    out
}

/// Greedy non-maximum suppression: best score first, drop boxes overlapping a kept one by IoU > `iou`.
pub(crate) fn nms(hits: &[Hit], iou: f64) -> Vec<(Rect, f64)> {
    let mut order: Vec<usize> = (0..hits.len()).collect();
    order.sort_by(|&a, &b| hits[b].score.total_cmp(&hits[a].score));
    let bbox = |r: &Rect| sunlit_core::BBox::new(r.x as f64, r.y as f64, r.w as f64, r.h as f64);
    let mut kept: Vec<(Rect, f64)> = Vec::new();
    for i in order {
        let b = bbox(&hits[i].rect);
        if kept.iter().all(|(k, _)| bbox(k).iou(&b) <= iou) {
            kept.push((hits[i].rect, hits[i].score));
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hit(x: i64, y: i64, w: i64, score: f64) -> Hit {
        Hit {
            rect: Rect { x, y, w, h: 2 * w },
            score,
            scale: w as f64 / 64.0,
        }
    }

    #[test]
    fn group_needs_more_than_threshold_members() {
        let hits = vec![
            hit(100, 100, 64, 0.5),
            hit(102, 101, 64, 0.9),
            hit(104, 98, 66, 0.2),
            hit(400, 100, 64, 3.0),
        ];
        let g = group_rectangles(&hits, 2, 0.2);
        assert_eq!(g.len(), 1);
        assert_eq!(
            g[0].0,
            Rect {
                x: 102,
                y: 100,
                w: 65,
                h: 129
            }
        ); // 64.67 -> 65, 129.33 -> 129
        assert_eq!(g[0].1, 0.9);
        assert_eq!(group_rectangles(&hits, 0, 0.2).len(), 4);
    }

    #[test]
    fn nms_keeps_best() {
        let hits = vec![
            hit(100, 100, 64, 0.5),
            hit(104, 100, 64, 0.9),
            hit(400, 100, 64, 0.1),
        ];
        let k = nms(&hits, 0.3);
        assert_eq!(k.len(), 2);
        assert_eq!(k[0].1, 0.9);
    }

    #[test]
    fn meanshift_merges_a_cluster() {
        let hits = vec![
            hit(100, 100, 64, 1.0),
            hit(104, 102, 64, 1.0),
            hit(102, 98, 67, 1.0),
            hit(500, 100, 64, 1.0),
        ];
        let g = group_meanshift(&hits, 0.0, (64, 128));
        assert_eq!(g.len(), 2, "{g:?}");
        assert!(
            (g[0].0.x - 102).abs() <= 3 && (g[0].0.w - 65).abs() <= 2,
            "{g:?}"
        );
    }
}
