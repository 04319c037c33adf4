//! CLEAR-MOT and identity (IDF1) metrics, defined exactly as py-motmetrics 1.4 defines them.
//!
//! Per frame (frames in increasing order, boxes in input order):
//! 1. an object matched to a hypothesis before keeps it if that hypothesis is present and still within the
//!    IoU threshold (a `MATCH`);
//! 2. the remaining pairs are assigned by a minimum-cost matching of maximum cardinality on `1 − IoU`
//!    (pairs with `1 − IoU > 1 − iou_threshold` cannot pair); a pair contradicting the object's previous
//!    hypothesis is a `SWITCH` (no time limit), otherwise a `MATCH`;
//! 3. unmatched objects are misses, unmatched hypotheses false positives.
//!
//! MOTA = 1 − (misses + switches + false positives) / objects; MOTP = mean of `1 − IoU` over matches and switches
//! (lower is better, motmetrics' convention); a fragmentation is a tracked → missed transition inside an object's
//! tracked span; mostly tracked ≥ 80 % of its frames tracked, mostly lost < 20 %. IDF1 uses the global one-to-one
//! identity assignment maximising the number of frames where paired boxes overlap at the threshold.
//! Ratios with a zero denominator are NaN (as motmetrics' `quiet_divide`).
//!
//! ```
//! use sunlit_core::BBox;
//! use sunlit_eval::mot::{evaluate_tracks, TrackBox};
//! let b = BBox::new(0.0, 0.0, 10.0, 20.0);
//! let gt = [TrackBox { frame: 1, id: 1, bbox: b }, TrackBox { frame: 2, id: 1, bbox: b }];
//! let hyp = [TrackBox { frame: 1, id: 7, bbox: b }, TrackBox { frame: 2, id: 8, bbox: b }];
//! let m = evaluate_tracks(&gt, &hyp, 0.5);
//! assert_eq!((m.num_matches, m.id_switches, m.num_misses), (1, 1, 0));
//! assert_eq!(m.mota, 0.5);
//! assert_eq!(m.idf1, 0.5);
//! ```

use crate::hungarian::{assign, assign_partial};
use crate::EvalError;
use serde::Serialize;
use std::collections::{BTreeMap, HashMap};
use sunlit_core::{BBox, Limit, Limits};

/// One box of a track (ground truth or hypothesis) in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackBox {
    /// Frame number.
    pub frame: u64,
    /// Object or hypothesis id.
    pub id: u64,
    /// The box, image pixels.
    pub bbox: BBox,
}

/// CLEAR-MOT and identity metrics (motmetrics names and definitions).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotMetrics {
    /// Multiple-object tracking accuracy (1 is perfect; may be negative).
    pub mota: f64,
    /// Mean `1 − IoU` over matched pairs (0 is perfect).
    pub motp: f64,
    /// Identity F1: 2 IDTP / (2 IDTP + IDFP + IDFN).
    pub idf1: f64,
    /// Identity precision: IDTP / (IDTP + IDFP).
    pub idp: f64,
    /// Identity recall: IDTP / (IDTP + IDFN).
    pub idr: f64,
    /// `SWITCH` events.
    pub id_switches: usize,
    /// Tracked → missed transitions inside objects' tracked spans.
    pub fragmentations: usize,
    /// Objects tracked in at least 80 % of their frames.
    pub mostly_tracked: usize,
    /// Objects neither mostly tracked nor mostly lost.
    pub partially_tracked: usize,
    /// Objects tracked in under 20 % of their frames.
    pub mostly_lost: usize,
    /// Ground-truth boxes.
    pub num_objects: usize,
    /// `MATCH` events only; `num_detections` = matches + switches.
    pub num_matches: usize,
    /// Hypothesis boxes matched to no object.
    pub num_false_positives: usize,
    /// Object boxes matched to no hypothesis.
    pub num_misses: usize,
    /// Distinct ground-truth ids.
    pub num_unique_objects: usize,
    /// Detections / (detections + false positives).
    pub precision: f64,
    /// Detections / object boxes.
    pub recall: f64,
    /// Matched pairs (`MATCH` + `SWITCH`).
    pub num_detections: usize,
    /// Hypothesis boxes.
    pub num_predictions: usize,
    /// Frames with a ground-truth or hypothesis box.
    pub num_frames: usize,
    /// Identity true positives (box pairs of the global identity assignment that overlap at the threshold).
    pub idtp: usize,
    /// Identity false positives (hypothesis boxes not in an IDTP).
    pub idfp: usize,
    /// Identity false negatives (object boxes not in an IDTP).
    pub idfn: usize,
}

