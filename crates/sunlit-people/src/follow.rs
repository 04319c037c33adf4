//! The follow target: one person the robot follows, kept through occlusions and crossings.
//!
//! States and what they mean for a controller:
//! - `Searching`: no target. Nobody in view, or the previous target was lost for longer than `max_lost_s`. With
//!   [`FollowMode::Nearest`] the nearest confirmed, visible person (smallest ground distance to the camera; ties to
//!   the lowest track id) is locked as soon as one is in view; with [`FollowMode::Track`] only that track id is.
//! - `Following`: the target was seen this frame; position and velocity are the tracker's filtered estimate.
//! - `Occluded`: not seen for at most `max_occluded_s`; the published position is predicted at constant velocity.
//!   A controller may keep going.
//! - `Lost`: not seen for longer; the last known position is published, velocity is not. A controller should stop.
//!
//! Identity: the lock follows a track id while the tracker keeps it, but the target's torso histogram (learned while
//! it stands clear of others) overrules the id after a crossing: if the followed track now looks unlike the target
//! and another visible track near the target's predicted position looks like it, the lock moves there. A target whose
//! track ended is re-acquired by a visible track inside a gate around the prediction (growing with time) that passes
//! the appearance test (or, without histograms, is the only one in the gate) — but never by a track that was seen in
//! the same frame as the target (that is someone else, however alike their clothes). When the followed track stops
//! looking like the target while another track is within `swap_radius_m`, the lock holds its prediction (`Occluded`)
//! rather than follow a probable id swap.

use crate::error::check_range;
use crate::{ColorHistogram, PeopleError, Track, TrackStatus};
use serde::{Deserialize, Serialize};

/// Whom to lock on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FollowMode {
    /// The nearest person in view.
    #[default]
    Nearest,
    /// A given track id.
    Track(u64),
}

/// Follow-target options; validate with [`FollowSpec::new`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FollowOptions {
    /// Whom to lock on.
    pub mode: FollowMode,
    /// Unseen for up to this long: `Occluded` (seconds).
    pub max_occluded_s: f64,
    /// Unseen for up to this long: `Lost`; after it `Searching` (seconds).
    pub max_lost_s: f64,
    /// Re-acquisition gate radius at the moment of loss (metres) ...
    pub gate_m: f64,
    /// ... growing by this much per second unseen (metres/second), capped at `max_gate_m`.
    pub gate_growth_mps: f64,
    /// Largest re-acquisition gate radius, metres.
    pub max_gate_m: f64,
    /// Largest Bhattacharyya distance at which a track still looks like the target.
    pub appearance_threshold: f64,
    /// How much better (in Bhattacharyya distance) another track must look to take the lock over.
    pub switch_margin: f64,
    /// Share of a clear view's histogram blended into the target model.
    pub appearance_alpha: f64,
    /// A followed track that stops looking like the target is dropped (the target counts as occluded) when another
    /// confirmed track is within this radius — a likely id swap (metres).
    pub swap_radius_m: f64,
}

impl Default for FollowOptions {
    fn default() -> Self {
        Self {
            mode: FollowMode::Nearest,
            max_occluded_s: 2.0,
            max_lost_s: 10.0,
            gate_m: 0.8,
            gate_growth_mps: 1.0,
            max_gate_m: 4.0,
            appearance_threshold: 0.4,
            switch_margin: 0.15,
            appearance_alpha: 0.1,
            swap_radius_m: 1.5,
        }
    }
}

/// A validated follow configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct FollowSpec {
    o: FollowOptions,
}

