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
use serde::Serialize;
use std::collections::{BTreeMap, HashMap};
use sunlit_core::BBox;

/// One box of a track (ground truth or hypothesis) in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackBox {
    pub frame: u64,
    pub id: u64,
    pub bbox: BBox,
}

/// CLEAR-MOT and identity metrics (motmetrics names and definitions).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotMetrics {
    pub mota: f64,
    /// Mean `1 − IoU` over matched pairs (0 is perfect).
    pub motp: f64,
    pub idf1: f64,
    pub idp: f64,
    pub idr: f64,
    pub id_switches: usize,
    pub fragmentations: usize,
    pub mostly_tracked: usize,
    pub partially_tracked: usize,
    pub mostly_lost: usize,
    /// Ground-truth boxes.
    pub num_objects: usize,
    /// `MATCH` events only; `num_detections` = matches + switches.
    pub num_matches: usize,
    pub num_false_positives: usize,
    pub num_misses: usize,
    pub num_unique_objects: usize,
    pub precision: f64,
    pub recall: f64,
    pub num_detections: usize,
    /// Hypothesis boxes.
    pub num_predictions: usize,
    pub num_frames: usize,
    pub idtp: usize,
    pub idfp: usize,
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
pub fn evaluate_tracks(gt: &[TrackBox], hyp: &[TrackBox], iou_threshold: f64) -> MotMetrics {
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

    let mut dist: Vec<Option<f64>> = Vec::new();
    for (oi, hi) in frames.values() {
        let (no, nh) = (oi.len(), hi.len());
        dist.clear();
        for &i in oi {
            for &j in hi {
                let d = 1.0 - gt[i].bbox.iou(&hyp[j].bbox);
                dist.push(if d > max_dist || d.is_nan() {
                    None
                } else {
                    Some(d)
                });
            }
        }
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
            for (b, &j) in hi.iter().enumerate() {
                if dist[a * nh + b].is_some() {
                    *pair_hits.entry((gt[i].id, hyp[j].id)).or_default() += 1;
                }
            }
        }

        let mut o_done = vec![false; no];
        let mut h_done = vec![false; nh];
        if no > 0 && nh > 0 {
            // 1. carry established pairs forward
            for a in 0..no {
                let o = gt[oi[a]].id;
                let Some(&hprev) = last_hyp.get(&o) else {
                    continue;
                };
                let Some(b) = (0..nh).find(|&b| !h_done[b] && hyp[hi[b]].id == hprev) else {
                    continue;
                };
                if let Some(d) = dist[a * nh + b] {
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
                let sub: Vec<Option<f64>> = rows
                    .iter()
                    .flat_map(|&a| cols.iter().map(move |&b| (a, b)))
                    .map(|(a, b)| dist[a * nh + b])
                    .collect();
                for (r, c) in assign_partial(&sub, rows.len(), cols.len()) {
                    let (a, b) = (rows[r], cols[c]);
                    let Some(d) = dist[a * nh + b] else { continue };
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

    let tp_sum = identity_true_positives(&pair_hits);
    let num_unique_objects = obj_frames.len();
    let sum_oc: usize = obj_frames.values().sum();
    let sum_hc: usize = hyp_frames.values().sum();
    let num_objects = gt.len();
    let num_predictions = hyp.len();
    let idfn = sum_oc.saturating_sub(tp_sum);
    let idfp = sum_hc.saturating_sub(tp_sum);
    let idtp = num_objects.saturating_sub(idfn);
    let num_detections = matches + switches;

    MotMetrics {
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
    }
}

/// The global identity assignment: the largest Σ `pair_hits` over one-to-one pairings of object and hypothesis ids.
/// Solved per connected component of the "ever overlapped" graph (ids that never overlap cannot gain from being
/// paired), so thousands of fragmented track ids stay cheap.
fn identity_true_positives(pair_hits: &HashMap<(u64, u64), usize>) -> usize {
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
    }
    total
}
