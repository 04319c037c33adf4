//! `sunlit node`: Sunlit as a ROS 2 node over DDS, without a ROS install (feature `ros2`).
//!
//! - `sunlit node run [--calib CAL]` ([`run`]): the camera topics as a frame stream
//!   (`sunlit_io::ros2::camera::CameraStream`: depth paired with IR and colour by the recordings' rule), the
//!   library's run loop over it, and Sunlit's outputs published by a sink ([`publish`]); counters in `--stats`
//!   ([`stats`]). Without `--calib` the rig calibration comes from the image topics' `camera_info` and `/tf_static`,
//!   built as a bag's is; frames before it is complete are skipped and counted.
//! - `sunlit node play RECORDING` ([`play`]): publishes a recording (folder or bag) as camera topics, like a live
//!   Kinect v2, with `CameraInfo` beside every image and the depth camera's pose on `/tf_static`.
//! - `sunlit node echo` ([`echo`]): subscribes to Sunlit's outputs and writes one JSON line per message.
//!
//! Topics (namespace `--namespace`, default `/sunlit`):
//!
//! | topic | type | content |
//! |---|---|---|
//! | `detections` | `vision_msgs/Detection2DArray` | kept person boxes; `bbox` in pixels of the image they were found in (IR detections: depth/IR image, `header.frame_id` its optical frame; colour: colour image), `results[0]` = `person` + score, pose = torso point when tracked |
//! | `people` | `geometry_msgs/PoseArray` | confirmed tracks' torso points in the ToF camera's optical frame (REP 103 optical: x right, y down, z forward) |
//! | `tracks/markers` | `visualization_msgs/MarkerArray` | a cylinder and an id label per track, for rviz |
//! | `follow/target` | `geometry_msgs/PointStamped` | the followed person in `sunlit_ground` (REP 103 body axes: origin on the ground under the ToF camera, x forward, y left, z up) |
//! | `follow/state` | `std_msgs/String` | JSON `{"stamp_ns", "status", "track_id", "people_in_view"}` |
//! | `registered/image_depth` | `sensor_msgs/Image` (`16UC1`, mm) | `--publish-registered-depth`: depth registered onto the colour camera at the detection size, colour optical frame; its `CameraInfo` on `registered/camera_info` |
//! | `cloud` | `sensor_msgs/PointCloud2` | `--publish-cloud`: measured depth pixels (every `--cloud-stride`th in x and y) as `x y z rgb` float32 (metres; rgb packed `0x00RRGGBB`), ToF optical frame, unorganised (height 1, dense); colour from the colour frame where it sees the point, else IR grey |
//!
//! Image topics ending in `/compressed` (or `/compressedDepth`) are `sensor_msgs/CompressedImage` (JPEG / PNG
//! colour, 16-bit PNG or compressedDepth depth and IR); `--compressed` appends `/compressed` to each image topic.
//!
//! Every output carries the input depth frame's `header.stamp`, so the latency of a message is its receive time
//! minus its stamp (camera clock = system clock on one machine). QoS: `sunlit_io::ros2::{camera_qos, output_qos}`.

mod echo;
mod play;
mod publish;
mod run;
mod stats;

use std::time::{SystemTime, UNIX_EPOCH};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub command: NodeCommand,
}

#[derive(clap::Subcommand, Debug)]
pub enum NodeCommand {
    /// Subscribe to camera topics, publish people.
    Run(run::RunArgs),
    /// Publish a recording (folder or bag) as camera topics.
    Play(play::PlayArgs),
    /// Print Sunlit's outputs as JSON lines.
    Echo(echo::EchoArgs),
}

/// Options of every `sunlit node` command.
#[derive(clap::Args, Debug, Clone)]
pub struct Common {
    /// DDS domain (ROS_DOMAIN_ID).
    #[arg(long, default_value_t = 0)]
    pub domain_id: u16,
    /// Namespace of Sunlit's outputs.
    #[arg(long, default_value = "/sunlit")]
    pub namespace: String,
    /// Network interfaces (names such as `lo`, or addresses) DDS announces itself and joins multicast on;
    /// repeat or separate with commas. Default: all, as ROS 2.
    #[arg(long, value_delimiter = ',')]
    pub interface: Vec<String>,
}

impl Common {
    /// The DDS participant of this program, on the chosen interfaces.
    fn node(&self, namespace: &str, name: &str) -> anyhow::Result<sunlit_io::ros2::Ros2Node> {
        Ok(sunlit_io::ros2::Ros2Node::on(
            namespace,
            name,
            self.domain_id,
            &sunlit_io::ros2::NetworkInterfaces::from_args(&self.interface),
        )?)
    }
}

/// Prints each refused match once (the transport reports each only once).
fn warn_matching(node: &mut sunlit_io::ros2::Ros2Node) -> Vec<sunlit_io::ros2::MatchProblem> {
    let problems = node.check_matching();
    for p in &problems {
        eprintln!("warning: {p}");
    }
    problems
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    match &args.command {
        NodeCommand::Run(a) => run::run_node(a),
        NodeCommand::Play(a) => play::play(a),
        NodeCommand::Echo(a) => echo::echo(a),
    }
}

/// The wall clock (ns since the Unix epoch).
fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

fn publish_err(e: impl std::fmt::Debug) -> anyhow::Error {
    anyhow::anyhow!("publish: {e:?}")
}

/// `t` under the namespace `ns`.
fn topic(ns: &str, t: &str) -> String {
    format!("{}/{t}", ns.trim_end_matches('/'))
}

#[cfg(test)]
mod tests {
    #[test]
    fn topics_join_their_namespace() {
        assert_eq!(super::topic("/sunlit", "people"), "/sunlit/people");
        assert_eq!(
            super::topic("/sunlit/", "follow/state"),
            "/sunlit/follow/state"
        );
        assert_eq!(super::topic("/", "cloud"), "/cloud");
    }
}
