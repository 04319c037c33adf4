//! Building the messages Sunlit publishes, from plain values (boxes in pixels, points in metres).

use super::msg::{
    BoundingBox2D, ColorRgba, Detection2D, Detection2DArray, Header, Marker, MarkerArray,
    ObjectHypothesis, ObjectHypothesisWithPose, Point, Point2D, PointStamped, Pose, Pose2D,
    PoseArray, PoseWithCovariance, Quaternion, Time,
};

impl Header {
    /// A header stamped `stamp_ns` in `frame_id`.
    pub fn at(stamp_ns: u64, frame_id: &str) -> Self {
        Self {
            stamp: Time::from_ns(stamp_ns),
            frame_id: frame_id.into(),
        }
    }
}

impl Point {
    /// `[x, y, z]` (m).
    pub fn of(p: [f64; 3]) -> Self {
        Self {
            x: p[0],
            y: p[1],
            z: p[2],
        }
    }
}

impl Pose {
    /// At `p` (m), unrotated.
    pub fn at(p: [f64; 3]) -> Self {
        Self {
            position: Point::of(p),
            ..Default::default()
        }
    }
}

/// One person box as [`Detection2DArray`] carries it.
#[derive(Debug, Clone, PartialEq)]
pub struct PersonBox<'a> {
    /// The optical frame of the image the box is in.
    pub frame_id: &'a str,
    /// `[x, y, w, h]` (pixels).
    pub bbox: [f64; 4],
    /// Detector score.
    pub score: f64,
    /// The track it belongs to.
    pub track_id: Option<u64>,
    /// The person's torso point (m), when tracked.
    pub position_m: Option<[f64; 3]>,
}

impl Detection2DArray {
    /// Person boxes of one frame (`results[0]` = `person` + score; pose = the torso point when known; `id` = the
    /// track id), the array in `frame_id`.
    pub fn people(stamp_ns: u64, frame_id: &str, boxes: &[PersonBox<'_>]) -> Self {
        let detections = boxes
            .iter()
            .map(|b| {
                let [x, y, w, h] = b.bbox;
                Detection2D {
                    header: Header::at(stamp_ns, b.frame_id),
                    results: vec![ObjectHypothesisWithPose {
                        hypothesis: ObjectHypothesis {
                            class_id: "person".into(),
                            score: b.score,
                        },
                        pose: PoseWithCovariance {
                            pose: b.position_m.map(Pose::at).unwrap_or_default(),
                            covariance: Default::default(),
                        },
                    }],
                    bbox: BoundingBox2D {
                        center: Pose2D {
                            position: Point2D {
                                x: x + w / 2.0,
                                y: y + h / 2.0,
                            },
                            theta: 0.0,
                        },
                        size_x: w,
                        size_y: h,
                    },
                    id: b.track_id.map(|i| i.to_string()).unwrap_or_default(),
                }
            })
            .collect();
        Self {
            header: Header::at(stamp_ns, frame_id),
            detections,
        }
    }
}

impl PoseArray {
    /// Unrotated poses at `points` (m) in `frame_id`.
    pub fn points(
        stamp_ns: u64,
        frame_id: &str,
        points: impl IntoIterator<Item = [f64; 3]>,
    ) -> Self {
        Self {
            header: Header::at(stamp_ns, frame_id),
            poses: points.into_iter().map(Pose::at).collect(),
        }
    }
}

/// A tracked person as [`MarkerArray::tracks`] draws it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackMark {
    /// Track id.
    pub id: u64,
    /// Torso point (m) in an optical frame (x right, y down, z forward).
    pub position_m: [f64; 3],
    /// Whether it is the follow target.
    pub target: bool,
}

impl MarkerArray {
    /// For rviz: a DELETEALL, then per track a 1.7 m cylinder standing along −y of the optical frame and an id
    /// label above it (the follow target cyan, others yellow).
    pub fn tracks(stamp_ns: u64, frame_id: &str, tracks: &[TrackMark]) -> Self {
        // cylinders stand along -y of the optical frame: rotate the marker's z axis onto -y (+90° about x)
        let upright = Quaternion {
            x: std::f64::consts::FRAC_1_SQRT_2,
            y: 0.0,
            z: 0.0,
            w: std::f64::consts::FRAC_1_SQRT_2,
        };
        let header = Header::at(stamp_ns, frame_id);
        let mut markers = vec![Marker {
            header: header.clone(),
            action: Marker::DELETEALL,
            ..Default::default()
        }];
        for t in tracks {
            let color = if t.target {
                ColorRgba {
                    r: 0.0,
                    g: 1.0,
                    b: 1.0,
                    a: 0.8,
                }
            } else {
                ColorRgba {
                    r: 1.0,
                    g: 1.0,
                    b: 0.0,
                    a: 0.6,
                }
            };
            let p = t.position_m;
            markers.push(Marker {
                header: header.clone(),
                ns: "sunlit_tracks".into(),
                id: t.id as i32,
                kind: Marker::CYLINDER,
                action: Marker::ADD,
                pose: Pose {
                    position: Point::of(p),
                    orientation: upright,
                },
                scale: Point {
                    x: 0.5,
                    y: 0.5,
                    z: 1.7,
                },
                color,
                ..Default::default()
            });
            markers.push(Marker {
                header: header.clone(),
                ns: "sunlit_track_ids".into(),
                id: t.id as i32,
                kind: Marker::TEXT_VIEW_FACING,
                action: Marker::ADD,
                pose: Pose::at([p[0], p[1] - 1.0, p[2]]),
                scale: Point {
                    x: 0.0,
                    y: 0.0,
                    z: 0.25,
                },
                color,
                text: format!("#{}", t.id),
                ..Default::default()
            });
        }
        Self { markers }
    }
}

/// The frame of [`PointStamped::on_ground`]: REP 103 body axes, origin on the ground under the ToF camera.
pub const GROUND_FRAME: &str = "sunlit_ground";

impl PointStamped {
    /// A ground position `[x, z]` (Sunlit's ground coordinates: x right, z forward) in [`GROUND_FRAME`]
    /// (x forward, y left, z up).
    pub fn on_ground(stamp_ns: u64, ground_m: [f64; 2]) -> Self {
        let [gx, gz] = ground_m;
        Self {
            header: Header::at(stamp_ns, GROUND_FRAME),
            point: Point {
                x: gz,
                y: -gx,
                z: 0.0,
            },
        }
    }
}
