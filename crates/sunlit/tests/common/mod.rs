//! Shared by the CLI tests: running the binary and generating the demo recording.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `sunlit ARGS...` and returns its output.
pub fn sunlit(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sunlit"))
        .args(args)
        .output()
        .expect("run sunlit")
}

#[allow(dead_code)] // not every test binary generates a recording
/// Generates the demo recording at `fps` with a small colour image under `dir`; returns the recording folder.
pub fn generate(dir: &Path, fps: &str) -> PathBuf {
    let out = dir.join("demo");
    let o = sunlit(&[
        "demo",
        "--out",
        out.to_str().unwrap(),
        "--generate-only",
        "--fps",
        fps,
        "--color-size",
        "480x270",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out.join("recording")
}