#[derive(Default)]
struct ObjectState {
    frames: usize,
    tracked: usize,
    ever_tracked: bool,
    in_gap: bool,
}

fn ratio(num: f64, den: f64) -> f64 {
    // 0/0 → NaN like motmetrics; n/0 → inf
    num / den
}

/// Evaluates hypothesis tracks against ground-truth tracks at `iou_threshold` (motmetrics
/// `iou_matrix(max_iou = 1 − iou_threshold)` semantics: a pair may match when `1 − IoU ≤ 1 − iou_threshold`).
/// For trusted input (no limit on the work); untrusted input goes through [`evaluate_tracks_with`].
pub fn evaluate_tracks(gt: &[TrackBox], hyp: &[TrackBox], iou_threshold: f64) -> MotMetrics {
    match evaluate_tracks_with(gt, hyp, iou_threshold, &Limits::NONE) {
        Ok(m) => m,
        // unreachable: without limits the matching cannot fail
        Err(_) => evaluate_tracks_with(&[], &[], iou_threshold, &Limits::NONE)
            .unwrap_or_else(|_| unreachable!()),
    }
}

/// Components of a bipartite graph (`adj[a]` lists the columns of row `a`) with at most this many cells are
/// solved by the dense solver, larger ones by the sparse one.
const DENSE_CELLS: usize = 4096;

/// Minimum-cost matching of maximum cardinality over the pairs `adj[a] = [(b, cost)]` (rows `rows`, columns
/// `cols` of the frame, both ascending), one connected component at a time: a crowd frame costs what its
/// clusters of overlapping boxes cost, not rows × cols. `steps` is the work budget left.
fn assign_components(
    rows: &[usize],
    cols: &[usize],
    adj: &[Vec<(u32, f64)>],
    nh: usize,
    steps: &mut u64,
    dense_cells: usize,
) -> Result<Vec<(usize, usize)>, EvalError> {
    let mut col_slot = vec![usize::MAX; nh];
    for (k, &b) in cols.iter().enumerate() {
        col_slot[b] = k;
    }
    // union–find over rows (0..R) and columns (R..R+C)
    let nr = rows.len();
    let mut parent: Vec<usize> = (0..nr + cols.len()).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for (r, &a) in rows.iter().enumerate() {
        for &(b, _) in &adj[a] {
            let c = col_slot[b as usize];
            if c != usize::MAX {
                let (x, y) = (find(&mut parent, r), find(&mut parent, nr + c));
                if x != y {
                    parent[x] = y;
                }
            }
        }
    }
    let mut comps: std::collections::BTreeMap<usize, (Vec<usize>, Vec<usize>)> = Default::default();
    for r in 0..nr {
        let root = find(&mut parent, r);
        comps.entry(root).or_default().0.push(r);
    }
    for c in 0..cols.len() {
        let root = find(&mut parent, nr + c);
        comps.entry(root).or_default().1.push(c);
    }
    let mut out = Vec::new();
    for (crows, ccols) in comps.values() {
        if crows.is_empty() || ccols.is_empty() {
            continue;
        }
        let mut local = vec![usize::MAX; cols.len()];
        for (k, &c) in ccols.iter().enumerate() {
            local[c] = k;
        }
        let (h, w) = (crows.len(), ccols.len());
        let pairs = if h * w <= dense_cells {
            let mut sub = vec![None; h * w];
            for (i, &r) in crows.iter().enumerate() {
                for &(b, d) in &adj[rows[r]] {
                    let c = col_slot[b as usize];
                    if c != usize::MAX {
                        sub[i * w + local[c]] = Some(d);
                    }
                }
            }
            *steps = steps.saturating_sub((h * w) as u64);
            assign_partial(&sub, h, w)
        } else {
            let mut edges = Vec::new();
            for (i, &r) in crows.iter().enumerate() {
                for &(b, d) in &adj[rows[r]] {
                    let c = col_slot[b as usize];
                    if c != usize::MAX {
                        edges.push((i, local[c], d));
                    }
                }
            }
            let before = *steps;
            let a = sunlit_core::assign_sparse(h, w, &edges, before).map_err(|e| match e {
                sunlit_core::CoreError::Limit(l) => EvalError::Limit(l),
                other => EvalError::Spec {
                    field: "assignment",
                    reason: other.to_string(),
                },
            })?;
            // the sparse solver counts its own steps; charge the edges as a lower bound of them
            *steps = before.saturating_sub(edges.len() as u64);
            a.into_iter()
                .enumerate()
                .filter_map(|(i, c)| c.map(|c| (i, c)))
                .collect()
        };
        out.extend(
            pairs
                .into_iter()
                .map(|(i, k)| (rows[crows[i]], cols[ccols[k]])),
        );
    }
    out.sort_unstable();
    Ok(out)
}

