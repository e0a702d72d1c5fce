"""track_video: stream a video through detection, tracking and the cam angle.

Frames are decoded one at a time (a decoder thread reads a few ahead, so decoding overlaps the
detection) and dropped after use; only per-frame numbers are kept. After the first frames,
markers are searched only in small windows around their predicted positions: first close to
the prediction, then in the whole gate for a marker missed there. The whole region of
interest is searched again when a marker is missed in its windows or has been lost.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

from vision.cam_angle import ShapeAngleEstimator
from vision.config import AUTO_MARKER_SIZES, TrackConfig, TrackResult
from vision.errors import MarkerKindError, NoMarkersError, TrackingWarning
from vision.fiducial_tracking import FiducialTracker
from vision.fiducials import detect_fiducials, make_fiducial_detector
from vision.markers import Detection, detect_shapes
from vision.tracking import SHAPE_LAYOUT, ShapeTracker, dedupe
from vision.video import frame_timing, iter_frames, probe_video

Progress = Callable[[int, int | None], None]
# Below this fraction of frames tracked, the video is checked for markers of another kind: a
# clip of fiducials can hold a chance circle/cross/square layout in a frame or two.
USABLE_FRACTION = 0.5
# Dictionaries tried on a frame to tell the user which fiducials a video holds instead.
PROBE_DICTIONARIES = (
    "DICT_4X4_50",
    "DICT_5X5_100",
    "DICT_6X6_250",
    "DICT_ARUCO_ORIGINAL",
    "DICT_APRILTAG_36h11",
    "DICT_APRILTAG_16h5",
)


def _gray(image: np.ndarray, box: tuple[int, int, int, int]) -> np.ndarray:
    x, y, w, h = box
    return cv2.cvtColor(image[y : y + h, x : x + w], cv2.COLOR_BGR2GRAY)


def _clip_box(
    x: float, y: float, half: float, *, roi: tuple[int, int, int, int]
) -> tuple[int, ...]:
    rx, ry, rw, rh = roi
    x0, y0 = max(int(x - half), rx), max(int(y - half), ry)
    x1, y1 = min(int(x + half) + 1, rx + rw), min(int(y + half) + 1, ry + rh)
    return x0, y0, max(x1 - x0, 0), max(y1 - y0, 0)


def _find_marker_size(image: np.ndarray, roi: tuple[int, int, int, int]) -> float | None:
    """Marker size [px] of the default layout on ``image``, or None when there is none.

    Each trial size that yields a circle, a cross and two squares is scored by how alike the
    four marker sizes are (all are drawn the same size); the best layout's median size wins.
    """
    gray = _gray(image, roi)
    best, best_spread = None, np.inf
    for size in AUTO_MARKER_SIZES:
        probe = ShapeTracker()
        if probe.initialise(detect_shapes(gray, size, roi[:2])):
            sizes = np.array([t.size for t in probe.tracks.values()])
            spread = float(np.std(sizes) / np.mean(sizes))
            if spread < best_spread:
                best, best_spread = float(np.median(sizes)), spread
    return best


def _search_windows(
    image: np.ndarray,
    windows: list[tuple[float, float, float]],
    size: float,
    *,
    roi: tuple[int, int, int, int],
) -> list[Detection]:
    """Shapes in the (x, y, half-width) windows, clipped to the ROI; overlaps found once."""
    found = []
    for x, y, half in windows:
        box = _clip_box(x, y, half, roi=roi)
        if box[2] > 2 and box[3] > 2:
            found.extend(detect_shapes(_gray(image, box), size, box[:2]))
    return dedupe(found)


class _ShapeStep:
    """Per-frame work of the drawn-shape layout."""

    names = tuple(name for name, _ in SHAPE_LAYOUT)

    def __init__(self, config: TrackConfig, roi: tuple[int, int, int, int]) -> None:
        self.config, self.roi = config, roi
        self.size = config.marker_size_px
        self.tracker = ShapeTracker(config.gate_px, config.max_misses)
        self.estimator = ShapeAngleEstimator()

    def _match_in_windows(self, image: np.ndarray) -> dict[str, Detection | None]:
        """Look near the predictions, then in the gate windows of the markers missed there."""
        tracker, size = self.tracker, self.size
        found = _search_windows(image, tracker.windows(near=True), size, roi=self.roi)
        matched = tracker.match(found)
        if all(d is not None for d in matched.values()):
            return matched
        gates = zip(tracker.windows(), matched.values(), strict=True)  # both in track order
        missed = [window for window, d in gates if d is None]
        found = dedupe(found + _search_windows(image, missed, size, roi=self.roi))
        return tracker.match(found)

    def _match(self, image: np.ndarray) -> dict[str, Detection | None] | None:
        """This frame's detection per marker (None: missed); None when not initialised."""
        tracker = self.tracker
        if tracker.lost:
            found = detect_shapes(_gray(image, self.roi), self.size, self.roi[:2])
            if not tracker.initialised and not tracker.initialise(found):
                return None
            return tracker.match(found)
        matched = self._match_in_windows(image)
        if any(d is None for d in matched.values()):
            # a miss in the windows: look once in the whole ROI before calling it a gap
            full = detect_shapes(_gray(image, self.roi), self.size, self.roi[:2])
            matched = tracker.match(full, wide=True)
        return matched

    def __call__(self, time: float, image: np.ndarray) -> tuple[float, float, float, np.ndarray]:
        nan = np.full((len(self.names), 2), np.nan)
        if self.size is None:
            self.size = _find_marker_size(image, self.roi)
            if self.size is None:
                return np.nan, np.nan, 0.0, nan
        matched = self._match(image)
        if matched is None:
            return np.nan, np.nan, 0.0, nan
        self.tracker.commit(matched)
        positions = np.array(
            [
                [d.x, d.y] if d is not None else [np.nan, np.nan]
                for d in (matched[n] for n in self.names)
            ]
        )
        if any(d is None for d in matched.values()):
            return np.nan, np.nan, 0.0, positions
        plane = self.config.mapping.to_plane(positions)
        angle, sigma = self.estimator.update(time, *plane)
        return angle, sigma, min(d.quality for d in matched.values()), positions


def _probe_other_kinds(image: np.ndarray, config: TrackConfig) -> str | None:
    """Describe markers of another kind than asked for found on ``image``, or None."""
    gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    for name in PROBE_DICTIONARIES:
        if config.markers == "aruco" and name == config.dictionary:
            continue
        found = detect_fiducials(gray, make_fiducial_detector(name))
        if found:
            ids = sorted({d.marker_id for d in found})
            return f"fiducials of {name} (ids {ids})"
    if config.markers == "aruco":
        full = (0, 0, image.shape[1], image.shape[0])
        if _find_marker_size(image, full) is not None:
            return "drawn shapes (circle, cross, squares); use markers 'shapes'"
    return None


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
        No markers of the asked kind, but markers of another kind.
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
    step = _ShapeStep(config, roi) if config.markers == "shapes" else FiducialTracker(config, roi)
    rows: list[tuple[float, float, float, float, bool, int]] = []
    positions: list[np.ndarray] = []
    first = None
    for frame in iter_frames(path):
        if first is None:
            first = frame.image.copy()
        if frame.duplicate:  # a repeated image is no new measurement: a gap, flagged
            angle, sigma, conf, pos = np.nan, np.nan, 0.0, np.full((len(step.names), 2), np.nan)
        else:
            angle, sigma, conf, pos = step(frame.time, frame.image)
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
