"""The README's Python example, run as it is written on a small sequence made here."""

import pathlib
import re
import shutil

import cv2
import numpy as np

README = pathlib.Path(__file__).resolve().parents[3] / "README.md"


def readme_example():
    text = README.read_text()
    section = text[text.index("## From Python"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_readme_example_runs(shared, tmp_path, monkeypatch, capsys):
    code = readme_example()
    assert len(code.strip().splitlines()) <= 12
    names = ["opencv-reference/basketball1.png", "opencv-reference/basketball2.png"]
    shutil.copy(shared / "opencv-samples/messi5.jpg", tmp_path / "people.jpg")
    (tmp_path / "seq/img1").mkdir(parents=True)
    (tmp_path / "seq/gt").mkdir()
    hog = cv2.HOGDescriptor()
    hog.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())
    gt, people = [], 0
    frames = [cv2.imread(str(shared / n)) for n in names]
    frames.append(np.ascontiguousarray(np.tile(frames[1], (2, 2, 1))))  # every frame needs a labelled person
    for k, img in enumerate(frames, start=1):
        cv2.imwrite(str(tmp_path / f"seq/img1/{k:06}.png"), img)
        # ground truth: OpenCV's windows, shrunk to the default model's person box (a stand-in for labels)
        for x, y, w, h in np.asarray(hog.detectMultiScale(img)[0]).reshape(-1, 4):
            gt.append(f"{k},{len(gt) + 1},{x + w / 8},{y + h / 8},{w * 3 / 4},{h * 3 / 4},1,1,1")
            people += 1
    (tmp_path / "seq/gt/gt.txt").write_text("\n".join(gt) + "\n")
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(compile(code, "README.md", "exec"), scope)
    report = scope["report"]
    overall = report["sets"][0]["overall"]
    assert report["num_frames"] == 3 and overall["tp"] + overall["fn"] == people > 0 and overall["tp"] > 0
    assert len((tmp_path / "detections.jsonl").read_text().splitlines()) == 3
    printed = capsys.readouterr().out
    assert "'tp'" in printed and scope["found"].lighting["condition"] in printed