/// The candidate pairs of one frame: for each object box, the hypotheses within `max_dist = 1 − IoU`
/// (ascending hypothesis index, with the distance).
fn gated_pairs(
    o: &[BBox],
    h: &[BBox],
    max_dist: f64,
    max_pairs: u64,
) -> Result<Vec<Vec<(u32, f64)>>, EvalError> {
    let keep = |a: &BBox, b: &BBox| {
        let d = 1.0 - a.iou(b);
        (!(d > max_dist || d.is_nan())).then_some(d)
    };
    if max_dist >= 1.0 {
        // a threshold of 0 lets boxes that do not overlap pair: every pair is a candidate
        let n = (o.len() as u64).saturating_mul(h.len() as u64);
        if n > max_pairs {
            return Err(EvalError::Limit(sunlit_core::LimitExceeded {
                limit: Limit::AssignmentSteps,
                amount: n,
                max: max_pairs,
            }));
        }
        return Ok(o
            .iter()
            .map(|a| {
                h.iter()
                    .enumerate()
                    .filter_map(|(j, b)| keep(a, b).map(|d| (j as u32, d)))
                    .collect()
            })
            .collect());
    }
    let near = crate::overlap::overlapping(o, h, max_pairs).map_err(EvalError::Limit)?;
    Ok(near
        .into_iter()
        .zip(o)
        .map(|(js, a)| {
            js.into_iter()
                .filter_map(|j| keep(a, &h[j as usize]).map(|d| (j, d)))
                .collect()
        })
        .collect())
}

/// The most candidate pairs one frame may hold: linear in its boxes (a crowd box overlaps tens of others), and
/// never more than the frame's assignment steps.
pub(crate) fn max_pairs(boxes: usize, limits: &Limits) -> u64 {
    ((boxes as u64).saturating_mul(1024) + (1 << 20)).min(limits.max_assignment_steps)
}

