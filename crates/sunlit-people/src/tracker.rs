//! Multi-person tracking on the ground plane: constant-velocity Kalman filters, Mahalanobis-gated Hungarian
//! assignment (confirmed tracks first, then tentative ones), birth after `min_hits` hits, death after
//! `max_coast_s` without a hit. No randomness and no hash maps: the same input gives the same tracks.

use crate::error::{check_range, input, spec};
use crate::ground::check_cov2;
use crate::{assign, ColorHistogram, PeopleError};
use serde::{Deserialize, Serialize};
use sunlit_camera::Vec3;
use sunlit_core::BBox;

/// One person measurement for the tracker.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Observation {
    /// Ground position `[x, z]` (metres, see [`crate::GroundPlane`]).
    pub ground_m: [f64; 2],
    /// Its covariance; `None` uses the spec's default measurement σ.
    pub ground_cov: Option<[[f64; 2]; 2]>,
    /// Image box, carried to the track for MOT output and drawing.
    pub bbox: BBox,
    /// Detector score (the IR detection's when IR saw the person), carried to the track.
    pub score: f64,
    /// Torso point in the camera frame, if known (carried to the track for MOT's X, Y, Z).
    pub camera_m: Option<Vec3>,
    /// Torso colour histogram, if a colour image is at hand.
    pub appearance: Option<ColorHistogram>,
}

impl Observation {
    /// The observation of a located person (its ground position and covariance, torso point, box and score);
    /// `None` when it has no ground position (no ground plane was given to [`crate::locate`]).
    pub fn from_person(
        person: &crate::Person3d,
        detection: &sunlit_core::Detection,
    ) -> Option<Self> {
        Some(Self {
            ground_m: person.ground_m?,
            ground_cov: person.ground_cov,
            bbox: detection.person,
            score: detection.score,
            camera_m: Some(person.camera_m),
            appearance: None,
        })
    }

    /// An observation at a ground position with an image box and nothing else.
    pub fn at(ground_m: [f64; 2], bbox: BBox) -> Self {
        Self {
            ground_m,
            ground_cov: None,
            bbox,
            score: 1.0,
            camera_m: None,
            appearance: None,
        }
    }
}

/// Tracker options (as read from a config file); validate with [`TrackerSpec::new`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackerOptions {
    /// White-noise acceleration σ of the constant-velocity model (m/s²). Walking people start, stop and turn at
    /// about 1–2 m/s²; 2 kept ids through turns in the simulation where 1 did not.
    pub accel_sigma: f64,
    /// Measurement σ when an observation has no covariance (metres).
    pub measurement_sigma_m: f64,
    /// Velocity σ of a new track (m/s).
    pub initial_speed_sigma: f64,
    /// Gate on the squared Mahalanobis distance (9.21 = 99% for 2 degrees of freedom).
    pub gate_chi2: f64,
    /// Added to the cost per unit of Bhattacharyya distance when both sides have a histogram (0 = position only).
    pub appearance_weight: f64,
    /// Pairs whose histograms are further apart than this (Bhattacharyya) are never assigned (1 = no gate).
    pub appearance_gate: f64,
    /// Hits before a track is confirmed and given an id.
    pub min_hits: u32,
    /// Misses a tentative track survives.
    pub tentative_max_misses: u32,
    /// Seconds a confirmed track coasts without a hit before it dies (keeps ids through short occlusions).
    pub max_coast_s: f64,
    /// Share of the new histogram blended into a track's appearance per hit.
    pub appearance_alpha: f64,
}

impl Default for TrackerOptions {
    fn default() -> Self {
        Self {
            accel_sigma: 2.0,
            measurement_sigma_m: 0.15,
            initial_speed_sigma: 1.5,
            gate_chi2: 9.21,
            appearance_weight: 4.0,
            appearance_gate: 0.6,
            min_hits: 3,
            tentative_max_misses: 1,
            max_coast_s: 3.0,
            appearance_alpha: 0.2,
        }
    }
}

/// A validated tracker configuration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct TrackerSpec {
    o: TrackerOptions,
}

