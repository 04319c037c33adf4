"""Sunlit: RGB-D people detection and tracking outdoors, on NumPy arrays.

OpenCV-compatible HOG detection (``Detector``), depth -> colour registration and point clouds (``Registration``,
``register``, ``point_cloud``), Sunlit's whole pipeline with tracking and a follow target (``Pipeline``),
recordings and ROS bags as arrays (``open_recording``) and scoring against ground truth (``sunlit.eval.score``).

Everything runs in Sunlit's Rust libraries with the GIL released; input arrays are read in place where the
library reads borrowed pixels (detection, descriptors). Bad input raises ``ValueError`` with Sunlit's message,
unreadable files ``OSError``.
"""

from . import eval
from ._sunlit import (
    Calibration,
    Detections,
    Detector,
    Frame,
    Pipeline,
    Recording,
    Registration,
    __version__,
    open_recording,
    point_cloud,
    register,
    run_defaults,
)

__all__ = [
    "Calibration",
    "Detections",
    "Detector",
    "Frame",
    "Pipeline",
    "Recording",
    "Registration",
    "__version__",
    "eval",
    "open_recording",
    "point_cloud",
    "register",
    "run_defaults",
]