/// [`evaluate_tracks`] within `limits`: each frame's matching may take at most `limits.max_assignment_steps`
/// (a frame whose boxes all overlap one another is an error naming the frame, not a hang).
pub fn evaluate_tracks_with(
    gt: &[TrackBox],
    hyp: &[TrackBox],
    iou_threshold: f64,
    limits: &Limits,
) -> Result<MotMetrics, EvalError> {
    let max_dist = 1.0 - iou_threshold;
    let mut frames: BTreeMap<u64, (Vec<usize>, Vec<usize>)> = BTreeMap::new();
    for (i, b) in gt.iter().enumerate() {
        frames.entry(b.frame).or_default().0.push(i);
    }
    for (j, b) in hyp.iter().enumerate() {
        frames.entry(b.frame).or_default().1.push(j);
    }

    let mut last_hyp: HashMap<u64, u64> = HashMap::new();
    let mut objects: HashMap<u64, ObjectState> = HashMap::new();
    let mut obj_frames: HashMap<u64, usize> = HashMap::new();
    let mut hyp_frames: HashMap<u64, usize> = HashMap::new();
    let mut pair_hits: HashMap<(u64, u64), usize> = HashMap::new();
    let (mut matches, mut switches, mut misses, mut fps) = (0usize, 0usize, 0usize, 0usize);
    let mut dist_sum = 0.0f64;
    let mut fragmentations = 0usize;

    for (&frame_no, (oi, hi)) in &frames {
        let at_frame = |e: EvalError| match e {
            EvalError::Limit(l) => EvalError::FrameLimit {
                frame: frame_no,
                source: l,
            },
            other => other,
        };
        let (no, nh) = (oi.len(), hi.len());
        let ob: Vec<BBox> = oi.iter().map(|&i| gt[i].bbox).collect();
        let hb: Vec<BBox> = hi.iter().map(|&j| hyp[j].bbox).collect();
        let adj = gated_pairs(&ob, &hb, max_dist, max_pairs(no + nh, limits)).map_err(at_frame)?;
        let dist = |a: usize, b: usize| -> Option<f64> {
            adj[a]
                .binary_search_by_key(&(b as u32), |e| e.0)
                .ok()
                .map(|k| adj[a][k].1)
        };
        // Frames counted once per id even if an id repeats inside a frame (motmetrics counts unique frames).
        let mut seen_o: Vec<u64> = oi.iter().map(|&i| gt[i].id).collect();
        seen_o.sort_unstable();
        seen_o.dedup();
        for o in seen_o {
            *obj_frames.entry(o).or_default() += 1;
        }
        let mut seen_h: Vec<u64> = hi.iter().map(|&j| hyp[j].id).collect();
        seen_h.sort_unstable();
        seen_h.dedup();
        for h in seen_h {
            *hyp_frames.entry(h).or_default() += 1;
        }
        for (a, &i) in oi.iter().enumerate() {
            for &(b, _) in &adj[a] {
                *pair_hits
                    .entry((gt[i].id, hyp[hi[b as usize]].id))
                    .or_default() += 1;
            }
        }

        let mut o_done = vec![false; no];
        let mut h_done = vec![false; nh];
        if no > 0 && nh > 0 {
            // 1. carry established pairs forward: the first hypothesis box of the previous id still unused
            let mut by_id: HashMap<u64, Vec<usize>> = HashMap::new();
            for (b, &j) in hi.iter().enumerate() {
                by_id.entry(hyp[j].id).or_default().push(b);
            }
            for a in 0..no {
                let o = gt[oi[a]].id;
                let Some(&hprev) = last_hyp.get(&o) else {
                    continue;
                };
                let Some(b) = by_id
                    .get(&hprev)
                    .and_then(|v| v.iter().copied().find(|&b| !h_done[b]))
                else {
                    continue;
                };
                if let Some(d) = dist(a, b) {
                    o_done[a] = true;
                    h_done[b] = true;
                    matches += 1;
                    dist_sum += d;
                }
            }
            // 2. assign the rest
            let rows: Vec<usize> = (0..no).filter(|&a| !o_done[a]).collect();
            let cols: Vec<usize> = (0..nh).filter(|&b| !h_done[b]).collect();
            if !rows.is_empty() && !cols.is_empty() {
                let mut steps = limits.max_assignment_steps;
                for (a, b) in assign_components(&rows, &cols, &adj, nh, &mut steps, DENSE_CELLS)
                    .map_err(at_frame)?
                {
                    let Some(d) = dist(a, b) else { continue };
                    let (o, h) = (gt[oi[a]].id, hyp[hi[b]].id);
                    if last_hyp.get(&o).is_some_and(|&p| p != h) {
                        switches += 1;
                    } else {
                        matches += 1;
                    }
                    dist_sum += d;
                    last_hyp.insert(o, h);
                    o_done[a] = true;
                    h_done[b] = true;
                }
            }
        }
        for (a, &i) in oi.iter().enumerate() {
            let st = objects.entry(gt[i].id).or_default();
            st.frames += 1;
            if o_done[a] {
                st.tracked += 1;
                if st.in_gap {
                    // a tracked → missed transition inside the tracked span
                    fragmentations += 1;
                    st.in_gap = false;
                }
                st.ever_tracked = true;
            } else {
                misses += 1;
                // counted only when the object is tracked again: a gap at the end of the span is no fragment
                if st.ever_tracked {
                    st.in_gap = true;
                }
            }
        }
        fps += h_done.iter().filter(|d| !**d).count();
    }

    let (mut mt, mut pt, mut ml) = (0, 0, 0);
    for st in objects.values() {
        let r = st.tracked as f64 / st.frames as f64;
        if r >= 0.8 {
            mt += 1;
        } else if r >= 0.2 {
            pt += 1;
        } else {
            ml += 1;
        }
    }

    let tp_sum = identity_true_positives(&pair_hits, limits, DENSE_CELLS)?;
    let num_unique_objects = obj_frames.len();
    let sum_oc: usize = obj_frames.values().sum();
    let sum_hc: usize = hyp_frames.values().sum();
    let num_objects = gt.len();
    let num_predictions = hyp.len();
    let idfn = sum_oc.saturating_sub(tp_sum);
    let idfp = sum_hc.saturating_sub(tp_sum);
    let idtp = num_objects.saturating_sub(idfn);
    let num_detections = matches + switches;

    Ok(MotMetrics {
        mota: 1.0 - ratio((misses + switches + fps) as f64, num_objects as f64),
        motp: ratio(dist_sum, num_detections as f64),
        idf1: ratio(2.0 * idtp as f64, (num_objects + num_predictions) as f64),
        idp: ratio(idtp as f64, (idtp + idfp) as f64),
        idr: ratio(idtp as f64, (idtp + idfn) as f64),
        id_switches: switches,
        fragmentations,
        mostly_tracked: mt,
        partially_tracked: pt,
        mostly_lost: ml,
        num_objects,
        num_matches: matches,
        num_false_positives: fps,
        num_misses: misses,
        num_unique_objects,
        precision: ratio(num_detections as f64, (fps + num_detections) as f64),
        recall: ratio(num_detections as f64, num_objects as f64),
        num_detections,
        num_predictions,
        num_frames: frames.len(),
        idtp,
        idfp,
        idfn,
    })
}