impl FollowSpec {
    /// Checks every option's range (`max_lost_s` at least `max_occluded_s`, shares and distances in 0..=1) or
    /// fails with [`PeopleError::InvalidSpec`].
    pub fn new(o: FollowOptions) -> Result<Self, PeopleError> {
        check_range("max_occluded_s", o.max_occluded_s, 0.0, 3600.0)?;
        check_range("max_lost_s", o.max_lost_s, o.max_occluded_s, 36000.0)?;
        check_range("gate_m", o.gate_m, 0.0, 100.0)?;
        check_range("gate_growth_mps", o.gate_growth_mps, 0.0, 100.0)?;
        check_range("max_gate_m", o.max_gate_m, o.gate_m, 1000.0)?;
        check_range("appearance_threshold", o.appearance_threshold, 0.0, 1.0)?;
        check_range("switch_margin", o.switch_margin, 0.0, 1.0)?;
        check_range("appearance_alpha", o.appearance_alpha, 0.0, 1.0)?;
        check_range("swap_radius_m", o.swap_radius_m, 0.0, 100.0)?;
        Ok(Self { o })
    }
    /// The validated options.
    pub fn options(&self) -> &FollowOptions {
        &self.o
    }
}

/// The follow state machine's state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FollowStatus {
    /// The target was seen this frame.
    Following,
    /// Unseen for at most `max_occluded_s`; the position is predicted.
    Occluded,
    /// Unseen for longer, at most `max_lost_s`; the last known position stands.
    Lost,
    /// No target.
    Searching,
}

impl FollowStatus {
    /// The snake_case name written in outputs (`"following"`, ...).
    pub fn as_str(&self) -> &'static str {
        match self {
            FollowStatus::Following => "following",
            FollowStatus::Occluded => "occluded",
            FollowStatus::Lost => "lost",
            FollowStatus::Searching => "searching",
        }
    }
}

/// What a controller gets every frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FollowState {
    /// Time of the frame, nanoseconds.
    pub timestamp_ns: u64,
    /// The state machine's state.
    pub status: FollowStatus,
    /// Track id of the target (the latest one it was seen under).
    pub track_id: Option<u64>,
    /// Ground position `[x, z]` (metres): filtered, predicted or last known (see [`FollowStatus`]).
    pub position_m: Option<[f64; 2]>,
    /// Ground velocity (m/s), when following or occluded.
    pub velocity_mps: Option<[f64; 2]>,
    /// Bhattacharyya distance of the followed track's histogram to the target model, when both exist.
    pub appearance_distance: Option<f64>,
    /// Confirmed people seen this frame.
    pub people_in_view: usize,
}

const MAX_OTHERS: usize = 256;

#[derive(Debug, Clone)]
struct Target {
    track_id: u64,
    /// Tracks seen in the same frame as the target: other people, never re-acquired as the target (ids swapped by
    /// the tracker are handled by the appearance switch instead). Most recent last, bounded.
    others: Vec<u64>,
    model: Option<ColorHistogram>,
    position: [f64; 2],
    velocity: [f64; 2],
    last_seen_ns: u64,
}

/// The follow-target state machine.
///
/// ```
/// use sunlit_people::*;
/// use sunlit_core::BBox;
/// let mut tracker = Tracker::new(TrackerSpec::default());
/// let mut follow = FollowTarget::new(FollowSpec::default());
/// let mut state = follow.update(0, &[]);
/// assert_eq!(state.status, FollowStatus::Searching);
/// for k in 0..5u64 {
///     let obs = [Observation::at([0.0, 2.0], BBox::new(0.0, 0.0, 10.0, 30.0)),
///                Observation::at([1.0, 5.0], BBox::new(50.0, 0.0, 5.0, 15.0))];
///     let tracks = tracker.update(k * 100_000_000, &obs).unwrap();
///     state = follow.update(k * 100_000_000, tracks);
/// }
/// assert_eq!((state.status, state.track_id), (FollowStatus::Following, Some(1))); // the nearer one
/// ```
#[derive(Debug, Clone)]
pub struct FollowTarget {
    spec: FollowSpec,
    target: Option<Target>,
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

impl FollowTarget {
    /// A follower with no target yet (`Searching`).
    pub fn new(spec: FollowSpec) -> Self {
        Self { spec, target: None }
    }

