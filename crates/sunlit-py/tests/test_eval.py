"""sunlit.eval.score against `sunlit eval`'s report.json on the same files."""

import json
import subprocess

import pytest

import sunlit


def sunlit_eval(sunlit_bin, out, *args):
    subprocess.run([sunlit_bin, "eval", *map(str, args), "--out", str(out)], check=True, capture_output=True)
    return json.loads((out / "report.json").read_text())


def test_report_equals_sunlit_eval(demo, sunlit_bin, tmp_path):
    gt = demo["recording"] / "gt_color.txt"
    tracks, dets = demo["run"] / "tracks.txt", demo["run"] / "detections.jsonl"
    report = sunlit.eval.score(gt, [tracks, dets], label=["tracks", "detections"], iou=0.4)
    assert report == sunlit_eval(
        sunlit_bin, tmp_path, "--gt", gt, "--pred", tracks, "--pred", dets, "--label", "tracks",
        "--label", "detections", "--iou", "0.4",
    )
    assert report["labels"] == ["tracks", "detections"]
    tracking = report["sets"][0]["tracking"]
    assert tracking is not None and -1 <= tracking["mota"] <= 1
    assert report["sets"][0]["overall"]["tp"] > 0


def test_one_file_and_options(demo, sunlit_bin, tmp_path):
    gt = str(demo["recording"] / "gt_color.txt")
    tracks = str(demo["run"] / "tracks.txt")
    report = sunlit.eval.score(gt, tracks, match="window", min_score=0.5)
    assert report == sunlit_eval(sunlit_bin, tmp_path, "--gt", gt, "--pred", tracks, "--match", "window",
                                 "--min-score", "0.5")
    assert report["labels"] == ["tracks"]  # the file's stem


def test_errors_name_the_file(demo, tmp_path):
    gt = demo["recording"] / "gt_color.txt"
    with pytest.raises(FileNotFoundError, match="nope.txt"):
        sunlit.eval.score(tmp_path / "nope.txt", demo["run"] / "tracks.txt")
    bad = tmp_path / "bad.txt"
    bad.write_text("1,1,0,0,10,-4\n")
    with pytest.raises(ValueError, match="bad.txt"):
        sunlit.eval.score(bad, demo["run"] / "tracks.txt")
    with pytest.raises(ValueError, match="iou"):
        sunlit.eval.score(gt, demo["run"] / "tracks.txt", iou=1.5)
    with pytest.raises(ValueError, match="labels"):
        sunlit.eval.score(gt, demo["run"] / "tracks.txt", label=["a", "b"])
    with pytest.raises(ValueError, match="match"):
        sunlit.eval.score(gt, demo["run"] / "tracks.txt", match="centre")