impl TrackerSpec {
    /// Checks every option's range (`min_hits` ≥ 1) or fails with [`PeopleError::InvalidSpec`].
    pub fn new(o: TrackerOptions) -> Result<Self, PeopleError> {
        check_range("accel_sigma", o.accel_sigma, 1e-6, 100.0)?;
        check_range("measurement_sigma_m", o.measurement_sigma_m, 1e-6, 100.0)?;
        check_range("initial_speed_sigma", o.initial_speed_sigma, 1e-6, 100.0)?;
        check_range("gate_chi2", o.gate_chi2, 1e-6, 1e6)?;
        check_range("appearance_weight", o.appearance_weight, 0.0, 1e6)?;
        check_range("appearance_gate", o.appearance_gate, 0.0, 1.0)?;
        check_range("max_coast_s", o.max_coast_s, 0.0, 3600.0)?;
        check_range("appearance_alpha", o.appearance_alpha, 0.0, 1.0)?;
        if o.min_hits == 0 {
            return Err(spec("min_hits", "must be at least 1"));
        }
        Ok(Self { o })
    }
    /// The validated options.
    pub fn options(&self) -> &TrackerOptions {
        &self.o
    }
}

/// Whether a track has earned an id yet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackStatus {
    /// Fewer than `min_hits` hits so far; id 0, not reported.
    Tentative,
    /// Has an id and is reported.
    Confirmed,
}

/// A tracked person.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Track {
    /// Unique, increasing from 1, given at confirmation (0 while tentative).
    pub id: u64,
    /// Tentative or confirmed.
    pub status: TrackStatus,
    /// Ground position `[x, z]` (metres), filtered (predicted when not updated this frame).
    pub position_m: [f64; 2],
    /// Ground velocity (m/s).
    pub velocity_mps: [f64; 2],
    /// State covariance over `[x, z, vx, vz]`.
    pub covariance: [[f64; 4]; 4],
    /// Image box of the last observation.
    pub bbox: BBox,
    /// Score of the last observation.
    pub score: f64,
    /// Torso point of the last observation (camera frame), if it had one.
    pub camera_m: Option<Vec3>,
    /// Running torso histogram.
    pub appearance: Option<ColorHistogram>,
    /// True when an observation was assigned in the latest update.
    pub updated: bool,
    /// Index of that observation in the latest update's slice.
    pub observation: Option<usize>,
    /// Updates with an assigned observation, since birth.
    pub hits: u32,
    /// Consecutive updates without a hit.
    pub misses: u32,
    /// Time of the first observation, nanoseconds.
    pub first_seen_ns: u64,
    /// Time of the latest observation, nanoseconds.
    pub last_seen_ns: u64,
}

/// The tracker.
///
/// ```
/// use sunlit_people::{Observation, Tracker, TrackerSpec};
/// use sunlit_core::BBox;
/// let mut t = Tracker::new(TrackerSpec::default());
/// for k in 0..5u64 {
///     let x = 0.1 * k as f64; // walking right at 1 m/s, 10 frames/s
///     let tracks = t.update(k * 100_000_000, &[Observation::at([x, 3.0], BBox::new(0.0, 0.0, 10.0, 30.0))]).unwrap();
///     assert_eq!(tracks.len(), if k >= 2 { 1 } else { 0 }); // confirmed on the 3rd hit
/// }
/// let tr = &t.confirmed_tracks()[0];
/// assert_eq!(tr.id, 1);
/// assert!((tr.velocity_mps[0] - 1.0).abs() < 0.2);
/// ```
#[derive(Debug, Clone)]
pub struct Tracker {
    spec: TrackerSpec,
    tracks: Vec<Track>,
    confirmed: Vec<Track>,
    next_id: u64,
    last_ns: Option<u64>,
}

type M4 = [[f64; 4]; 4];

impl Tracker {
    /// A tracker with no tracks.
    pub fn new(spec: TrackerSpec) -> Self {
        Self {
            spec,
            tracks: Vec::new(),
            confirmed: Vec::new(),
            next_id: 1,
            last_ns: None,
        }
    }

    /// All live tracks, tentative ones included, in birth order.
    pub fn all_tracks(&self) -> &[Track] {
        &self.tracks
    }

    /// The confirmed tracks after the latest update (as returned by [`Tracker::update`]).
    pub fn confirmed_tracks(&self) -> &[Track] {
        &self.confirmed
    }

