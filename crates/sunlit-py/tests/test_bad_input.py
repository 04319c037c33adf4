"""Bad arrays and options raise ValueError (unreadable files OSError) with Sunlit's message; nothing crashes."""

import numpy as np
import pytest

import sunlit

GOOD = np.zeros((200, 100, 3), np.uint8)


def bad_images():
    a = np.zeros((200, 200, 3), np.uint8)
    yield "float", a.astype(np.float32), "dtype"
    yield "nan", np.full((200, 100), np.nan), "dtype"
    yield "int16", a.astype(np.int16), "dtype"
    yield "4 channels", np.zeros((200, 100, 4), np.uint8), "shape"
    yield "1-D", np.zeros(300, np.uint8), "shape"
    yield "4-D", np.zeros((1, 200, 100, 3), np.uint8), "shape"
    yield "slice", a[:, ::2], "C-contiguous"
    yield "bgr view", a[:, :, ::-1], "C-contiguous"
    yield "transpose", np.zeros((100, 200), np.uint8).T, "C-contiguous"
    yield "list", [[0] * 100] * 200, "NumPy array"
    yield "too small", np.zeros((32, 32, 3), np.uint8), "smaller than|too small|window"
    yield "empty", np.zeros((0, 0), np.uint8), "empty|no pixels"


@pytest.mark.parametrize("what,image,message", list(bad_images()), ids=[b[0] for b in bad_images()])
def test_bad_images(what, image, message):
    d = sunlit.Detector()
    with pytest.raises(ValueError, match=message):
        d.detect(image)
    if what != "too small":
        with pytest.raises(ValueError):
            d.compute(image)


def test_bad_ir():
    d = sunlit.Detector()
    with pytest.raises(ValueError, match="dtype"):
        d.detect(np.zeros((200, 100), np.uint8), ir=True)
    with pytest.raises(ValueError, match="dtype"):
        d.detect(np.zeros((200, 100), ">u2"), ir=True)  # big-endian
    unaligned = np.frombuffer(bytes(200 * 100 * 2 + 1), np.uint8)[1:].view(np.uint16).reshape(200, 100)
    with pytest.raises(ValueError, match="aligned"):
        d.detect(unaligned, ir=True)
    with pytest.raises(ValueError, match="shape"):
        d.detect(np.zeros((200, 100, 3), np.uint16), ir=True)


def test_read_only_and_good_arrays_work():
    ro = GOOD.copy()
    ro.setflags(write=False)
    assert len(sunlit.Detector().detect(ro)) == 0
    assert len(sunlit.Detector().detect(np.zeros((200, 100), np.uint8))) == 0


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"hit_threshold": float("nan")}, "hit_threshold"),
        ({"scale": 0.5}, "scale"),
        ({"win_stride": (0, 8)}, "win_stride"),
        ({"upscale": 100.0}, "upscale"),
        ({"group": "kmeans"}, "grouping"),
        ({"group_threshold": 1.5}, "grouping"),
        ({"lighting": "bright"}, "bright"),
        ({"model": "no-such-model"}, "no-such-model"),
    ],
)
def test_bad_detector_options(kwargs, message):
    with pytest.raises((ValueError, OSError), match=message):
        sunlit.Detector(**kwargs)


def test_model_files(tmp_path):
    # a name that is neither a file nor a built-in model is a bad value
    with pytest.raises(ValueError, match="model.yml: no such model file"):
        sunlit.Detector(str(tmp_path / "model.yml"))
    (tmp_path / "dir.yml").mkdir()
    with pytest.raises(OSError, match="dir.yml"):
        sunlit.Detector(str(tmp_path / "dir.yml"))
    (tmp_path / "bad.yml").write_text("%YAML:1.0\nnot: a model\n")
    with pytest.raises(ValueError, match="bad.yml"):
        sunlit.Detector(str(tmp_path / "bad.yml"))


def calibration(**changes):
    args = dict(
        k_depth=[[365.0, 0, 256], [0, 365.0, 212], [0, 0, 1]], depth_size=(512, 424),
        k_color=[[1060.0, 0, 960], [0, 1060.0, 540], [0, 0, 1]], color_size=(1920, 1080),
        rotation=np.eye(3), translation=[-0.052, 0, 0],
    )
    args.update(changes)
    return sunlit.Calibration.from_matrices(**args)