    /// Drops the lock (the next update searches again).
    pub fn release(&mut self) {
        self.target = None;
    }

    /// Advances with the tracker's confirmed tracks of the frame at `timestamp_ns`.
    pub fn update(&mut self, timestamp_ns: u64, tracks: &[Track]) -> FollowState {
        let o = *self.spec.options();
        let visible: Vec<&Track> = tracks
            .iter()
            .filter(|t| t.status == TrackStatus::Confirmed && t.updated)
            .collect();
        let mut state = FollowState {
            timestamp_ns,
            status: FollowStatus::Searching,
            track_id: None,
            position_m: None,
            velocity_mps: None,
            appearance_distance: None,
            people_in_view: visible.len(),
        };
        if let Some(mut tg) = self.target.take() {
            let unseen_s = timestamp_ns.saturating_sub(tg.last_seen_ns) as f64 * 1e-9;
            let predicted = [
                tg.position[0] + tg.velocity[0] * unseen_s,
                tg.position[1] + tg.velocity[1] * unseen_s,
            ];
            let model = tg.model;
            let looks = |t: &Track| match (&model, &t.appearance) {
                (Some(m), Some(a)) => Some(m.bhattacharyya(a)),
                _ => None,
            };
            let own = visible.iter().copied().find(|t| t.id == tg.track_id);
            // Set when the target's own track no longer looks like the target while someone else is close: the
            // tracker has probably swapped ids in a crossing, so neither that track nor its position is trusted.
            let mut vetoed = false;
            let chosen: Option<&Track> = if let Some(t) = own {
                match looks(t) {
                    Some(d_own) if d_own > o.appearance_threshold => {
                        let better = visible
                            .iter()
                            .copied()
                            .filter(|c| {
                                c.id != t.id && dist(c.position_m, predicted) <= o.max_gate_m
                            })
                            .filter_map(|c| looks(c).map(|d| (d, c)))
                            .filter(|(d, _)| {
                                *d <= o.appearance_threshold && *d + o.switch_margin < d_own
                            })
                            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.id.cmp(&b.1.id)));
                        let crowded = tracks.iter().any(|c| {
                            c.id != t.id
                                && c.status == TrackStatus::Confirmed
                                && dist(c.position_m, t.position_m) <= o.swap_radius_m
                        });
                        match better {
                            Some((_, c)) => Some(c),
                            // Alone, a changed look is the light changing: keep the id.
                            None if !crowded => Some(t),
                            None => {
                                vetoed = true;
                                None
                            }
                        }
                    }
                    _ => Some(t),
                }
            } else {
                let gate = (o.gate_m + o.gate_growth_mps * unseen_s).min(o.max_gate_m);
                let in_gate: Vec<&Track> = visible
                    .iter()
                    .copied()
                    .filter(|c| dist(c.position_m, predicted) <= gate && !tg.others.contains(&c.id))
                    .collect();
                let with_app: Vec<(f64, &Track)> = in_gate
                    .iter()
                    .copied()
                    .filter_map(|c| looks(c).map(|d| (d, c)))
                    .filter(|(d, _)| *d <= o.appearance_threshold)
                    .collect();
                if model.is_some() {
                    with_app
                        .into_iter()
                        .min_by(|a, b| {
                            let ca = a.0 + dist(a.1.position_m, predicted) / gate.max(1e-9);
                            let cb = b.0 + dist(b.1.position_m, predicted) / gate.max(1e-9);
                            ca.total_cmp(&cb).then(a.1.id.cmp(&b.1.id))
                        })
                        .map(|(_, c)| c)
                } else if in_gate.len() == 1 {
                    in_gate.first().copied()
                } else {
                    None
                }
            };
            if let Some(t) = chosen {
                let appearance_distance = looks(t);
                let clear = visible
                    .iter()
                    .all(|c| c.id == t.id || c.bbox.intersection(&t.bbox) <= 0.0);
                if clear {
                    match (&mut tg.model, &t.appearance) {
                        (Some(m), Some(a)) => m.blend(a, o.appearance_alpha),
                        (None, Some(a)) => tg.model = Some(*a),
                        _ => {}
                    }
                }
                tg.track_id = t.id;
                tg.others.retain(|&id| id != t.id);
                for c in &visible {
                    if c.id != t.id && !tg.others.contains(&c.id) {
                        tg.others.push(c.id);
                    }
                }
                if tg.others.len() > MAX_OTHERS {
                    tg.others.drain(..tg.others.len() - MAX_OTHERS);
                }
                tg.position = t.position_m;
                tg.velocity = t.velocity_mps;
                tg.last_seen_ns = timestamp_ns;
                state.status = FollowStatus::Following;
                state.track_id = Some(t.id);
                state.position_m = Some(t.position_m);
                state.velocity_mps = Some(t.velocity_mps);
                state.appearance_distance = appearance_distance;
                self.target = Some(tg);
                return state;
            }
            if unseen_s <= o.max_occluded_s {
                // Prefer the tracker's own prediction while it still coasts the track.
                let coasting = tracks
                    .iter()
                    .find(|t| !vetoed && t.id == tg.track_id && t.status == TrackStatus::Confirmed);
                let (p, v) =
                    coasting.map_or((predicted, tg.velocity), |t| (t.position_m, t.velocity_mps));
                state.status = FollowStatus::Occluded;
                state.track_id = Some(tg.track_id);
                state.position_m = Some(p);
                state.velocity_mps = Some(v);
                self.target = Some(tg);
                return state;
            }
            if unseen_s <= o.max_lost_s {
                state.status = FollowStatus::Lost;
                state.track_id = Some(tg.track_id);
                state.position_m = Some(tg.position);
                self.target = Some(tg);
                return state;
            }
            self.target = None;
        }
        // Searching: lock by mode.
        let pick = match o.mode {
            FollowMode::Nearest => visible.iter().copied().min_by(|a, b| {
                dist(a.position_m, [0.0, 0.0])
                    .total_cmp(&dist(b.position_m, [0.0, 0.0]))
                    .then(a.id.cmp(&b.id))
            }),
            FollowMode::Track(id) => visible.iter().copied().find(|t| t.id == id),
        };
        if let Some(t) = pick {
            self.target = Some(Target {
                track_id: t.id,
                others: visible
                    .iter()
                    .filter(|c| c.id != t.id)
                    .map(|c| c.id)
                    .collect(),
                model: t.appearance,
                position: t.position_m,
                velocity: t.velocity_mps,
                last_seen_ns: timestamp_ns,
            });
            state.status = FollowStatus::Following;
            state.track_id = Some(t.id);
            state.position_m = Some(t.position_m);
            state.velocity_mps = Some(t.velocity_mps);
            state.appearance_distance = Some(0.0).filter(|_| t.appearance.is_some());
        }
        state
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sunlit_core::BBox;

