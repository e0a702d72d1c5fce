"""QA overlay: the video again with detections, identities and the cam angle drawn on it."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

from vision.config import TrackResult
from vision.errors import VideoError
from vision.video import VideoWriter, iter_frames

# BGR colours per identity; gap frames are marked in red.
COLOURS = ((0, 200, 255), (255, 120, 0), (0, 200, 0), (200, 0, 200))
GAP_COLOUR = (0, 0, 255)


def draw_overlay(
    image: np.ndarray,
    positions: np.ndarray,
    names: tuple[str, ...],
    *,
    angle: float,
    sigma: float,
    confidence: float,
    time: float,
) -> np.ndarray:
    """Return a copy of ``image`` with markers, the cam and datum lines and the angle text."""
    out = image.copy()
    scale = max(image.shape[0] / 480.0, 0.5)
    radius = int(round(12 * scale))
    for k, (name, (x, y)) in enumerate(zip(names, positions, strict=True)):
        if not np.isfinite(x):
            continue
        colour = COLOURS[k % len(COLOURS)]
        centre = (int(round(x)), int(round(y)))
        cv2.circle(out, centre, radius, colour, max(1, int(scale)), cv2.LINE_AA)
        cv2.putText(
            out,
            name,
            (centre[0] + radius, centre[1] - radius),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.4 * scale,
            colour,
            1,
            cv2.LINE_AA,
        )
    for a, b in ((0, 1), (2, 3)):
        if b < len(positions) and np.all(np.isfinite(positions[[a, b]])):
            p, q = (tuple(int(round(v)) for v in positions[i]) for i in (a, b))
            cv2.line(out, p, q, COLOURS[a], 1, cv2.LINE_AA)
    if np.isfinite(angle):
        text = (
            f"t={time:.3f}s  angle={np.degrees(angle):.2f} +/- {np.degrees(sigma):.3f} deg"
            f"  conf={confidence:.2f}"
        )
        colour = (255, 255, 255)
    else:
        text, colour = f"t={time:.3f}s  GAP (not tracked)", GAP_COLOUR
    cv2.putText(
        out,
        text,
        (8, int(22 * scale)),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.55 * scale,
        (0, 0, 0),
        3,
        cv2.LINE_AA,
    )
    cv2.putText(
        out,
        text,
        (8, int(22 * scale)),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.55 * scale,
        colour,
        1,
        cv2.LINE_AA,
    )
    return out


def draw_tracked_frame(image: np.ndarray, result: TrackResult, k: int) -> np.ndarray:
    """``draw_overlay`` of frame ``k`` of a tracked video with that frame's numbers."""
    return draw_overlay(
        image,
        result.positions[k],
        result.names,
        angle=result.angle[k],
        sigma=result.sigma[k],
        confidence=result.confidence[k],
        time=result.time[k],
    )


def write_overlay(
    video: str | Path,
    result: TrackResult,
    out: str | Path,
    *,
    progress: Callable[[int, int | None], None] | None = None,
) -> Path:
    """Decode ``video`` again and write the QA overlay of ``result`` to ``out`` (mp4v).

    Writes ``out`` itself, in the container its extension names. To have the video appear only
    once complete, pass a temporary path with the same extension and rename it after (``calib
    track`` wraps this in ``ingest.atomic_file.atomic_output``).
    """
    total = result.time.size
    writer = None
    try:
        for frame in iter_frames(video):
            k = frame.index
            if k >= total:
                raise VideoError(video, f"expected {total} frames as when tracked, found more")
            if writer is None:
                size = (frame.image.shape[1], frame.image.shape[0])
                writer = VideoWriter(out, result.fps or 30.0, size)
            writer.write(draw_tracked_frame(frame.image, result, k))
            if progress is not None:
                progress(k + 1, total)
    finally:
        if writer is not None:
            writer.close()
    return Path(out)
