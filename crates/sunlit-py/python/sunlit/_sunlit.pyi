"""Type stubs of Sunlit's native module (``sunlit._sunlit``); the package re-exports everything here."""

from os import PathLike
from typing import Any, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Path = Union[str, "PathLike[str]"]
_Size = Tuple[int, int]

class Detections:
    """What ``Detector.detect`` found in one image."""

    boxes: npt.NDArray[np.float64]
    """(N, 4) person boxes [x, y, w, h] in input pixels."""
    windows: npt.NDArray[np.float64]
    """(N, 4) detector windows [x, y, w, h] (the person box lies inside)."""
    scores: npt.NDArray[np.float64]
    """(N,) SVM scores."""
    lighting: dict[str, Any]
    """The image's lighting analysis: mean_luminance, exposure_ev, p01/p50/p99, noise_sigma, noise_floor,
    clipped_share, crushed_share, glare_share, glare_regions, width, height, samples, condition ("dark",
    "normal", "glare", "overexposed") and applied (the adaptive measures that ran)."""
    def __len__(self) -> int: ...

class Detector:
    """A HOG people detector: OpenCV's ``HOGDescriptor.detectMultiScale`` (lighting="off"), or Sunlit's
    lighting-adaptive detector (lighting="auto")."""

    def __init__(
        self,
        model: str = "opencv-default",
        lighting: str = "off",
        *,
        hit_threshold: float = 0.0,
        scale: float = 1.05,
        win_stride: _Size = (8, 8),
        padding: _Size = (0, 0),
        upscale: float = 1.0,
        group: str = "opencv",
        group_threshold: Optional[float] = None,
        max_levels: int = 64,
    ) -> None:
        """model: "opencv-default", "opencv-daimler" or a model file (.json, .yml/.yaml/.xml, .txt).
        group: "opencv" (groupRectangles), "meanshift", "nms" or "none"; group_threshold its parameter
        (None: 2, 2, IoU 0.5). ValueError for a bad option, OSError for an unreadable model file."""
    def detect(self, image: npt.NDArray[Any], *, ir: bool = False) -> Detections:
        """People in a uint8 (H, W, 3) RGB or (H, W) grey image, or with ir=True a uint16 (H, W) infrared image.
        The array must be C-contiguous (it is read in place); ValueError otherwise."""
    def compute(self, image: npt.NDArray[np.uint8]) -> npt.NDArray[np.float32]:
        """HOG descriptors of every window (stride = cell size, no padding), shape (windows, descriptor_len);
        ``.ravel()`` equals OpenCV's ``HOGDescriptor.compute(image)``."""
    @property
    def model(self) -> str: ...
    @property
    def lighting(self) -> str: ...
    @property
    def window(self) -> _Size:
        """The detector window (width, height)."""
    @property
    def descriptor_len(self) -> int: ...

class Calibration:
    """An RGB-D rig: depth (ToF) and colour cameras, color_from_depth (metres) and the depth shift (mm)."""

    @staticmethod
    def load(
        path: _Path, *, color_size: Optional[_Size] = None, depth_size: Optional[_Size] = None
    ) -> Calibration:
        """iai_kinect2 folder, Sunlit calibration.toml, or Azure Kinect calibration.json (needs both sizes)."""
    @staticmethod
    def from_matrices(
        *,
        k_depth: Sequence[Sequence[float]],
        depth_size: _Size,
        k_color: Sequence[Sequence[float]],
        color_size: _Size,
        rotation: Sequence[Sequence[float]],
        translation: Sequence[float],
        dist_depth: Optional[Sequence[float]] = None,
        dist_color: Optional[Sequence[float]] = None,
        depth_shift_mm: float = 0.0,
    ) -> Calibration:
        """OpenCV camera matrices (3x3), sizes (width, height), distortion (k1, k2, p1, p2[, k3]) and
        color_from_depth as rotation (3x3) and translation (m): p_color = R p_depth + t."""
    @property
    def k_depth(self) -> npt.NDArray[np.float64]: ...
    @property
    def k_color(self) -> npt.NDArray[np.float64]: ...
    @property
    def dist_depth(self) -> npt.NDArray[np.float64]: ...
    @property
    def dist_color(self) -> npt.NDArray[np.float64]: ...
    @property
    def color_from_depth(self) -> npt.NDArray[np.float64]:
        """4x4 [R t; 0 1] in metres (OpenCV's ``Rt``)."""
    @property
    def depth_size(self) -> _Size: ...
    @property
    def color_size(self) -> _Size: ...
    @property
    def depth_shift_mm(self) -> float: ...