/// The global identity assignment: the largest Σ `pair_hits` over one-to-one pairings of object and hypothesis ids.
/// Solved per connected component of the "ever overlapped" graph (ids that never overlap cannot gain from being
/// paired), so thousands of fragmented track ids stay cheap.
fn identity_true_positives(
    pair_hits: &HashMap<(u64, u64), usize>,
    limits: &Limits,
    dense_cells: usize,
) -> Result<usize, EvalError> {
    // union–find over object ids (even slots) and hypothesis ids (odd slots)
    let mut slot: HashMap<(bool, u64), usize> = HashMap::new();
    let mut parent: Vec<usize> = Vec::new();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let mut id_of = |key: (bool, u64), parent: &mut Vec<usize>| {
        *slot.entry(key).or_insert_with(|| {
            parent.push(parent.len());
            parent.len() - 1
        })
    };
    let mut edges = Vec::with_capacity(pair_hits.len());
    for (&(o, h), &n) in pair_hits {
        let a = id_of((false, o), &mut parent);
        let b = id_of((true, h), &mut parent);
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        if ra != rb {
            parent[ra] = rb;
        }
        edges.push((a, b, n));
    }
    let mut components: HashMap<usize, Vec<(usize, usize, usize)>> = HashMap::new();
    for &(a, b, n) in &edges {
        let r = find(&mut parent, a);
        components.entry(r).or_default().push((a, b, n));
    }
    let mut total = 0usize;
    for mut comp in components.into_values() {
        comp.sort_unstable();
        let mut rows: Vec<usize> = comp.iter().map(|e| e.0).collect();
        let mut cols: Vec<usize> = comp.iter().map(|e| e.1).collect();
        rows.sort_unstable();
        rows.dedup();
        cols.sort_unstable();
        cols.dedup();
        if rows.len() == 1 || cols.len() == 1 {
            total += comp.iter().map(|e| e.2).max().unwrap_or(0);
            continue;
        }
        if rows.len() * cols.len() <= dense_cells {
            let mut cost = vec![0.0f64; rows.len() * cols.len()];
            for &(a, b, n) in &comp {
                if let (Ok(r), Ok(c)) = (rows.binary_search(&a), cols.binary_search(&b)) {
                    cost[r * cols.len() + c] = -(n as f64);
                }
            }
            total += assign(&cost, rows.len(), cols.len())
                .iter()
                .map(|&(r, c)| (-cost[r * cols.len() + c]) as usize)
                .sum::<usize>();
            continue;
        }
        // A large component, sparsely: maximum weight is the cheapest full assignment when every row may also
        // take a private column of its own at the price of leaving it unpaired (costs shifted to be ≥ 0).
        // The smaller side gets the private columns, so few of its searches end unpaired.
        let top = comp.iter().map(|e| e.2).max().unwrap_or(0) as f64;
        let flip = rows.len() > cols.len();
        let (side, other) = if flip { (&cols, &rows) } else { (&rows, &cols) };
        let mut edges: Vec<(usize, usize, f64)> = comp
            .iter()
            .filter_map(|&(a, b, n)| {
                let (a, b) = if flip { (b, a) } else { (a, b) };
                let (r, c) = (side.binary_search(&a).ok()?, other.binary_search(&b).ok()?);
                Some((r, c, top - n as f64))
            })
            .collect();
        let nc = other.len();
        edges.extend((0..side.len()).map(|r| (r, nc + r, top)));
        let a = sunlit_core::assign_sparse(
            side.len(),
            nc + side.len(),
            &edges,
            limits.max_assignment_steps,
        )
        .map_err(|e| match e {
            sunlit_core::CoreError::Limit(l) => EvalError::Limit(l),
            other => EvalError::Spec {
                field: "identity assignment",
                reason: other.to_string(),
            },
        })?;
        for (r, c) in a.into_iter().enumerate() {
            if let Some(c) = c.filter(|&c| c < nc) {
                let (ra, cb) = if flip {
                    (other[c], side[r])
                } else {
                    (side[r], other[c])
                };
                if let Ok(k) = comp.binary_search_by(|e| (e.0, e.1).cmp(&(ra, cb))) {
                    total += comp[k].2;
                }
            }
        }
    }
    Ok(total)
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Rng(u64);
    impl Rng {
        fn unit(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The sparse path (large clusters) finds what the dense solver finds on the whole frame: the same number
    /// of pairs and the same total distance, for frames of one big cluster.
    #[test]
    fn sparse_clusters_match_the_dense_solution() {
        for seed in 1..6u64 {
            let mut r = Rng(seed * 7919);
            let n = 300;
            let o: Vec<BBox> = (0..n)
                .map(|_| BBox::new(r.unit() * 400.0, r.unit() * 200.0, 40.0, 100.0))
                .collect();
            let h: Vec<BBox> = (0..n - 40)
                .map(|_| BBox::new(r.unit() * 400.0, r.unit() * 200.0, 40.0, 100.0))
                .collect();
            let adj = gated_pairs(&o, &h, 0.5, u64::MAX).unwrap();
            let rows: Vec<usize> = (0..o.len()).collect();
            let cols: Vec<usize> = (0..h.len()).collect();
            let cost = |p: &[(usize, usize)]| -> f64 {
                p.iter()
                    .map(|&(a, b)| {
                        adj[a][adj[a].binary_search_by_key(&(b as u32), |e| e.0).unwrap()].1
                    })
                    .sum()
            };
            let mut steps = u64::MAX;
            let sparse = assign_components(&rows, &cols, &adj, h.len(), &mut steps, 0).unwrap();
            let dense =
                assign_components(&rows, &cols, &adj, h.len(), &mut steps, usize::MAX).unwrap();
            // one frame-wide dense matrix, as before clusters were split
            let mut full = vec![None; o.len() * h.len()];
            for (a, v) in adj.iter().enumerate() {
                for &(b, d) in v {
                    full[a * h.len() + b as usize] = Some(d);
                }
            }
            let whole = assign_partial(&full, o.len(), h.len());
            assert!(sparse.len() > 100, "{}", sparse.len());
            assert_eq!(sparse.len(), whole.len());
            assert_eq!(dense.len(), whole.len());
            assert!((cost(&sparse) - cost(&whole)).abs() < 1e-9);
            assert!((cost(&dense) - cost(&whole)).abs() < 1e-9);
        }
    }

    #[test]
    fn sparse_identity_assignment_matches_the_dense_one() {
        for seed in 1..6u64 {
            let mut r = Rng(seed * 104_729);
            let mut hits: HashMap<(u64, u64), usize> = HashMap::new();
            for _ in 0..900 {
                let o = (r.unit() * 80.0) as u64;
                let h = (r.unit() * 60.0) as u64;
                *hits.entry((o, h)).or_default() += 1 + (r.unit() * 3.0) as usize;
            }
            let sparse = identity_true_positives(&hits, &Limits::NONE, 0).unwrap();
            let dense = identity_true_positives(&hits, &Limits::NONE, usize::MAX).unwrap();
            assert!(sparse > 60);
            assert_eq!(sparse, dense);
        }
    }
}