    fn track(id: u64, x: f64, z: f64, rgb: [u8; 3], updated: bool) -> Track {
        Track {
            id,
            status: TrackStatus::Confirmed,
            position_m: [x, z],
            velocity_mps: [0.0, 0.0],
            covariance: [[0.0; 4]; 4],
            bbox: BBox::new(x * 100.0 + 500.0, 100.0, 40.0, 100.0),
            score: 1.0,
            camera_m: None,
            appearance: ColorHistogram::from_pixels(&[rgb]),
            updated,
            observation: None,
            hits: 5,
            misses: 0,
            first_seen_ns: 0,
            last_seen_ns: 0,
        }
    }
    const S: u64 = 1_000_000_000;
    const RED: [u8; 3] = [200, 20, 20];
    const BLUE: [u8; 3] = [20, 20, 200];

    #[test]
    fn states_through_occlusion_loss_and_search() {
        let mut f = FollowTarget::new(FollowSpec::default());
        assert_eq!(f.update(0, &[]).status, FollowStatus::Searching);
        let s = f.update(
            S,
            &[
                track(3, 0.0, 4.0, RED, true),
                track(2, 1.0, 2.0, BLUE, true),
            ],
        );
        assert_eq!(
            (s.status, s.track_id, s.people_in_view),
            (FollowStatus::Following, Some(2), 2)
        );
        let s = f.update(
            2 * S,
            &[
                track(3, 0.0, 4.0, RED, true),
                track(2, 1.0, 2.0, BLUE, false),
            ],
        );
        assert_eq!((s.status, s.track_id), (FollowStatus::Occluded, Some(2)));
        let s = f.update(5 * S, &[track(3, 0.0, 4.0, RED, true)]);
        assert_eq!(
            (s.status, s.position_m, s.velocity_mps),
            (FollowStatus::Lost, Some([1.0, 2.0]), None)
        );
        // Back after 6 s as a new track, far from where it was lost but looking the same: re-acquired.
        let s = f.update(
            7 * S,
            &[
                track(3, 0.0, 4.0, RED, true),
                track(9, 2.5, 3.0, BLUE, true),
            ],
        );
        assert_eq!((s.status, s.track_id), (FollowStatus::Following, Some(9)));
        // Gone for more than 10 s: searching, and the nearest person (the red one) is locked instead.
        let s = f.update(18 * S, &[track(3, 0.0, 4.0, RED, true)]);
        assert_eq!((s.status, s.track_id), (FollowStatus::Following, Some(3)));
    }

