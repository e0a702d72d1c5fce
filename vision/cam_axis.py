"""The cam's turning axis in the image, from the circle and cross positions seen so far.

The circle and the cross sit on the cam's major axis on opposite sides of the shaft, so the
shaft's image lies on the circle -> cross line at a fixed fraction f of the way (exactly so
without perspective; a tilt of 15 deg moves f by a few per cent as the cam turns). With the
line seen at several directions, the axis A and f follow from a linear least-squares fit of
c_i + f (x_i - c_i) = A. The axis lets a cam marker missed after a sudden step of the cam be
found again anywhere on its own circle about the shaft, instead of near a prediction that
assumed the old speed.
"""

from __future__ import annotations

from collections import deque

import numpy as np

# Frames of circle and cross positions kept (about 4 s at 30 fps).
AXIS_HISTORY = 120
# The fit needs the line seen over this range of directions [rad] (below it, f is unknown).
AXIS_MIN_TURN = np.radians(10.0)
# A fitted fraction outside this range is no cam layout (the shaft between the markers).
FRACTION_RANGE = (0.05, 0.95)


class CamAxis:
    """Running least-squares estimate of the cam's axis (image pixels)."""

    def __init__(self) -> None:
        self.history: deque[tuple[float, float, float, float]] = deque(maxlen=AXIS_HISTORY)
        self.axis: np.ndarray | None = None  # (2,) [px]
        self.fraction = 0.5
        self.length = 0.0  # mean circle-cross distance [px]

    def add(self, circle: tuple[float, float], cross: tuple[float, float]) -> None:
        """Add one frame's circle and cross centroids [px] and refit."""
        self.history.append((*circle, *cross))
        points = np.asarray(self.history)
        c, d = points[:, :2], points[:, 2:] - points[:, :2]
        self.length = float(np.mean(np.hypot(d[:, 0], d[:, 1])))
        phase = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        if np.ptp(phase) < AXIS_MIN_TURN:
            return
        n = len(points)
        design = np.zeros((2 * n, 3))
        design[0::2, 0] = design[1::2, 1] = 1.0
        design[0::2, 2], design[1::2, 2] = -d[:, 0], -d[:, 1]
        ax, ay, f = np.linalg.lstsq(design, c.reshape(-1), rcond=None)[0]
        if FRACTION_RANGE[0] <= f <= FRACTION_RANGE[1]:
            self.axis, self.fraction = np.array([ax, ay]), float(f)

    def radius(self, kind_is_circle: bool) -> float:
        """Distance [px] of the circle (or the cross) from the axis."""
        f = self.fraction if kind_is_circle else 1.0 - self.fraction
        return f * self.length
