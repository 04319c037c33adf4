"""Fixtures: the shared data folder, the `sunlit` command, and the demo recording with `sunlit run`'s outputs.

Environment: SUNLIT_SHARED (default: ../shared beside the repository), SUNLIT_BIN (default: the newest
target/{release,debug}/sunlit). What is missing skips its tests with a note, and fails them under CI=true.
"""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def _missing(what):
    if os.environ.get("CI") == "true":
        pytest.fail(f"{what} is missing (required in CI)")
    pytest.skip(f"{what} is missing")


@pytest.fixture(scope="session")
def shared():
    p = pathlib.Path(os.environ.get("SUNLIT_SHARED", ROOT.parent / "shared"))
    if not (p / "data").is_dir():
        _missing(f"the shared data folder ({p})")
    return p / "data"


@pytest.fixture(scope="session")
def sunlit_bin():
    if "SUNLIT_BIN" in os.environ:
        return os.environ["SUNLIT_BIN"]
    found = [p for p in (ROOT / "target/release/sunlit", ROOT / "target/debug/sunlit") if p.exists()]
    if not found:
        _missing("the sunlit command (cargo build -p sunlit, or SUNLIT_BIN)")
    return str(max(found, key=lambda p: p.stat().st_mtime))


@pytest.fixture(scope="session")
def demo(tmp_path_factory, sunlit_bin):
    """The demo recording at 6 fps (78 depth/IR frames, 39 colour) and `sunlit run`'s outputs on it."""
    out = tmp_path_factory.mktemp("demo")
    subprocess.run(
        [sunlit_bin, "demo", "--generate-only", "--fps", "6", "--out", str(out)],
        check=True,
        capture_output=True,
    )
    rec = out / "recording"
    run = out / "run"
    subprocess.run(
        [sunlit_bin, "run", str(rec), "--out", str(run), "--draw-every", "0", "--quiet"],
        check=True,
        capture_output=True,
    )
    return {
        "recording": rec,
        "run": run,
        "frames": [json.loads(line) for line in (run / "detections.jsonl").read_text().splitlines()],
    }
