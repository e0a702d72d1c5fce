"""The cam's turning axis in the image, from the circle and cross positions seen so far.

Both cam markers turn rigidly about the shaft, each on its own circle: the axis A is the
common centre of two circles through the circle's and the cross's past positions, a linear
least-squares fit (|p|^2 = 2 A.p + k, one k per marker); each marker's radius follows from its
k, and the angle between the two markers seen from A is constant. Nothing assumes the shaft to
lie between the markers (eccentric cams). A tilt of the camera makes the circles ellipses
(a few per cent for 15 deg); the tolerances of the search that uses the axis allow for that.
The axis lets a cam marker missed after a sudden step of the cam be found again anywhere on
its own circle, instead of near a prediction that assumed the old speed. It is refitted on
every frame by one compiled kernel (``fit_axis``): as two dozen numpy calls the refit took
0.3 ms of each tracked frame, as one kernel 0.04 ms.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# Frames of circle and cross positions kept (about 4 s at 30 fps).
AXIS_HISTORY = 120
# The fit needs the markers seen over this range of directions [rad] about their middle:
# below it the circles' centre is ill-defined.
AXIS_MIN_TURN = np.radians(10.0)
# Frames before a fit is confirmed: two frames fit any pair of points exactly (four equations,
# four unknowns), so the residual test below says nothing until there are more; five leave six
# degrees of freedom to it. An unconfirmed axis only says where to search for a lost marker;
# predictions turn markers about a confirmed one.
AXIS_MIN_FRAMES = 5
# A fit whose RMS residual exceeds this fraction of the radii is no rigid turn (a mistaken
# marker in the history, or a cam that also moves): the axis is left unknown.
AXIS_RESIDUAL_MAX = 0.05


# Outcomes of fit_axis.
_NO_TURN, _NO_FIT, _FITTED = 0, 1, 2


@njit(cache=True, nogil=True)
def _solve(normal: np.ndarray, rhs: np.ndarray) -> tuple[bool, np.ndarray]:
    """Gaussian elimination with partial pivoting of a small dense system; False when a pivot
    vanishes against the matrix's scale (singular to working precision)."""
    n = rhs.size
    m, v = normal.copy(), rhs.copy()
    scale = 0.0
    for i in range(n):
        for j in range(n):
            scale = max(scale, abs(m[i, j]))
    for col in range(n):
        pivot = col
        for row in range(col + 1, n):
            if abs(m[row, col]) > abs(m[pivot, col]):
                pivot = row
        if not abs(m[pivot, col]) > 1e-13 * scale:
            return False, v
        if pivot != col:
            for j in range(n):
                m[col, j], m[pivot, j] = m[pivot, j], m[col, j]
            v[col], v[pivot] = v[pivot], v[col]
        for row in range(col + 1, n):
            factor = m[row, col] / m[col, col]
            for j in range(col, n):
                m[row, j] -= factor * m[col, j]
            v[row] -= factor * v[col]
    for col in range(n - 1, -1, -1):
        total = v[col]
        for j in range(col + 1, n):
            total -= m[col, j] * v[j]
        v[col] = total / m[col, col]
    return True, v


