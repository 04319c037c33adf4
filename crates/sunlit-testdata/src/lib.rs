//! Test support for Sunlit: where the shared data and the Python peers are.
//!
//! Tests that need `../shared` call [`shared`] with the path they need. On a developer's fresh clone
//! without it they are skipped with a message on stderr; in CI (`CI` set) or with
//! `SUNLIT_REQUIRE_SHARED=1` a missing path fails the test loudly, naming what is missing.
//! Peers work the same way with `SUNLIT_REQUIRE_PEERS=1` (set by `scripts/test.sh`).
#![allow(clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// The workspace root (two levels above this crate's manifest).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// The shared data folder: `$SUNLIT_SHARED`, else `../shared` beside the workspace root.
pub fn shared_root() -> PathBuf {
    match std::env::var_os("SUNLIT_SHARED") {
        Some(p) => PathBuf::from(p),
        None => workspace_root().join("..").join("shared"),
    }
}

fn required(var: &str) -> bool {
    std::env::var_os("CI").is_some_and(|v| !v.is_empty() && v != "false")
        || std::env::var(var).is_ok_and(|v| v == "1")
}

/// `shared/<rel>` if it exists. Missing: panics in CI (naming the path), else prints a skip note and returns `None`.
pub fn shared(rel: &str) -> Option<PathBuf> {
    let p = shared_root().join(rel);
    if p.exists() {
        return Some(p);
    }
    if required("SUNLIT_REQUIRE_SHARED") {
        panic!(
            "this test needs shared data `{rel}` at {} (set SUNLIT_SHARED to its folder)",
            p.display()
        );
    }
    eprintln!("SKIP: shared data `{rel}` not found at {}", p.display());
    None
}

/// The Python interpreter of the peers' venv (`$SUNLIT_PEERS_PYTHON`, else `.venv-peers/bin/python`),
/// checked to import `modules`. Missing: panics when `SUNLIT_REQUIRE_PEERS=1`, else a skip note and `None`.
pub fn peer_python(modules: &[&str]) -> Option<PathBuf> {
    let py = match std::env::var_os("SUNLIT_PEERS_PYTHON") {
        Some(p) => PathBuf::from(p),
        None => workspace_root()
            .join(".venv-peers")
            .join("bin")
            .join("python"),
    };
    let ok = py.exists()
        && Command::new(&py)
            .arg("-c")
            .arg(format!("import {}", modules.join(", ")))
            .output()
            .is_ok_and(|o| o.status.success());
    if ok {
        return Some(py);
    }
    if std::env::var("SUNLIT_REQUIRE_PEERS").is_ok_and(|v| v == "1") {
        panic!(
            "this test needs the Python peers {modules:?} at {} (run scripts/setup-peers.sh)",
            py.display()
        );
    }
    eprintln!(
        "SKIP: Python peers {modules:?} not found at {} (run scripts/setup-peers.sh)",
        py.display()
    );
    None
}

/// A fresh, empty temporary directory for a test (removed when dropped).
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> Self {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static N: AtomicUsize = AtomicUsize::new(0);
        let p = std::env::temp_dir().join(format!(
            "sunlit-test-{tag}-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::SeqCst)
        ));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("create temp dir");
        Self(p)
    }
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs a peer script (`python script args...`) and returns its stdout; panics with the script's stderr when it
/// fails, so a broken peer shows why.
pub fn run_peer(python: &Path, script: &Path, args: &[&dyn AsRef<std::ffi::OsStr>]) -> Vec<u8> {
    let out = Command::new(python)
        .arg(script)
        .args(args.iter().map(|a| a.as_ref()))
        .output()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", python.display()));
    assert!(
        out.status.success(),
        "{} failed: {}",
        script.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}
