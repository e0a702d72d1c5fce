"""The cam's turning axis in the image, from the circle and cross positions seen so far.

Both cam markers turn rigidly about the shaft, each on its own circle: the axis A is the
common centre of two circles through the circle's and the cross's past positions, a linear
least-squares fit (|p|^2 = 2 A.p + k, one k per marker); each marker's radius follows from its
k, and the angle between the two markers seen from A is constant. Nothing assumes the shaft to
lie between the markers (eccentric cams). A tilt of the camera makes the circles ellipses
(a few per cent for 15 deg); the tolerances of the search that uses the axis allow for that.
The axis lets a cam marker missed after a sudden step of the cam be found again anywhere on
its own circle, instead of near a prediction that assumed the old speed.
"""

from __future__ import annotations

import numpy as np

# Frames of circle and cross positions kept (about 4 s at 30 fps).
AXIS_HISTORY = 120
# The fit needs the markers seen over this range of directions [rad] about their middle:
# below it the circles' centre is ill-defined.
AXIS_MIN_TURN = np.radians(10.0)
# A fit whose RMS residual exceeds this fraction of the radii is no rigid turn (a mistaken
# marker in the history, or a cam that also moves): the axis is left unknown.
AXIS_RESIDUAL_MAX = 0.05


class CamAxis:
    """Running least-squares estimate of the cam's axis (image pixels)."""

    def __init__(self) -> None:
        # the last AXIS_HISTORY frames' (circle x, y, cross x, y) [px], oldest first
        self.history = np.empty((0, 4))
        self.axis: np.ndarray | None = None  # (2,) [px]
        self.radii = (0.0, 0.0)  # circle's and cross's distance from the axis [px]
        self.separation = np.pi  # direction of the cross minus that of the circle, from A [rad]

    def add(self, circle: tuple[float, float], cross: tuple[float, float]) -> None:
        """Add one frame's circle and cross centroids [px] and refit."""
        new = np.array([[circle[0], circle[1], cross[0], cross[1]]], dtype=np.float64)
        self.history = points = np.concatenate([self.history[1 - AXIS_HISTORY :], new])
        c, x = points[:, :2], points[:, 2:]
        d = x - c
        # range of the cam line's direction, unwrapped: the sum of the wrapped frame steps
        phase = np.arctan2(d[:, 1], d[:, 0])
        turned = np.cumsum((np.diff(phase) + np.pi) % (2.0 * np.pi) - np.pi)
        if turned.max(initial=0.0) - turned.min(initial=0.0) < AXIS_MIN_TURN:
            self.axis = None
            return
        n = len(points)
        origin = c.mean(axis=0)  # centred for conditioning
        pc, px = c - origin, x - origin
        design = np.zeros((2 * n, 4))
        design[:n, :2], design[n:, :2] = 2.0 * pc, 2.0 * px
        design[:n, 2], design[n:, 3] = 1.0, 1.0
        target = np.r_[(pc**2).sum(axis=1), (px**2).sum(axis=1)]
        try:  # normal equations: a few times cheaper than lstsq on 2 x AXIS_HISTORY rows
            ax, ay, kc, kx = np.linalg.solve(design.T @ design, design.T @ target)
        except np.linalg.LinAlgError:
            ax, ay, kc, kx = np.linalg.lstsq(design, target, rcond=None)[0]
        rc2, rx2 = kc + ax * ax + ay * ay, kx + ax * ax + ay * ay
        if min(rc2, rx2) <= 0.0:
            self.axis = None
            return
        centre = np.array([ax, ay])
        rc, rx = float(np.sqrt(rc2)), float(np.sqrt(rx2))
        residual = np.r_[np.hypot(*(pc - centre).T) - rc, np.hypot(*(px - centre).T) - rx]
        if np.sqrt(np.mean(residual**2)) > AXIS_RESIDUAL_MAX * max(rc, rx):
            self.axis = None
            return
        self.axis, self.radii = centre + origin, (rc, rx)
        vc, vx = pc - centre, px - centre
        turn = np.arctan2(vx[:, 1], vx[:, 0]) - np.arctan2(vc[:, 1], vc[:, 0])
        self.separation = float(np.angle(np.mean(np.exp(1j * turn))))

    def radius(self, kind_is_circle: bool) -> float:
        """Distance [px] of the circle (or the cross) from the axis."""
        return self.radii[0] if kind_is_circle else self.radii[1]
