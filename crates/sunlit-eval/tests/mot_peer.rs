//! CLEAR-MOT and IDF1 against py-motmetrics on generated sequences with switches, fragmentations and false positives.

use std::io::Write;
use std::process::{Command, Stdio};
use sunlit_core::BBox;
use sunlit_eval::mot::{evaluate_tracks, MotMetrics, TrackBox};

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

/// People walking through a 640x480 frame; the tracker jitters boxes, loses people for a few frames (fragments),
/// swaps identities of neighbours, starts new ids after losses, and adds clutter (false positives).
fn sequence(seed: u64, frames: u64, people: usize) -> (Vec<TrackBox>, Vec<TrackBox>) {
    let mut r = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let mut gt = Vec::new();
    let mut hyp = Vec::new();
    let mut next_hid = 100u64;
    struct P {
        x: f64,
        y: f64,
        vx: f64,
        w: f64,
        start: u64,
        end: u64,
        hid: u64,
        lost: u64,
    }
    let mut ps: Vec<P> = (0..people)
        .map(|k| {
            let start = 1 + (r.next() % (frames / 2));
            P {
                x: r.range(0.0, 560.0),
                y: r.range(100.0, 300.0),
                vx: r.range(-4.0, 4.0),
                w: r.range(30.0, 70.0),
                start,
                end: start + 5 + r.next() % frames,
                hid: 100 + k as u64,
                lost: 0,
            }
        })
        .collect();
    next_hid += people as u64;
    for f in 1..=frames {
        let mut present = Vec::new();
        for (k, p) in ps.iter_mut().enumerate() {
            p.x += p.vx;
            if f < p.start || f > p.end {
                continue;
            }
            let b = BBox::new(p.x, p.y, p.w, p.w * 2.0);
            gt.push(TrackBox {
                frame: f,
                id: k as u64 + 1,
                bbox: b,
            });
            present.push(k);
        }
        // identity swap between two present people
        if present.len() >= 2 && r.chance(0.04) {
            let (a, b) = (present[0], present[1]);
            let t = ps[a].hid;
            ps[a].hid = ps[b].hid;
            ps[b].hid = t;
        }
        for &k in &present {
            let p = &mut ps[k];
            if p.lost > 0 {
                p.lost -= 1;
                if p.lost == 0 && r.chance(0.5) {
                    p.hid = next_hid;
                    next_hid += 1;
                }
                continue;
            }
            if r.chance(0.05) {
                p.lost = 1 + r.next() % 4;
                continue;
            }
            let j = r.range(-0.15, 0.15) * p.w;
            let b = BBox::new(
                p.x + j,
                p.y + r.range(-0.1, 0.1) * p.w,
                p.w * r.range(0.8, 1.2),
                p.w * 2.0 * r.range(0.85, 1.15),
            );
            hyp.push(TrackBox {
                frame: f,
                id: p.hid,
                bbox: b,
            });
        }
        if r.chance(0.2) {
            // clutter, sometimes overlapping a person weakly
            let b = BBox::new(
                r.range(0.0, 600.0),
                r.range(0.0, 400.0),
                r.range(20.0, 60.0),
                r.range(40.0, 120.0),
            );
            hyp.push(TrackBox {
                frame: f,
                id: 900 + r.next() % 5,
                bbox: b,
            });
        }
    }
    (gt, hyp)
}

fn rows(v: &[TrackBox]) -> serde_json::Value {
    v.iter()
        .map(|b| serde_json::json!([b.frame, b.id, b.bbox.x, b.bbox.y, b.bbox.w, b.bbox.h]))
        .collect()
}

fn ours(m: &MotMetrics) -> Vec<(&'static str, f64)> {
    vec![
        ("mota", m.mota),
        ("motp", m.motp),
        ("idf1", m.idf1),
        ("idp", m.idp),
        ("idr", m.idr),
        ("num_switches", m.id_switches as f64),
        ("num_fragmentations", m.fragmentations as f64),
        ("mostly_tracked", m.mostly_tracked as f64),
        ("partially_tracked", m.partially_tracked as f64),
        ("mostly_lost", m.mostly_lost as f64),
        ("num_objects", m.num_objects as f64),
        ("num_matches", m.num_matches as f64),
        ("num_false_positives", m.num_false_positives as f64),
        ("num_misses", m.num_misses as f64),
        ("num_unique_objects", m.num_unique_objects as f64),
        ("precision", m.precision),
        ("recall", m.recall),
        ("num_detections", m.num_detections as f64),
        ("num_predictions", m.num_predictions as f64),
        ("num_frames", m.num_frames as f64),
        ("idtp", m.idtp as f64),
        ("idfp", m.idfp as f64),
        ("idfn", m.idfn as f64),
    ]
}

#[test]
fn clear_mot_and_idf1_equal_py_motmetrics() {
    let Some(py) = sunlit_testdata::peer_python(&["motmetrics"]) else {
        return;
    };
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/peers/motmetrics_peer.py"
    );
    let cases: Vec<(f64, u64, u64, usize)> = vec![
        (0.5, 1, 60, 4),
        (0.5, 2, 120, 8),
        (0.5, 3, 80, 12),
        (0.3, 4, 100, 6),
        (0.7, 5, 100, 6),
        (0.5, 6, 40, 1),
        (0.5, 7, 200, 10),
    ];
    for iou in [0.3, 0.5, 0.7] {
        let seqs: Vec<_> = cases
            .iter()
            .filter(|c| c.0 == iou)
            .map(|c| sequence(c.1, c.2, c.3))
            .collect();
        let req = serde_json::json!({
            "iou": iou,
            "sequences": seqs.iter().map(|(g, h)| serde_json::json!({"gt": rows(g), "hyp": rows(h)})).collect::<Vec<_>>(),
        });
        let mut child = Command::new(&py)
            .arg(script)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .expect("run motmetrics peer");
        child
            .stdin
            .take()
            .expect("stdin")
            .write_all(req.to_string().as_bytes())
            .expect("write");
        let out = child.wait_with_output().expect("peer output");
        assert!(out.status.success(), "peer failed");
        let peer: Vec<serde_json::Map<String, serde_json::Value>> =
            serde_json::from_slice(&out.stdout).expect("peer json");
        let mut switches = 0.0;
        let mut frags = 0.0;
        let mut fps = 0.0;
        for ((g, h), p) in seqs.iter().zip(&peer) {
            let m = evaluate_tracks(g, h, iou);
            for (k, v) in ours(&m) {
                let pv = p[k].as_f64().unwrap_or(f64::NAN);
                assert!(
                    (v - pv).abs() <= 1e-6 || (v.is_nan() && pv.is_nan()),
                    "iou {iou}: {k} ours {v} peer {pv}"
                );
            }
            switches += m.id_switches as f64;
            frags += m.fragmentations as f64;
            fps += m.num_false_positives as f64;
        }
        // The generated sequences must actually exercise what they claim to.
        assert!(
            switches > 0.0 && frags > 0.0 && fps > 0.0,
            "iou {iou}: {switches} {frags} {fps}"
        );
    }
}
