"""Tracking figures of the real fiducial clips in the shared data (SOURCES.md §4), for bench_track.

The AprilTag clip (a phone's variable-frame-rate mp4, one tag) and the paroj ArUco sheet (six
tags on one sheet, tracked as one rigid body). "Visible" frames are counted by OpenCV's
detector with its default parameters, independently of the tracker's own detector and search
windows. Clips missing from the shared folder give no figures.

    python benchmarks/real_clips.py
"""

from __future__ import annotations

import time
import warnings

import _support  # noqa: F401  (this checkout and tests/ on sys.path: see _support.py)
import cv2
from smacal_testing import SHARED

from vision.config import TrackConfig
from vision.errors import TrackingWarning
from vision.pipeline import track_video
from vision.video import iter_frames

EXTERNAL = SHARED / "data" / "external"
APRILTAG = EXTERNAL / "ge6rgii_acuro_marker_detector" / "test_videos" / "ArucoVideo.mp4"
SHEET = EXTERNAL / "paroj_aruco" / "testdata" / "single" / "video.avi"
SHEET_IDS = (101, 601, 701, 801, 901, 1001)


def _visible(path, dictionary: str, ids: tuple[int, ...]) -> list[bool]:
    """Per frame: whether a plain detector sees any of ``ids``."""
    detector = cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
    )
    seen = []
    for frame in iter_frames(path):
        _, found, _ = detector.detectMarkers(cv2.cvtColor(frame.image, cv2.COLOR_BGR2GRAY))
        seen.append(found is not None and any(int(i) in ids for i in found.ravel()))
    return seen


def _figures(name: str, path, dictionary: str, ids: tuple[int, ...]) -> dict[str, float]:
    started = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TrackingWarning)
        result = track_video(path, TrackConfig(markers="aruco", dictionary=dictionary, cam_id=ids))
    cpu = time.process_time() - started
    visible = _visible(path, dictionary, ids)
    tracked_visible = sum(bool(t) and v for t, v in zip(result.tracked, visible, strict=True))
    return {
        f"{name}_frames": float(result.time.size),
        f"{name}_visible_frames": float(sum(visible)),
        f"{name}_tracked_frames": float(result.counts.tracked),
        f"{name}_tracked_of_visible": tracked_visible / max(sum(visible), 1),
        f"{name}_variable_rate": float(result.variable_rate),
        f"{name}_track_cpu_s": cpu,
    }


def real_clip_figures() -> dict[str, float]:
    """Figures of each real clip found in the shared folder."""
    figures: dict[str, float] = {}
    if APRILTAG.is_file():
        figures.update(_figures("real_apriltag", APRILTAG, "DICT_APRILTAG_16h5", (23,)))
    if SHEET.is_file():
        figures.update(_figures("real_aruco_sheet", SHEET, "DICT_ARUCO_ORIGINAL", SHEET_IDS))
    return figures


if __name__ == "__main__":
    for key, value in real_clip_figures().items():
        print(f"{key:32s} {value:12.4f}")
