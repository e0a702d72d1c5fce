"""The time a trigger light in view switches on: the camera's clock against the protocol's.

Many rigs put an LED in the camera's view that lights with the supply. Its image region (ROI)
is dark, then bright. A frame's exposure is taken to span one frame period from its time
stamp, so the frame in which the light switches on is lit for part of its exposure: with f the
lit fraction of a frame (its mean grey level between the off level, the median of the first
frames, and the on level, the brightest), and k the first frame at least half lit, the
switch-on time is t_k + (1 - f_(k-1) - f_k) period. That is exact for such a shutter; with a
shorter exposure the error stays within one frame period.
"""

from __future__ import annotations

from collections.abc import Iterable
from contextlib import closing
from pathlib import Path

import cv2
import numpy as np

from vision.errors import TriggerError
from vision.video import iter_frames, probe_video

BEFORE_FRAMES = 5  # frames whose median is the light's level before it switches on
MIN_CONTRAST = 20.0  # grey levels between off and on for an edge to count


def edge_time(time: np.ndarray, level: np.ndarray, period: float) -> float:
    """Switch-on time [s] from the region's mean grey level per frame (see the module text).

    Raises TriggerError when the light does not brighten by MIN_CONTRAST, or is already on.
    """
    time, level = np.asarray(time, float), np.asarray(level, float)
    if level.size <= BEFORE_FRAMES:
        raise TriggerError(f"needs more than {BEFORE_FRAMES} frames, found {level.size}")
    off, on = float(np.median(level[:BEFORE_FRAMES])), float(np.max(level))
    if on - off < MIN_CONTRAST:
        raise TriggerError(
            f"the trigger region brightens by {on - off:.1f} grey levels; expected at least "
            f"{MIN_CONTRAST:g} (is the light in the region, and does it switch on?)"
        )
    lit = np.clip((level - off) / (on - off), 0.0, 1.0)
    k = int(np.argmax(lit >= 0.5))  # the first frame at least half lit
    if k < BEFORE_FRAMES:
        raise TriggerError("the trigger light is on from the first frames; expected it off first")
    return float(time[k] + (1.0 - lit[k - 1] - lit[k]) * period)


def region_levels(
    frames: Iterable, roi: tuple[int, int, int, int]
) -> tuple[np.ndarray, np.ndarray]:
    """(time [s], mean grey level) of the region ``roi`` = (x, y, width, height) per frame.

    Decoding stops once the light has been on (MIN_CONTRAST above its level before) for
    BEFORE_FRAMES frames in a row: the edge and the on level are known then, and the rest of
    a long video (which the tracker decodes anyway) is not decoded a second time.
    """
    x, y, w, h = roi
    times, levels, lit_in_a_row = [], [], 0
    for frame in frames:
        patch = frame.image[y : y + h, x : x + w]
        levels.append(float(np.mean(cv2.cvtColor(patch, cv2.COLOR_BGR2GRAY))))
        times.append(frame.time)
        if len(levels) > BEFORE_FRAMES:
            off = np.median(levels[:BEFORE_FRAMES])
            lit_in_a_row = lit_in_a_row + 1 if levels[-1] - off >= MIN_CONTRAST else 0
            if lit_in_a_row >= BEFORE_FRAMES:
                break
    return np.array(times), np.array(levels)


def trigger_time(path: str | Path, roi: tuple[int, int, int, int]) -> float:
    """Switch-on time [s, on the video's time stamps] of the light in ``roi`` of ``path``.

    Raises
    ------
    TriggerError
        When the region is outside the frame or shows no switch-on (the message names the
        file).
    VideoError
        When the file cannot be decoded.
    """
    info = probe_video(path)
    x, y, w, h = roi
    if x < 0 or y < 0 or w <= 0 or h <= 0 or x + w > info.width or y + h > info.height:
        raise TriggerError(
            f"{path}: trigger region {list(roi)} is not inside the {info.width} x "
            f"{info.height} frame"
        )
    with closing(iter_frames(path)) as frames:  # stops the decoder when the edge is found
        time, level = region_levels(frames, roi)
    period = 1.0 / info.fps if info.fps > 0 else float(np.median(np.diff(time)))
    try:
        return edge_time(time, level, period)
    except TriggerError as error:
        raise TriggerError(f"{path}: {error}") from None