    /// Advances to `timestamp_ns` and assigns this frame's observations. Returns the confirmed tracks, coasting ones
    /// included (`updated == false`; for MOT output keep the `updated` ones). Errors for a timestamp before the
    /// previous one or a non-finite / non-positive-definite observation; the tracker is unchanged then.
    pub fn update(
        &mut self,
        timestamp_ns: u64,
        observations: &[Observation],
    ) -> Result<&[Track], PeopleError> {
        if let Some(prev) = self.last_ns {
            if timestamp_ns < prev {
                return Err(PeopleError::TimestampBackwards {
                    previous_ns: prev,
                    timestamp_ns,
                });
            }
        }
        let o = *self.spec.options();
        let default_r = [
            [o.measurement_sigma_m.powi(2), 0.0],
            [0.0, o.measurement_sigma_m.powi(2)],
        ];
        let mut rs = Vec::with_capacity(observations.len());
        for ob in observations {
            if !(ob.ground_m[0].is_finite() && ob.ground_m[1].is_finite()) {
                return Err(input(
                    "observation ground_m",
                    format!("{:?} is not finite", ob.ground_m),
                ));
            }
            let r = ob.ground_cov.unwrap_or(default_r);
            check_cov2("observation ground_cov", &r)?;
            rs.push(r);
        }
        let dt = self
            .last_ns
            .map_or(0.0, |p| (timestamp_ns - p) as f64 * 1e-9);
        self.last_ns = Some(timestamp_ns);

        for t in &mut self.tracks {
            predict(t, dt, o.accel_sigma);
            t.updated = false;
            t.observation = None;
        }
        // Stage 1: confirmed tracks take their observations first; stage 2: tentative tracks share the rest.
        let mut taken = vec![false; observations.len()];
        for stage in [TrackStatus::Confirmed, TrackStatus::Tentative] {
            let rows: Vec<usize> = (0..self.tracks.len())
                .filter(|&i| self.tracks[i].status == stage)
                .collect();
            let cols: Vec<usize> = (0..observations.len()).filter(|&j| !taken[j]).collect();
            if rows.is_empty() || cols.is_empty() {
                continue;
            }
            let mut costs = vec![f64::INFINITY; rows.len() * cols.len()];
            for (a, &i) in rows.iter().enumerate() {
                for (b, &j) in cols.iter().enumerate() {
                    costs[a * cols.len() + b] = cost(&self.tracks[i], &observations[j], &rs[j], &o);
                }
            }
            let pairs = assign(&costs, rows.len(), cols.len())?;
            for (a, p) in pairs.iter().enumerate() {
                if let Some(b) = *p {
                    let (i, j) = (rows[a], cols[b]);
                    taken[j] = true;
                    correct(
                        &mut self.tracks[i],
                        &observations[j],
                        &rs[j],
                        j,
                        timestamp_ns,
                        &o,
                    );
                }
            }
        }
        // Lifecycle.
        let next_id = &mut self.next_id;
        self.tracks.retain_mut(|t| {
            if t.updated {
                t.hits += 1;
                t.misses = 0;
                if t.status == TrackStatus::Tentative && t.hits >= o.min_hits {
                    t.status = TrackStatus::Confirmed;
                    t.id = *next_id;
                    *next_id += 1;
                }
                true
            } else {
                t.misses += 1;
                match t.status {
                    TrackStatus::Tentative => t.misses <= o.tentative_max_misses,
                    TrackStatus::Confirmed => {
                        (timestamp_ns - t.last_seen_ns) as f64 * 1e-9 <= o.max_coast_s
                    }
                }
            }
        });
        for (j, ob) in observations.iter().enumerate() {
            if !taken[j] {
                let mut t = birth(ob, &rs[j], j, timestamp_ns, &o);
                if o.min_hits <= 1 {
                    t.status = TrackStatus::Confirmed;
                    t.id = self.next_id;
                    self.next_id += 1;
                }
                self.tracks.push(t);
            }
        }
        self.confirmed = self
            .tracks
            .iter()
            .filter(|t| t.status == TrackStatus::Confirmed)
            .copied()
            .collect();
        Ok(&self.confirmed)
    }
}

