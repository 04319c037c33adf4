//! Test support for Sunlit: where the shared data and the Python peers are.
//!
//! Tests that need `../shared` call [`shared`] with the path they need. On a developer's fresh clone
//! without it they are skipped with a message on stderr; in CI (`CI` set) or with
//! `SUNLIT_REQUIRE_SHARED=1` a missing path fails the test loudly, naming what is missing.
//! Peers work the same way: required in CI or with `SUNLIT_REQUIRE_PEERS=1`.
//!
//! A skipped test still shows as "ok" in cargo's report, so every skip is also appended to the file named by
//! `SUNLIT_SKIP_LOG` (`scripts/test.sh` sets it and prints the count and the list at the end).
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
    skip(&format!("shared data `{rel}` not found at {}", p.display()));
    None
}

/// Reports a skipped test: on stderr, and as a line of `$SUNLIT_SKIP_LOG` (test name: reason) when it is set.
pub fn skip(reason: &str) {
    let test = std::thread::current().name().unwrap_or("?").to_string();
    eprintln!("SKIP {test}: {reason}");
    if let Some(log) = std::env::var_os("SUNLIT_SKIP_LOG") {
        use std::io::Write;
        // the test binary, without cargo's hash: `peer_opencv-1a2b3c` → `peer_opencv`
        let binary = std::env::current_exe()
            .ok()
            .and_then(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
            .map(|s| match s.rsplit_once('-') {
                Some((name, _)) => name.to_string(),
                None => s,
            })
            .unwrap_or_default();
        if let Ok(mut f) = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(log)
        {
            let _ = writeln!(f, "{binary}::{test}: {reason}");
        }
    }
}

/// The Python interpreter of the peers' venv (`$SUNLIT_PEERS_PYTHON`, else `.venv-peers/bin/python`),
/// checked to import `modules`. Missing: panics in CI or when `SUNLIT_REQUIRE_PEERS=1`, else a skip note and
/// `None`.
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
    if required("SUNLIT_REQUIRE_PEERS") {
        panic!(
            "this test needs the Python peers {modules:?} at {} (run scripts/setup-peers.sh)",
            py.display()
        );
    }
    skip(&format!(
        "Python peers {modules:?} not found at {} (run scripts/setup-peers.sh)",
        py.display()
    ));
    None
}

/// A fresh, empty temporary directory for a test (removed when dropped).
pub struct TempDir(PathBuf);

impl TempDir {
    /// Creates `sunlit-test-{tag}-{pid}-{n}` in the system's temporary folder (emptied first if it exists);
    /// panics if it cannot be created.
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
    /// The folder's path.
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

/// Checks the seed files the cargo-fuzz targets start from (`FUZZ_DIR/seeds/<target>/<name>`, read by
/// `scripts/fuzz.sh`) against what the writers produce now: stale seeds would fuzz an old format. With
/// `SUNLIT_UPDATE_FUZZ_SEEDS=1` the files are (re)written instead.
pub fn check_fuzz_seeds(fuzz_dir: &Path, seeds: &[(&str, &str, Vec<u8>)]) {
    let update = std::env::var("SUNLIT_UPDATE_FUZZ_SEEDS").is_ok_and(|v| v == "1");
    for (target, name, bytes) in seeds {
        let p = fuzz_dir.join("seeds").join(target).join(name);
        if update {
            std::fs::create_dir_all(p.parent().expect("seed folder")).expect("create seed folder");
            std::fs::write(&p, bytes).expect("write seed");
            continue;
        }
        let have = std::fs::read(&p).unwrap_or_else(|e| {
            panic!(
                "fuzz seed {} missing ({e}); SUNLIT_UPDATE_FUZZ_SEEDS=1 writes it",
                p.display()
            )
        });
        assert!(
            have == *bytes,
            "fuzz seed {} is stale; SUNLIT_UPDATE_FUZZ_SEEDS=1 rewrites it",
            p.display()
        );
    }
}
