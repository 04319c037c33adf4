"""Scoring detections and tracks against ground truth, as ``sunlit eval`` does (``score``)."""

from ._sunlit import score

__all__ = ["score"]