fn birth(ob: &Observation, r: &[[f64; 2]; 2], j: usize, ns: u64, o: &TrackerOptions) -> Track {
    let v = o.initial_speed_sigma.powi(2);
    let mut p = [[0.0; 4]; 4];
    p[0][0] = r[0][0];
    p[0][1] = r[0][1];
    p[1][0] = r[1][0];
    p[1][1] = r[1][1];
    p[2][2] = v;
    p[3][3] = v;
    Track {
        id: 0,
        status: TrackStatus::Tentative,
        position_m: ob.ground_m,
        velocity_mps: [0.0, 0.0],
        covariance: p,
        bbox: ob.bbox,
        score: ob.score,
        camera_m: ob.camera_m,
        appearance: ob.appearance,
        updated: true,
        observation: Some(j),
        hits: 1,
        misses: 0,
        first_seen_ns: ns,
        last_seen_ns: ns,
    }
}

fn predict(t: &mut Track, dt: f64, accel_sigma: f64) {
    if dt <= 0.0 {
        return;
    }
    t.position_m[0] += dt * t.velocity_mps[0];
    t.position_m[1] += dt * t.velocity_mps[1];
    // P <- F P Fᵀ + Q, F = [I dt·I; 0 I], Q = σ² [dt⁴/4 dt³/2; dt³/2 dt²] per axis.
    let p = t.covariance;
    let mut f = [[0.0; 4]; 4];
    for (i, row) in f.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    f[0][2] = dt;
    f[1][3] = dt;
    let mut fp = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            fp[i][j] = (0..4).map(|k| f[i][k] * p[k][j]).sum();
        }
    }
    let mut n: M4 = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            n[i][j] = (0..4).map(|k| fp[i][k] * f[j][k]).sum();
        }
    }
    let s2 = accel_sigma * accel_sigma;
    let (q11, q12, q22) = (s2 * dt.powi(4) / 4.0, s2 * dt.powi(3) / 2.0, s2 * dt * dt);
    for a in 0..2 {
        n[a][a] += q11;
        n[a][a + 2] += q12;
        n[a + 2][a] += q12;
        n[a + 2][a + 2] += q22;
    }
    t.covariance = n;
}

/// Innovation `y`, its covariance `S` and `S⁻¹`.
type Innovation = ([f64; 2], [[f64; 2]; 2], [[f64; 2]; 2]);

/// The innovation of `ob` against `t` (None when `S` is singular).
fn innovation(t: &Track, ob: &Observation, r: &[[f64; 2]; 2]) -> Option<Innovation> {
    let p = &t.covariance;
    let y = [
        ob.ground_m[0] - t.position_m[0],
        ob.ground_m[1] - t.position_m[1],
    ];
    let s = [
        [p[0][0] + r[0][0], p[0][1] + r[0][1]],
        [p[1][0] + r[1][0], p[1][1] + r[1][1]],
    ];
    let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
    if !det.is_finite() || det <= 0.0 {
        return None;
    }
    let si = [
        [s[1][1] / det, -s[0][1] / det],
        [-s[1][0] / det, s[0][0] / det],
    ];
    Some((y, s, si))
}

fn cost(t: &Track, ob: &Observation, r: &[[f64; 2]; 2], o: &TrackerOptions) -> f64 {
    let Some((y, s, si)) = innovation(t, ob, r) else {
        return f64::INFINITY;
    };
    let d2 =
        y[0] * (si[0][0] * y[0] + si[0][1] * y[1]) + y[1] * (si[1][0] * y[0] + si[1][1] * y[1]);
    if d2.is_nan() || d2 > o.gate_chi2 {
        return f64::INFINITY;
    }
    // Negative log-likelihood (up to a constant): a tight track wins a tie against a vague one.
    let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
    let app = match (&t.appearance, &ob.appearance) {
        (Some(a), Some(b)) => {
            let d = a.bhattacharyya(b);
            if d > o.appearance_gate {
                return f64::INFINITY;
            }
            o.appearance_weight * d
        }
        _ => 0.0,
    };
    d2 + det.ln() + app
}

