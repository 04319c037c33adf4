"""sunlit.Pipeline over sunlit.open_recording, against `sunlit run` on the same demo recording."""

import ast
import pathlib

import numpy as np
import pytest

import sunlit


def without_timings(frame):
    return {k: v for k, v in frame.items() if k != "timings_ms"}


@pytest.fixture(scope="module")
def python_run(demo):
    rec = sunlit.open_recording(demo["recording"])
    pipeline = sunlit.Pipeline(rec.calibration)
    frames = [pipeline.process_frame(f) for f in rec]
    return rec, pipeline, frames


def test_frames_equal_sunlit_run(demo, python_run):
    rec, pipeline, frames = python_run
    assert len(rec) == len(frames) == len(demo["frames"]) == pipeline.frames_processed
    assert rec.skipped == [] and rec.warnings == []
    for ours, theirs in zip(frames, demo["frames"]):
        assert without_timings(ours) == without_timings(theirs)
    assert sum(len(f["tracks"]) for f in frames) > 0, "the demo has people to track"


def test_tracks_equal_tracks_txt(demo, python_run):
    _, _, frames = python_run
    rows = [line.split(",") for line in (demo["run"] / "tracks.txt").read_text().splitlines()]
    ours = [(f["frame"], t) for f in frames for t in f["tracks"]]
    assert len(rows) == len(ours) > 0
    for row, (frame, t) in zip(rows, ours):
        assert (int(row[0]), int(row[1])) == (frame, t["id"])
        cam = t["camera_m"] or [-1.0, -1.0, -1.0]
        # tracks.txt prints the box with 2 decimals, the score with 4, the torso point with 3
        for printed, value, places in zip(row[2:], [*t["bbox"], t["score"], *cam], [2] * 4 + [4] + [3] * 3):
            assert abs(float(printed) - value) <= 0.5 * 10**-places + 1e-9, (row, t)


def test_arrays_in_equal_recording_frames(demo):
    rec = sunlit.open_recording(demo["recording"])
    a = sunlit.Pipeline(rec.calibration)
    b = sunlit.Pipeline(rec.calibration)
    for f in list(rec)[:6]:
        assert f.depth.dtype == np.uint16 and f.depth.shape == rec.calibration.depth_size[::-1]
        r = a.process(f.depth, f.ir, f.color, timestamp_ns=f.timestamp_ns)
        assert without_timings(r) == without_timings(b.process_frame(f))
        assert r["frame"] == f.index + 1


def test_ir_only_runs_follow_someone(demo):
    rec = sunlit.open_recording(demo["recording"], modality="ir")
    p = sunlit.Pipeline(rec.calibration, modality="ir", lighting="off")
    frames = [p.process_frame(f) for f in rec]
    assert {f["modality"] for f in frames} == {"ir"}
    # the IR detector, and depth detection (on whenever a frame has depth)
    assert all(d["modality"] in ("ir", "depth") for f in frames for d in f["detections"])
    follow = [f["follow"] for f in frames]
    assert {s["status"] for s in follow} <= {"following", "occluded", "lost", "searching"}
    assert any(s["status"] == "following" and s["track_id"] is not None for s in follow)


def test_missing_streams_are_warnings_not_errors(demo):
    rec = sunlit.open_recording(demo["recording"])
    p = sunlit.Pipeline(rec.calibration)
    f = next(iter(rec))
    r = p.process(None, f.ir, None, timestamp_ns=1)
    assert "no depth frame" in r["warnings"]
    small = np.zeros((10, 10), np.uint16)
    r = p.process(small, small, None, timestamp_ns=2)
    assert any("calibration says" in w for w in r["warnings"])


def test_stub_defaults_are_sunlits(demo):
    """The stub's Pipeline keywords list run_defaults() (the one home of the defaults is Rust's RunOptions)."""
    stub = pathlib.Path(sunlit.__file__).with_name("_sunlit.pyi")
    tree = ast.parse(stub.read_text())
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Pipeline")
    init = next(n for n in cls.body if isinstance(n, ast.FunctionDef) and n.name == "__init__")
    names = [a.arg for a in init.args.kwonlyargs]
    values = [ast.literal_eval(d) for d in init.args.kw_defaults]
    defaults = sunlit.run_defaults()
    assert dict(zip(names, values)) == defaults