    #[test]
    fn appearance_overrules_swapped_ids() {
        let mut f = FollowTarget::new(
            FollowSpec::new(FollowOptions {
                mode: FollowMode::Track(1),
                ..Default::default()
            })
            .unwrap(),
        );
        assert_eq!(
            f.update(0, &[track(2, 0.5, 3.0, RED, true)]).status,
            FollowStatus::Searching
        );
        let s = f.update(
            S,
            &[
                track(1, 0.0, 3.0, BLUE, true),
                track(2, 0.5, 3.0, RED, true),
            ],
        );
        assert_eq!(s.track_id, Some(1));
        // The tracker swapped the ids in a crossing: id 1 is now red.
        let s = f.update(
            2 * S,
            &[
                track(1, 0.3, 3.0, RED, true),
                track(2, 0.2, 3.0, BLUE, true),
            ],
        );
        assert_eq!((s.status, s.track_id), (FollowStatus::Following, Some(2)));
        assert_eq!(s.appearance_distance, Some(0.0));
    }

    #[test]
    fn a_look_alike_seen_beside_the_target_is_not_taken_for_it() {
        let mut f = FollowTarget::new(FollowSpec::default());
        let s = f.update(
            S,
            &[track(1, 0.0, 3.0, RED, true), track(2, 0.6, 3.5, RED, true)],
        );
        assert_eq!(s.track_id, Some(1));
        // The target steps behind something; its red twin walks past where it was.
        let s = f.update(S + S / 5, &[track(2, 0.1, 3.0, RED, true)]);
        assert_eq!((s.status, s.track_id), (FollowStatus::Occluded, Some(1)));
        // A new red track there is accepted: it was never seen beside the target.
        let s = f.update(
            S + S / 2,
            &[track(2, 0.9, 3.5, RED, true), track(5, 0.1, 3.0, RED, true)],
        );
        assert_eq!((s.status, s.track_id), (FollowStatus::Following, Some(5)));
    }

    #[test]
    fn spec_checks() {
        assert!(FollowSpec::new(FollowOptions {
            max_lost_s: 1.0,
            ..Default::default()
        })
        .is_err());
        assert!(FollowSpec::new(FollowOptions {
            appearance_threshold: 2.0,
            ..Default::default()
        })
        .is_err());
    }
}
