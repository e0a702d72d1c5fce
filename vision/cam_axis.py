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
# Once the axis is known it is refitted every AXIS_REFIT_EVERY frames, not on every one: the
# shaft does not move, and a fit over AXIS_HISTORY frames moves by a small fraction of its
# error from one frame to the next (the fit costs a few hundred microseconds, most of the
# tracker's work per frame besides detection).
AXIS_REFIT_EVERY = 4


class CamAxis:
    """Running least-squares estimate of the cam's axis (image pixels)."""

    def __init__(self) -> None:
        # the last AXIS_HISTORY frames' (circle x, y, cross x, y) [px], oldest first
        self.history = np.empty((0, 4))
        self.axis: np.ndarray | None = None  # (2,) [px]
        self.radii = (0.0, 0.0)  # circle's and cross's distance from the axis [px]
        self.separation = np.pi  # direction of the cross minus that of the circle, from A [rad]
        self._added = 0  # frames added since the last fit

    def add(self, circle: tuple[float, float], cross: tuple[float, float]) -> None:
        """Add one frame's circle and cross centroids [px] and refit (AXIS_REFIT_EVERY)."""
        new = np.array([[circle[0], circle[1], cross[0], cross[1]]], dtype=np.float64)
        self.history = points = np.concatenate([self.history[1 - AXIS_HISTORY :], new])
        self._added += 1
        if self.axis is not None and self._added < AXIS_REFIT_EVERY:
            return
        self._added = 0
        # range of the cam line's direction, unwrapped: the sum of the wrapped frame steps
        d = points[:, 2:] - points[:, :2]
        phase = np.arctan2(d[:, 1], d[:, 0])
        turned = np.cumsum((np.diff(phase) + np.pi) % (2.0 * np.pi) - np.pi)
        if turned.max(initial=0.0) - turned.min(initial=0.0) < AXIS_MIN_TURN:
            self.axis = None
            return
        self._fit(points)

    def _fit(self, points: np.ndarray) -> None:
        """Least-squares axis of the history ``points`` (n, 4); None when no rigid turn fits.

        The normal equations' sums come from one product of the (n, 7) matrix of the centred
        coordinates (circle x, y, cross x, y), their squared norms and ones.
        """
        n = len(points)
        origin = points[:, :2].mean(axis=0)  # centred for conditioning
        columns = np.empty((n, 7))
        columns[:, :4] = points - np.tile(origin, 2)
        squares = columns[:, :4] * columns[:, :4]
        columns[:, 4] = squares[:, 0] + squares[:, 1]  # |circle|^2
        columns[:, 5] = squares[:, 2] + squares[:, 3]  # |cross|^2
        columns[:, 6] = 1.0
        s = (columns.T @ columns).tolist()
        sxx, sxy, syy = s[0][0] + s[2][2], s[0][1] + s[2][3], s[1][1] + s[3][3]
        cx, cy, xx, xy = s[6][0], s[6][1], s[6][2], s[6][3]  # sums of the coordinates
        normal = np.array(
            [
                [4.0 * sxx, 4.0 * sxy, 2.0 * cx, 2.0 * xx],
                [4.0 * sxy, 4.0 * syy, 2.0 * cy, 2.0 * xy],
                [2.0 * cx, 2.0 * cy, n, 0.0],
                [2.0 * xx, 2.0 * xy, 0.0, n],
            ]
        )
        rhs = np.array(
            [
                2.0 * (s[4][0] + s[5][2]),
                2.0 * (s[4][1] + s[5][3]),
                s[6][4],
                s[6][5],
            ]
        )
        try:
            ax, ay, kc, kx = np.linalg.solve(normal, rhs).tolist()
        except np.linalg.LinAlgError:
            design = np.zeros((2 * n, 4))
            design[:n, :2], design[n:, :2] = 2.0 * columns[:, :2], 2.0 * columns[:, 2:4]
            design[:n, 2], design[n:, 3] = 1.0, 1.0
            target = np.r_[columns[:, 4], columns[:, 5]]
            ax, ay, kc, kx = np.linalg.lstsq(design, target, rcond=None)[0].tolist()
        rc2, rx2 = kc + ax * ax + ay * ay, kx + ax * ax + ay * ay
        if min(rc2, rx2) <= 0.0:
            self.axis = None
            return
        rc, rx = float(np.sqrt(rc2)), float(np.sqrt(rx2))
        # each marker's offset from the axis as a complex number: its length is the radius
        offsets = columns[:, :4] - (ax, ay, ax, ay)
        vc = offsets[:, 0] + 1j * offsets[:, 1]
        vx = offsets[:, 2] + 1j * offsets[:, 3]
        lc, lx = np.abs(vc), np.abs(vx)
        residual = (np.sum((lc - rc) ** 2) + np.sum((lx - rx) ** 2)) / (2 * n)
        if np.sqrt(residual) > AXIS_RESIDUAL_MAX * max(rc, rx):
            self.axis = None
            return
        self.axis, self.radii = np.array([ax, ay]) + origin, (rc, rx)
        # the mean of the unit turns from the circle's direction to the cross's
        self.separation = float(np.angle(np.sum(vx * np.conj(vc) / np.maximum(lc * lx, 1e-12))))

    def radius(self, kind_is_circle: bool) -> float:
        """Distance [px] of the circle (or the cross) from the axis."""
        return self.radii[0] if kind_is_circle else self.radii[1]
