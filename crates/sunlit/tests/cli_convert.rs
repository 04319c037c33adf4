//! `sunlit convert` with hostile or careless input: outputs inside the input refused, paths leaving the recording
//! refused, skipped frames named (even with --quiet), Ctrl-C leaving nothing behind.

mod common;

use common::{generate, sunlit};
use std::path::Path;
use sunlit_testdata::TempDir;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn outputs_inside_the_input_and_paths_leaving_it_are_refused() {
    let tmp = TempDir::new("cli-convert-inside");
    let rec = generate(tmp.path(), "5");
    let before = names(&rec);
    for out in [rec.join("copy"), rec.join("x.mcap")] {
        let o = sunlit(&["convert", s(&rec), s(&out), "--quiet"]);
        assert!(!o.status.success());
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains("inside the input"), "{e}");
    }
    assert_eq!(names(&rec), before, "the input was written into");
    // a frames.csv row pointing outside the recording is not embedded into the bag
    let secret = tmp.path().join("secret.png");
    std::fs::write(&secret, b"not yours").unwrap();
    std::fs::write(
        rec.join("frames.csv"),
        "stream,timestamp_ns,file\ndepth,1,../secret.png\n",
    )
    .unwrap();
    let bag = tmp.path().join("out.mcap");
    let o = sunlit(&["convert", s(&rec), s(&bag), "--quiet"]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("frames.csv") && e.contains("leaves the recording"),
        "{e}"
    );
    assert!(!bag.exists());
}

#[test]
fn skipped_frames_are_named_even_when_quiet_and_the_folder_appears_whole() {
    let tmp = TempDir::new("cli-convert-skip");
    let rec = generate(tmp.path(), "5");
    let mut depth = names(&rec.join("depth"));
    let bad = depth.remove(1);
    std::fs::write(rec.join("depth").join(&bad), b"\x89PNG broken").unwrap();
    let out = tmp.path().join("copy");
    let o = sunlit(&["convert", s(&rec), s(&out), "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains(&bad), "the skipped frame is not named: {e}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("(1 skipped)"));
    assert_eq!(names(&out.join("depth")).len(), depth.len());
    // no staging folder beside it
    assert!(
        names(tmp.path()).iter().all(|n| !n.contains("partial")),
        "{:?}",
        names(tmp.path())
    );
}

#[cfg(unix)]
#[test]
fn ctrl_c_leaves_no_partial_output() {
    let tmp = TempDir::new("cli-convert-int");
    let rec = generate(tmp.path(), "5");
    // a long recording: one colour image listed 4,000 times under different timestamps
    let color = names(&rec.join("color")).remove(0);
    let mut csv = String::from("stream,timestamp_ns,file\n");
    for k in 0..4000u64 {
        csv.push_str(&format!(
            "color,{},color/{color}\n",
            1_000_000_000 + k * 33_000_000
        ));
    }
    std::fs::write(rec.join("frames.csv"), csv).unwrap();
    for out in [tmp.path().join("long.mcap"), tmp.path().join("long")] {
        let child = std::process::Command::new(env!("CARGO_BIN_EXE_sunlit"))
            .args(["convert", s(&rec), s(&out), "--quiet"])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // wait until it is writing, then interrupt it
        let started = std::time::Instant::now();
        let writing = |tmp: &Path| names(tmp).iter().any(|n| n.contains("partial"));
        while !writing(tmp.path()) {
            assert!(
                started.elapsed().as_secs() < 60,
                "convert never started writing"
            );
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        // SAFETY: kill() with a child's pid and SIGINT has no memory effects here.
        unsafe {
            libc::kill(child.id() as libc::pid_t, libc::SIGINT);
        }
        let o = child.wait_with_output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success(),
            "finished before the interrupt: the test needs a longer input"
        );
        assert!(e.contains("interrupted"), "{e}");
        assert!(!out.exists(), "{} left behind", out.display());
        assert!(
            !writing(tmp.path()),
            "partial output left: {:?}",
            names(tmp.path())
        );
    }
}