class Registration:
    """Depth -> colour registration for one rig (build once, apply per frame)."""

    def __init__(
        self, calib: Calibration, *, upsample: str = "bilinear", occlusion: str = "footprint"
    ) -> None:
        """upsample: "none" (OpenCV's registerDepth), "nearest", "bilinear", "joint-bilateral" (needs color).
        occlusion (upsample="none"): "footprint" or "zbuffer" (OpenCV's)."""
    def depth_to_color(
        self, depth_mm: npt.NDArray[np.uint16], color: Optional[npt.NDArray[np.uint8]] = None
    ) -> npt.NDArray[np.uint16]:
        """uint16 depth (mm) on the colour grid, (color_h, color_w)."""
    def point_cloud(
        self, depth_mm: npt.NDArray[np.uint16], color: Optional[npt.NDArray[np.uint8]] = None
    ) -> npt.NDArray[np.float32]:
        """float32 (N, 3) points in the depth camera (m); with color (N, 6): x, y, z, r, g, b."""

def register(
    depth_mm: npt.NDArray[np.uint16],
    calib: Calibration,
    color: Optional[npt.NDArray[np.uint8]] = None,
    upsample: str = "bilinear",
    *,
    occlusion: str = "footprint",
) -> npt.NDArray[np.uint16]:
    """Registered depth on the colour grid in one call."""

def point_cloud(
    depth_mm: npt.NDArray[np.uint16],
    calib: Calibration,
    color: Optional[npt.NDArray[np.uint8]] = None,
) -> npt.NDArray[np.float32]:
    """The point cloud of one depth frame: (N, 3), or (N, 6) with color."""

class Pipeline:
    """Sunlit's pipeline for one rig (detection, depth filter, 3D people, fusion, tracking, follow target).
    Defaults are ``sunlit run``'s (``run_defaults()``)."""

    def __init__(
        self,
        calib: Calibration,
        *,
        modality: str = "both",
        depth_detect: str = "auto",
        hog_search: str = "beyond-depth",
        model: str = "opencv-default",
        color_detect_size: Optional[_Size] = None,
        tolerance_ms: float = 30.0,
        camera_height_m: float = 1.0,
        camera_tilt_deg: float = 0.0,
        estimate_ground: bool = False,
        depth_rule: str = "band",
        min_height_m: float = 1.0,
        max_height_m: float = 2.1,
        hit_threshold: float = 0.0,
        lighting: str = "auto",
        follow_id: Optional[int] = None,
    ) -> None:
        """modality: "ir", "color", "both" or "depth" (no image detector); depth_detect: "auto" (people found in
        depth whenever a frame has depth) or "off"; hog_search: "beyond-depth" (full-image HOG only for people
        beyond the depth range while depth detection runs) or "all"; depth_rule: "band", "paper" or "off";
        lighting: "off" or "auto"."""
    def process(
        self,
        depth: Optional[npt.NDArray[np.uint16]] = None,
        ir: Optional[npt.NDArray[np.uint16]] = None,
        color: Optional[npt.NDArray[np.uint8]] = None,
        *,
        timestamp_ns: int,
        index: Optional[int] = None,
    ) -> dict[str, Any]:
        """One frame; returns the frame's detections.jsonl record: frame, timestamp_ns, modality, lighting,
        detections, tracks (id, bbox, score, camera_m, ground_m, velocity_mps), follow, warnings, timings_ms."""
    def process_frame(self, frame: Frame) -> dict[str, Any]:
        """process() on a frame of ``open_recording``."""
    @property
    def frames_processed(self) -> int: ...

def run_defaults() -> dict[str, Any]:
    """Every run option with Sunlit's default."""

class Frame:
    """One frame of a recording: images paired to one ToF frame (None where missing)."""

    index: int
    timestamp_ns: int
    depth: Optional[npt.NDArray[np.uint16]]
    ir: Optional[npt.NDArray[np.uint16]]
    color: Optional[npt.NDArray[np.uint8]]

class Recording:
    """A recording's frames in capture order (iterate once)."""

    calibration: Optional[Calibration]
    path: str
    warnings: List[str]
    def __iter__(self) -> Iterator[Frame]: ...
    def __next__(self) -> Frame: ...
    def __len__(self) -> int: ...
    @property
    def skipped(self) -> List[str]:
        """Frames skipped so far (undecodable), with why."""

def open_recording(
    path: _Path,
    *,
    calib: Optional[_Path] = None,
    modality: str = "both",
    tolerance_ms: float = 30.0,
) -> Recording:
    """A recording folder or ROS bag (.mcap, .bag), paired as ``sunlit run`` pairs it."""

def score(
    gt_path: _Path,
    pred_path: Union[_Path, Sequence[_Path]],
    *,
    label: Union[str, Sequence[str], None] = None,
    iou: float = 0.5,
    match: Optional[str] = None,
    min_score: Optional[float] = None,
    frame_offset: int = 0,
    conditions: Optional[_Path] = None,
) -> dict[str, Any]:
    """``sunlit eval``'s report (report.json) as a dict. match: "box" (default) or "window"."""
