//! The `sunlit` command. Each subcommand lives in `cmd/<name>.rs` with its own `Args` and `run`.

use clap::{Parser, Subcommand};

mod cmd;

/// RGB-D people detection and tracking that works outdoors: a ToF depth camera (Kinect v2, Azure Kinect) and a colour
/// camera, people found by HOG on infrared and colour, checked by depth, tracked in 3D, one of them followed.
///
/// Start with `sunlit demo` (the whole pipeline on a generated greenhouse recording); `sunlit run RECORDING` on your
/// own recording or ROS bag; `sunlit <command> --help` for each command.
#[derive(Parser)]
#[command(name = "sunlit", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    #[command(flatten)]
    limits: cmd::limits::LimitArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Run the whole pipeline on a generated sample recording.
    Demo(cmd::demo::Args),
    /// Register depth to colour (and colour to depth), upsample, write a point cloud.
    Register(cmd::register::Args),
    /// Detect people in images with HOG + linear SVM (OpenCV-compatible).
    Detect(cmd::detect::Args),
    /// Score detections or tracks against ground truth.
    Eval(cmd::eval::Args),
    /// Run detection, depth filter, tracking and the follow target on a recording.
    Run(cmd::run::Cli),
    /// Train a HOG + linear SVM detector with hard-negative mining.
    Train(cmd::train::Args),
    /// Score detector models on validation windows (DET curve, miss rate at 1e-4 FPPW).
    EvaluateModel(cmd::evaluate_model::Args),
    /// Convert between recording folders and ROS bags (ROS 2 MCAP, ROS 1 .bag).
    Convert(cmd::convert::Args),
    /// Record a live camera (or re-record a recording or bag) into a recording folder.
    Record(cmd::record::Args),
    /// ROS 2 node over DDS: subscribe to camera topics, publish people (feature `ros2`).
    #[cfg(feature = "ros2")]
    Node(cmd::node::Args),
    /// Calibrate cameras from board images: intrinsics, stereo (IR to colour), depth offset.
    Calibrate(cmd::calibrate::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    match cli.limits.resolve() {
        Ok(l) => sunlit_io::set_limits(l),
        Err(e) => {
            eprintln!("error: {e:#}");
            return std::process::ExitCode::FAILURE;
        }
    }
    if let Err(e) = sunlit_core::simd::env_cap() {
        eprintln!("error: {e}");
        return std::process::ExitCode::FAILURE;
    }
    let result = match &cli.command {
        Command::Demo(a) => cmd::demo::run(a),
        Command::Register(a) => cmd::register::run(a),
        Command::Detect(a) => cmd::detect::run(a),
        Command::Eval(a) => cmd::eval::run(a),
        Command::Run(a) => cmd::run::run(a),
        Command::Train(a) => cmd::train::run(a),
        Command::EvaluateModel(a) => cmd::evaluate_model::run(a),
        Command::Calibrate(a) => cmd::calibrate::run(a),
        Command::Convert(a) => cmd::convert::run(a),
        Command::Record(a) => cmd::record::run(a),
        #[cfg(feature = "ros2")]
        Command::Node(a) => cmd::node::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn command_line_is_consistent() {
        super::Cli::command().debug_assert();
    }
}
