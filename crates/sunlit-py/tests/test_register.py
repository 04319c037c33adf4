"""sunlit.register / Registration / point_cloud beside cv2.rgbd.registerDepth on the same arrays."""

import cv2
import numpy as np
import pytest

import sunlit


def register_depth(calib, depth):
    register = cv2.rgbd.registerDepth if hasattr(cv2, "rgbd") else cv2.registerDepth
    return register(
        calib.k_depth, calib.k_color, calib.dist_color, calib.color_from_depth, depth, calib.color_size,
        depthDilation=False,
    )


@pytest.fixture(scope="module")
def azure(shared):
    """The real Azure Kinect frame; its calibration without depth distortion (registerDepth does not undistort
    depth, Sunlit does)."""
    d = shared / "azure-kinect"
    depth = cv2.imread(str(d / "depth_0.png"), cv2.IMREAD_UNCHANGED)
    assert depth.dtype == np.uint16
    color = np.ascontiguousarray(cv2.imread(str(d / "color_0.jpg"))[:, :, ::-1])
    c = sunlit.Calibration.load(d / "calibration.json", color_size=(1280, 720), depth_size=depth.shape[::-1])
    rt = c.color_from_depth
    flat = sunlit.Calibration.from_matrices(
        k_depth=c.k_depth, depth_size=c.depth_size, k_color=c.k_color, color_size=c.color_size,
        rotation=rt[:3, :3], translation=rt[:3, 3], dist_color=c.dist_color,
    )
    return c, flat, depth, color


def test_calibration_round_trips(azure):
    c, flat, depth, _ = azure
    assert c.depth_size == (depth.shape[1], depth.shape[0]) and c.color_size == (1280, 720)
    assert np.any(c.dist_color != 0) and np.all(flat.dist_depth == 0)
    np.testing.assert_array_equal(flat.k_color, c.k_color)
    np.testing.assert_allclose(flat.color_from_depth, c.color_from_depth)
    assert c.color_from_depth.shape == (4, 4) and list(c.color_from_depth[3]) == [0, 0, 0, 1]


def test_registration_equals_register_depth(azure):
    _, flat, depth, _ = azure
    ours = sunlit.register(depth, flat, upsample="none", occlusion="zbuffer")
    theirs = register_depth(flat, depth)
    assert ours.dtype == np.uint16 and ours.shape == theirs.shape == (720, 1280)
    same_valid = np.mean((ours > 0) == (theirs > 0))
    both = (ours > 0) & (theirs > 0)
    diff = np.abs(ours.astype(np.int32) - theirs.astype(np.int32))[both]
    # PARITY.md of sunlit-register: same valid set on >= 99.9 % of pixels, within 1 mm where both have depth
    assert same_valid >= 0.999, same_valid
    assert both.sum() > 100_000 and diff.max() <= 1


def test_upsampling_fills_the_colour_grid(azure):
    c, _, depth, color = azure
    reg = sunlit.Registration(c)
    sparse = sunlit.register(depth, c, upsample="none")
    dense = reg.depth_to_color(depth)
    guided = sunlit.Registration(c, upsample="joint-bilateral").depth_to_color(depth, color)
    assert (dense > 0).sum() > 2 * (sparse > 0).sum()
    assert (guided > 0).sum() >= (dense > 0).sum()
    np.testing.assert_array_equal(dense, sunlit.register(depth, c))


def test_point_clouds(azure):
    c, _, depth, color = azure
    xyz = sunlit.point_cloud(depth, c)
    assert xyz.dtype == np.float32 and xyz.shape == (int((depth > 0).sum()), 3)
    # z is the depth along the optical axis (mm -> m, depth shift applied)
    z = np.sort(depth[depth > 0].astype(np.float64) + c.depth_shift_mm) / 1000
    np.testing.assert_allclose(np.sort(xyz[:, 2]), z, rtol=1e-6)
    xyzrgb = sunlit.Registration(c).point_cloud(depth, color)
    assert xyzrgb.shape[1] == 6 and 0 < len(xyzrgb) <= len(xyz)
    assert xyzrgb[:, 3:].min() >= 0 and xyzrgb[:, 3:].max() <= 255
