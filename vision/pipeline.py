"""track_video: stream a video through detection, tracking and the cam angle.

Frames are decoded one at a time (a decoder thread reads a few ahead, so decoding overlaps the
detection) and dropped after use; only per-frame numbers are kept. Drawn shapes are tracked on
the decoder's luma plane (``vision.video.iter_frames(luma=True)``): only the searched windows
are turned into grey levels, and the decoder skips its BGR conversion. The per-frame work is
``vision.shape_step.ShapeStep`` for drawn shapes, ``vision.fiducial_tracking`` for fiducials.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from contextlib import closing
from dataclasses import replace
from pathlib import Path

import numpy as np

from vision.config import TrackConfig, TrackResult
from vision.errors import MarkerKindError, NoMarkersError, TrackingWarning
from vision.fiducial_tracking import FiducialTracker
from vision.fiducials import detect_fiducials, make_fiducial_detector
from vision.shape_step import ShapeStep, find_marker_size
from vision.video import frame_timing, iter_frames, probe_video

Progress = Callable[[int, int | None], None]
# Below this fraction of frames tracked, the video is checked for markers of another kind: a
# clip of fiducials can hold a chance circle/cross/square layout in a frame or two.
USABLE_FRACTION = 0.5
# A drawn-shape clip whose first PROBE_FRAMES frames hold no layout is checked for markers of
# another kind at once, not after tracking it all (a clip of fiducials has no layout, and each
# of its frames would be searched for one).
PROBE_FRAMES = 5
# Dictionaries tried on a frame to tell the user which fiducials a video holds instead.
PROBE_DICTIONARIES = (
    "DICT_4X4_50",
    "DICT_5X5_100",
    "DICT_6X6_250",
    "DICT_ARUCO_ORIGINAL",
    "DICT_APRILTAG_36h11",
    "DICT_APRILTAG_16h5",
)


def _probe_other_kinds(gray: np.ndarray, config: TrackConfig) -> str | None:
    """Describe markers of another kind than asked for found on ``gray`` (grey levels of a
    frame), or None."""
    for name in PROBE_DICTIONARIES:
        if config.markers == "aruco" and name == config.dictionary:
            continue
        found = detect_fiducials(gray, make_fiducial_detector(name))
        if found:
            ids = sorted({d.marker_id for d in found})
            return f"fiducials of {name} (ids {ids})"
    if config.markers == "aruco":
        full = (0, 0, gray.shape[1], gray.shape[0])
        if find_marker_size(gray, full) is not None:
            return "drawn shapes (circle, cross, squares); use markers 'shapes'"
    return None


def _probe_early(path: str, config: TrackConfig, first: np.ndarray, *, frames: int) -> None:
    """Raise MarkerKindError when the first ``frames`` frames, which hold no drawn layout, hold
    markers of another kind (grey levels ``first`` of the first frame)."""
    other = _probe_other_kinds(first, config)
    if other is not None:
        raise MarkerKindError(
            path,
            f"expected drawn shapes, found {other} (tracked 0 % of the first {frames} frames)",
        )


def _check_outcome(
    path: str, config: TrackConfig, result: TrackResult, *, first: np.ndarray | None
) -> None:
    """Raise for unusable results (wrong kind, no markers); warn with ``result.warnings``."""
    fraction = result.fraction_tracked if result.time.size else 0.0
    asked = "drawn shapes" if config.markers == "shapes" else f"fiducials of {config.dictionary}"
    if fraction < USABLE_FRACTION:
        other = _probe_other_kinds(first, config) if first is not None else None
        if other is not None:
            raise MarkerKindError(
                path, f"expected {asked}, found {other} (tracked {100 * fraction:.1f} % of frames)"
            )
    if fraction == 0.0:
        raise NoMarkersError(
            path, f"expected {asked}, found none in any of {result.time.size} frames"
        )
    for message in result.warnings:  # each once per video
        warnings.warn(message, TrackingWarning, stacklevel=3)


def track_video(
    path: str | Path, config: TrackConfig, progress: Progress | None = None
) -> TrackResult:
    """Track the cam markers of a video and return the cam angle per frame.

    Parameters
    ----------
    path : video file (any container FFmpeg reads).
    config : marker kind, dictionary, ROI, gate, plane mapping.
    progress : called as ``progress(frames_done, frames_total)`` after each frame;
        ``frames_total`` is None when the container does not give a frame count.

    Returns
    -------
    TrackResult with one row per decoded frame.

    Raises
    ------
    VideoError
        Missing, unreadable or empty video.
    MarkerKindError
        No markers of the asked kind, but markers of another kind (drawn shapes asked: as
        soon as the first PROBE_FRAMES frames hold no layout).
    NoMarkersError
        No markers in any frame.

    Warns
    -----
    TrackingWarning
        Once for a variable-frame-rate clip (no frame is then called dropped), and once when
        some frames could not be tracked (the message gives `TrackResult.summary`).
    """
    info = probe_video(path)
    roi = config.roi or (0, 0, info.width, info.height)
    step = ShapeStep(config, roi) if config.markers == "shapes" else FiducialTracker(config, roi)
    rows: list[tuple[float, float, float, float, bool, int]] = []
    positions: list[np.ndarray] = []
    first = None
    shapes = config.markers == "shapes"
    # drawn shapes need grey levels only; closing stops the decoder on an early error
    with closing(iter_frames(path, luma=shapes)) as frames:
        for frame in frames:
            if first is None:
                first = frame.grey()  # for the probes of other marker kinds
            if frame.duplicate:  # a repeated image is no new measurement: a gap, flagged
                angle, sigma, conf = np.nan, np.nan, 0.0
                pos = np.full((len(step.names), 2), np.nan)
            elif shapes:
                angle, sigma, conf, pos = step(frame.time, frame.image, frame.grey_levels)
            else:
                angle, sigma, conf, pos = step(frame.time, frame.image)
            if shapes and frame.index + 1 == PROBE_FRAMES and not step.tracker.initialised:
                _probe_early(str(path), config, first, frames=frame.index + 1)
            rows.append((frame.time, angle, sigma, conf, frame.duplicate, 0))
            positions.append(pos)
            if progress is not None:
                progress(frame.index + 1, info.frame_count)
    result = _assemble(str(path), info.fps, rows, positions=positions, names=step.names)
    _check_outcome(str(path), config, result, first=first)
    return result


def _assemble(
    path: str, fps: float, rows: list[tuple], *, positions: list[np.ndarray], names: tuple[str, ...]
) -> TrackResult:
    """Per-frame rows -> TrackResult, with the frame timing read from the time stamps.

    Its warnings: a variable frame rate (`vision.video.frame_timing`), then the summary when
    some frames are untracked.
    """
    table = np.array(rows, dtype=np.float64).reshape(-1, 6)
    timing = frame_timing(table[:, 0])
    n = len(rows)
    result = TrackResult(
        path=path,
        fps=fps,
        time=table[:, 0],
        angle=table[:, 1],
        sigma=table[:, 2],
        confidence=table[:, 3],
        duplicate=table[:, 4].astype(bool),
        dropped_before=timing.dropped_before,
        names=tuple(names),
        positions=np.array(positions).reshape(n, len(names), 2),
        variable_rate=timing.variable_rate,
    )
    messages = [f"{path}: {timing.describe(result.time)}"] if timing.variable_rate else []
    if result.counts.untracked:
        messages.append(result.summary())
    return replace(result, warnings=tuple(messages))