@njit(cache=True, nogil=True)
def fit_axis(
    points: np.ndarray, min_turn: float, residual_max: float
) -> tuple[int, float, float, float, float, float]:
    """Axis of two rigidly turning points from their (n, 4) history (circle x, y, cross x, y)
    [px], oldest first: (outcome, axis x, axis y, circle radius, cross radius, separation).

    Outcome _NO_TURN: the cam line turned less than ``min_turn`` [rad]; _NO_FIT: no circle
    pair fits (singular, imaginary radius, or an RMS residual beyond ``residual_max`` times the
    radii); _FITTED.
    """
    n = points.shape[0]
    # range of the cam line's direction, unwrapped: the sum of the wrapped frame steps
    turned = low = high = 0.0
    previous = np.arctan2(points[0, 3] - points[0, 1], points[0, 2] - points[0, 0])
    for k in range(1, n):
        phase = np.arctan2(points[k, 3] - points[k, 1], points[k, 2] - points[k, 0])
        turned += (phase - previous + np.pi) % (2.0 * np.pi) - np.pi
        low, high = min(low, turned), max(high, turned)
        previous = phase
    if high - low < min_turn:
        return _NO_TURN, 0.0, 0.0, 0.0, 0.0, 0.0
    ox, oy = points[:, 0].mean(), points[:, 1].mean()  # centred for conditioning
    # |p|^2 = 2 A.p + k, one k per marker: rows (2 x, 2 y, 1, 0) and (2 x, 2 y, 0, 1); the
    # normal equations from the sums of each marker's x, y, xx, xy, yy, z, xz, yz (z = |p|^2)
    normal, rhs = np.zeros((4, 4)), np.zeros(4)
    for marker in range(2):
        sx = sy = sxx = sxy = syy = sz = sxz = syz = 0.0
        for k in range(n):
            x, y = points[k, 2 * marker] - ox, points[k, 2 * marker + 1] - oy
            z = x * x + y * y
            sx += x
            sy += y
            sxx += x * x
            sxy += x * y
            syy += y * y
            sz += z
            sxz += x * z
            syz += y * z
        own = 2 + marker  # this marker's k
        normal[0, 0] += 4.0 * sxx
        normal[0, 1] += 4.0 * sxy
        normal[1, 1] += 4.0 * syy
        normal[0, own] = normal[own, 0] = 2.0 * sx
        normal[1, own] = normal[own, 1] = 2.0 * sy
        normal[own, own] = n
        rhs[0] += 2.0 * sxz
        rhs[1] += 2.0 * syz
        rhs[own] = sz
    normal[1, 0] = normal[0, 1]
    ok, solution = _solve(normal, rhs)
    if not ok:
        return _NO_FIT, 0.0, 0.0, 0.0, 0.0, 0.0
    ax, ay, kc, kx = solution[0], solution[1], solution[2], solution[3]
    rc2, rx2 = kc + ax * ax + ay * ay, kx + ax * ax + ay * ay
    if min(rc2, rx2) <= 0.0:
        return _NO_FIT, 0.0, 0.0, 0.0, 0.0, 0.0
    rc, rx = np.sqrt(rc2), np.sqrt(rx2)
    square, turn_x, turn_y = 0.0, 0.0, 0.0
    for k in range(n):
        cx, cy = points[k, 0] - ox - ax, points[k, 1] - oy - ay
        xx, xy = points[k, 2] - ox - ax, points[k, 3] - oy - ay
        square += (np.hypot(cx, cy) - rc) ** 2 + (np.hypot(xx, xy) - rx) ** 2
        turn = np.arctan2(xy, xx) - np.arctan2(cy, cx)
        turn_x += np.cos(turn)
        turn_y += np.sin(turn)
    if np.sqrt(square / (2 * n)) > residual_max * max(rc, rx):
        return _NO_FIT, 0.0, 0.0, 0.0, 0.0, 0.0
    return _FITTED, ax + ox, ay + oy, rc, rx, np.arctan2(turn_y, turn_x)


class CamAxis:
    """Running least-squares estimate of the cam's axis (image pixels)."""

    def __init__(self) -> None:
        self._buffer = np.empty((2 * AXIS_HISTORY, 4))  # a window slides along it
        self._start, self._count = 0, 0
        self.axis: np.ndarray | None = None  # (2,) [px]
        self.radii = (0.0, 0.0)  # circle's and cross's distance from the axis [px]
        self.separation = np.pi  # direction of the cross minus that of the circle, from A [rad]

    @property
    def history(self) -> np.ndarray:
        """The last AXIS_HISTORY frames' (circle x, y, cross x, y) [px], oldest first (a view)."""
        return self._buffer[self._start : self._start + self._count]

    def add(self, circle: tuple[float, float], cross: tuple[float, float]) -> None:
        """Add one frame's circle and cross centroids [px] and refit."""
        if self._count == AXIS_HISTORY:
            self._start, self._count = self._start + 1, self._count - 1
        if self._start + self._count == len(self._buffer):  # the window reached the end
            self._buffer[: self._count] = self.history
            self._start = 0
        self._buffer[self._start + self._count] = (circle[0], circle[1], cross[0], cross[1])
        self._count += 1
        outcome, ax, ay, rc, rx, separation = fit_axis(
            self.history, AXIS_MIN_TURN, AXIS_RESIDUAL_MAX
        )
        if outcome != _FITTED:
            self.axis = None
            return
        self.axis, self.radii, self.separation = np.array([ax, ay]), (rc, rx), separation

    @property
    def confirmed(self) -> bool:
        """An axis fitted on AXIS_MIN_FRAMES frames or more, which its residual test has
        checked (from fewer it is only a guess, good enough to say where to look)."""
        return self.axis is not None and self._count >= AXIS_MIN_FRAMES

    def radius(self, kind_is_circle: bool) -> float:
        """Distance [px] of the circle (or the cross) from the axis."""
        return self.radii[0] if kind_is_circle else self.radii[1]