@pytest.mark.parametrize(
    "changes,message",
    [
        ({"k_depth": [[np.nan, 0, 256], [0, 365.0, 212], [0, 0, 1]]}, "depth camera"),
        ({"k_color": [[1060.0, 2.0, 960], [0, 1060.0, 540], [0, 0, 1]]}, "skew"),
        ({"rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}, "color_from_depth"),
        ({"translation": [np.inf, 0, 0]}, "color_from_depth"),
        ({"dist_color": [0.1, 0.0, 0.0, 0.0, 0.0, 0.3]}, "distortion"),
        ({"depth_size": (0, 424)}, "depth camera"),
        ({"depth_shift_mm": np.nan}, "depth_shift_mm"),
    ],
)
def test_bad_calibrations(changes, message):
    with pytest.raises(ValueError, match=message):
        calibration(**changes)


def test_calibration_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.toml"):
        sunlit.Calibration.load(tmp_path / "nope.toml")
    bad = tmp_path / "calibration.toml"
    bad.write_text("[depth]\nfx = 'x'\n")
    with pytest.raises(ValueError, match="calibration.toml"):
        sunlit.Calibration.load(bad)
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no calibration here"):
        sunlit.Calibration.load(tmp_path / "empty")


def test_bad_registration_input():
    c = calibration()
    depth = np.full((424, 512), 2000, np.uint16)
    assert sunlit.register(depth, c).shape == (1080, 1920)
    with pytest.raises(ValueError, match="depth image"):
        sunlit.register(np.zeros((100, 100), np.uint16), c)
    with pytest.raises(ValueError, match="dtype"):
        sunlit.register(depth.astype(np.float32), c)
    with pytest.raises(ValueError, match="upsample"):
        sunlit.register(depth, c, upsample="cubic")
    with pytest.raises(ValueError, match="occlusion"):
        sunlit.register(depth, c, upsample="none", occlusion="paint")
    with pytest.raises(ValueError):
        sunlit.Registration(c, upsample="joint-bilateral").depth_to_color(depth)  # needs the colour guide
    with pytest.raises(ValueError, match="color"):
        sunlit.point_cloud(depth, c, color=np.zeros((10, 10, 3), np.uint8))
    with pytest.raises(ValueError, match="shape"):
        sunlit.point_cloud(depth, c, color=np.zeros((1080, 1920), np.uint8))


@pytest.mark.parametrize(
    "kwargs,message",
    [
        ({"modality": "rgb"}, "rgb"),
        ({"depth_rule": "median"}, "median"),
        ({"tolerance_ms": -1.0}, "tolerance_ms"),
        ({"min_height_m": 3.0}, "height"),
        ({"color_detect_size": (10, 10)}, "color_detect_size"),
        ({"hit_threshold": float("inf")}, "hit_threshold"),
        ({"lighting": "on"}, "on"),
    ],
)
def test_bad_pipeline_options(kwargs, message):
    with pytest.raises(ValueError, match=message):
        sunlit.Pipeline(calibration(), **kwargs)


def test_bad_pipeline_arrays():
    p = sunlit.Pipeline(calibration())
    with pytest.raises(ValueError, match="depth.*dtype"):
        p.process(np.zeros((424, 512), np.float32), timestamp_ns=0)
    with pytest.raises(ValueError, match="color.*shape"):
        p.process(None, None, np.zeros((1080, 1920), np.uint8), timestamp_ns=0)
    with pytest.raises(ValueError, match="C-contiguous"):
        p.process(np.zeros((424, 1024), np.uint16)[:, ::2], timestamp_ns=0)
    with pytest.raises(OverflowError):
        p.process(None, timestamp_ns=-1)
    assert p.frames_processed == 0


def test_recordings(tmp_path):
    with pytest.raises(OSError, match="nope"):
        sunlit.open_recording(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises((OSError, ValueError), match="empty"):
        sunlit.open_recording(tmp_path / "empty")
    with pytest.raises(ValueError, match="modality|ModalityChoice"):
        sunlit.open_recording(tmp_path, modality="sonar")