fn correct(
    t: &mut Track,
    ob: &Observation,
    r: &[[f64; 2]; 2],
    j: usize,
    ns: u64,
    o: &TrackerOptions,
) {
    let Some((y, _, si)) = innovation(t, ob, r) else {
        return;
    };
    let p = t.covariance;
    // K = P Hᵀ S⁻¹ (4x2); H picks the position.
    let mut k = [[0.0; 2]; 4];
    for (i, row) in k.iter_mut().enumerate() {
        for (c, kv) in row.iter_mut().enumerate() {
            *kv = p[i][0] * si[0][c] + p[i][1] * si[1][c];
        }
    }
    let dx: [f64; 4] = [0, 1, 2, 3].map(|i| k[i][0] * y[0] + k[i][1] * y[1]);
    t.position_m[0] += dx[0];
    t.position_m[1] += dx[1];
    t.velocity_mps[0] += dx[2];
    t.velocity_mps[1] += dx[3];
    // P <- (I − K H) P, then symmetrised.
    let mut n = p;
    for i in 0..4 {
        for jj in 0..4 {
            n[i][jj] = p[i][jj] - (k[i][0] * p[0][jj] + k[i][1] * p[1][jj]);
        }
    }
    for i in 0..4 {
        for jj in i + 1..4 {
            let m = 0.5 * (n[i][jj] + n[jj][i]);
            n[i][jj] = m;
            n[jj][i] = m;
        }
    }
    t.covariance = n;
    t.bbox = ob.bbox;
    t.score = ob.score;
    t.camera_m = ob.camera_m;
    match (&mut t.appearance, &ob.appearance) {
        (Some(a), Some(b)) => a.blend(b, o.appearance_alpha),
        (None, Some(b)) => t.appearance = Some(*b),
        _ => {}
    }
    t.updated = true;
    t.observation = Some(j);
    t.last_seen_ns = ns;
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS100: u64 = 100_000_000;

    fn ob(x: f64, z: f64) -> Observation {
        Observation::at([x, z], BBox::new(x * 100.0, 0.0, 10.0, 30.0))
    }

    #[test]
    fn keeps_id_through_a_short_occlusion_and_dies_after() {
        let mut t = Tracker::new(TrackerSpec::default());
        let mut ids = Vec::new();
        for k in 0..60u64 {
            let x = 0.1 * k as f64;
            let obs = if (10..18).contains(&k) || k >= 23 {
                vec![]
            } else {
                vec![ob(x, 4.0)]
            };
            let tr = t.update(k * MS100, &obs).unwrap();
            ids.push(tr.iter().map(|t| t.id).collect::<Vec<_>>());
        }
        assert_eq!(ids[9], vec![1]);
        assert_eq!(ids[15], vec![1]); // coasting through the 0.8 s gap
        assert_eq!(ids[20], vec![1]); // re-found after it
        assert_eq!(ids[22], vec![1]);
        assert_eq!(ids[50], vec![1]); // still coasting 2.8 s after the last hit
        assert_eq!(ids[59], Vec::<u64>::new()); // died 3 s after it
        assert_eq!(t.all_tracks().len(), 0);
    }

    #[test]
    fn two_walkers_keep_their_ids() {
        let mut t = Tracker::new(TrackerSpec::default());
        for k in 0..30u64 {
            let s = 0.1 * k as f64;
            t.update(k * MS100, &[ob(-1.5 + s, 3.0), ob(1.5 - s, 5.0)])
                .unwrap();
        }
        let tr = t.confirmed_tracks();
        assert_eq!(tr.len(), 2);
        let a = tr.iter().find(|t| t.id == 1).unwrap();
        assert!(
            (a.position_m[1] - 3.0).abs() < 0.05 && (a.velocity_mps[0] - 1.0).abs() < 0.1,
            "{a:?}"
        );
    }

    #[test]
    fn errors_leave_state_alone() {
        let mut t = Tracker::new(TrackerSpec::default());
        t.update(5 * MS100, &[ob(0.0, 2.0)]).unwrap();
        assert!(matches!(
            t.update(MS100, &[]),
            Err(PeopleError::TimestampBackwards { .. })
        ));
        assert!(t.update(6 * MS100, &[ob(f64::NAN, 2.0)]).is_err());
        let bad = Observation {
            ground_cov: Some([[0.0, 0.0], [0.0, 1.0]]),
            ..ob(0.0, 2.0)
        };
        assert!(t.update(6 * MS100, &[bad]).is_err());
        assert_eq!(t.all_tracks()[0].hits, 1);
        assert!(TrackerSpec::new(TrackerOptions {
            min_hits: 0,
            ..Default::default()
        })
        .is_err());
        assert!(TrackerSpec::new(TrackerOptions {
            gate_chi2: f64::NAN,
            ..Default::default()
        })
        .is_err());
    }
}
