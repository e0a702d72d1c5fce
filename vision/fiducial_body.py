"""Several fiducials on one rigid body (a board, a sheet) fused into one in-plane pose.

Pure, streaming numerics on corner coordinates (no image, no file). The body's layout (each
marker's four corners in body coordinates) is learned from the frames themselves: the body
frame is the plane coordinates of the first frame in which any of its markers is seen, and a
marker seen later together with known ones is placed by mapping its corners back through that
frame's fitted pose. Each frame's pose is the least-squares 2-D similarity (rotation, scale,
translation; Umeyama 1991) from the layout of the visible markers to their observed corners, so
the body's angle comes from whichever subset is in view.

Angle convention: the body's x axis is that of its reference marker (the first listed id in
view when tracking starts) in the reference frame; the angle is counter-clockwise as seen in
the image (points are turned into y-up complex numbers ``x - i y``), as for one fiducial.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vision.fiducials import fiducial_angle

# Corner positions are no better than pixel quantisation (1/sqrt(12) px per coordinate): the
# same floor as `vision.fiducials.fiducial_angle`, so a chance-small residual of 4 points does not
# give an overconfident sigma.
CORNER_FLOOR_PX = 1.0 / np.sqrt(12.0)
# A marker that the pose of the others places off by more than OUTLIER_SIDES of its own side
# (RMS over its corners) is left out of the fit: a second print of the id elsewhere in view, or
# a mis-decoded id. Perspective alone makes this error up to 1.85 sides on the paroj ArUco
# sheet's oblique views (0.8 median, measured), so only a marker far off the body is caught.
OUTLIER_SIDES = 3.0
# Observations averaged into a marker's layout before the mean becomes a running mean of this
# memory: the layout follows a slow change of the view instead of freezing on the first frames.
LAYOUT_MEMORY = 100


@dataclass(frozen=True, kw_only=True)
class Similarity:
    """``target ~ a * source + b`` with complex a = scale * exp(i rotation), y-up points."""

    a: complex
    b: complex
    rotation: float  # counter-clockwise as seen [rad]
    residual_px: float  # RMS residual per coordinate, floored at CORNER_FLOOR_PX [px]
    rotation_sigma: float  # 1-sigma of ``rotation`` [rad]


def _complex(points: np.ndarray) -> np.ndarray:
    """(n, 2) image-sense points (y down) -> y-up complex numbers."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return p[:, 0] - 1j * p[:, 1]


def _points(z: np.ndarray) -> np.ndarray:
    return np.column_stack([z.real, -z.imag])


def fit_similarity(source: np.ndarray, target: np.ndarray) -> Similarity:
    """Least-squares similarity taking (n, 2) ``source`` points to ``target`` points, n >= 3.

    For noise of sigma per target coordinate, the rotation's variance is
    sigma^2 / sum |target - mean|^2; sigma is estimated from the residuals with 2n - 4
    degrees of freedom and floored at CORNER_FLOOR_PX.
    """
    s, t = _complex(source), _complex(target)
    if s.size < 3 or s.size != t.size:
        raise ValueError(f"expected >= 3 matching points, found {s.size} and {t.size}")
    s0, t0 = s - s.mean(), t - t.mean()
    a = complex(np.vdot(s0, t0) / np.vdot(s0, s0).real)  # vdot conjugates its first argument
    b = complex(t.mean() - a * s.mean())
    residual = t - (a * s + b)
    dof = 2 * s.size - 4
    rms = float(np.sqrt(np.sum(np.abs(residual) ** 2) / dof)) if dof > 0 else 0.0
    sigma_px = max(rms, CORNER_FLOOR_PX)
    spread = float(np.sqrt(np.sum(np.abs(t0) ** 2)))
    return Similarity(
        a=a,
        b=b,
        rotation=float(np.angle(a)),
        residual_px=sigma_px,
        rotation_sigma=sigma_px / spread,
    )


@dataclass(frozen=True, kw_only=True)
class BodyPose:
    """The body's in-plane angle in one frame and what it was measured from."""

    angle: float  # [rad], wrapped to (-pi, pi]
    sigma: float  # [rad]
    used: tuple[int, ...]  # ids whose corners entered the fit
    residual_px: float  # RMS corner residual [plane units, px without a mapping]


class RigidBody:
    """Learn a rigid layout of fiducials and measure the body's angle from any visible subset.

    Parameters
    ----------
    ids : the body's marker ids; the first in view when tracking starts is the reference.
    """

    def __init__(self, ids: tuple[int, ...]) -> None:
        self.ids = tuple(ids)
        self.layout: dict[int, np.ndarray] = {}  # id -> (4, 2) corners, body coordinates
        self.seen: dict[int, int] = {}  # observations averaged into each layout
        self.reference_angle: float | None = None

    def _start(self, corners: dict[int, np.ndarray]) -> None:
        for marker_id in self.ids:
            if marker_id in corners:
                self.layout[marker_id] = np.array(corners[marker_id], dtype=np.float64)
                self.seen[marker_id] = 1
        reference = next(i for i in self.ids if i in corners)
        self.reference_angle = fiducial_angle(self.layout[reference])[0]

    def _fit(self, corners: dict[int, np.ndarray], ids: list[int]) -> Similarity:
        source = np.concatenate([self.layout[i] for i in ids])
        target = np.concatenate([corners[i] for i in ids])
        return fit_similarity(source, target)

    def _rms(self, corners: dict[int, np.ndarray], marker_id: int, fit: Similarity) -> float:
        mapped = fit.a * _complex(self.layout[marker_id]) + fit.b
        return float(np.sqrt(np.mean(np.abs(_complex(corners[marker_id]) - mapped) ** 2)))

    def _without_outlier(
        self, corners: dict[int, np.ndarray], ids: list[int], fit: Similarity
    ) -> tuple[list[int], Similarity]:
        """Leave out the one marker that the others' pose places far off, if there is one.

        Each marker is predicted by the fit of the others (a least-squares fit with it would
        spread its error over all); the worst is an outlier when its RMS error exceeds
        OUTLIER_SIDES of its side.
        """
        if len(ids) < 3:
            return ids, fit
        worst, worst_sides, worst_fit = None, 0.0, fit
        for k, marker_id in enumerate(ids):
            others = ids[:k] + ids[k + 1 :]
            fit_others = self._fit(corners, others)
            z = _complex(corners[marker_id])
            side = np.sqrt(abs(np.imag(np.vdot(z, np.roll(z, -1)))) / 2.0)  # shoelace area
            sides = self._rms(corners, marker_id, fit_others) / side
            if sides > worst_sides:
                worst, worst_sides, worst_fit = k, sides, fit_others
        if worst_sides > OUTLIER_SIDES:
            return ids[:worst] + ids[worst + 1 :], worst_fit
        return ids, fit

    def _learn(self, corners: dict[int, np.ndarray], fit: Similarity, used: list[int]) -> None:
        """Average the frame's markers, mapped back to body coordinates, into the layout."""
        for marker_id, points in corners.items():
            if marker_id in self.layout and marker_id not in used:
                continue  # an outlier of this frame
            body = _points((_complex(points) - fit.b) / fit.a)
            count = min(self.seen.get(marker_id, 0) + 1, LAYOUT_MEMORY)
            old = self.layout.get(marker_id, body)
            self.layout[marker_id] = old + (body - old) / count
            self.seen[marker_id] = count

    def update(self, corners: dict[int, np.ndarray]) -> BodyPose | None:
        """Pose from this frame's corners (id -> (4, 2) plane points); None when none is known.

        Markers of other ids are ignored; a marker of the body not yet in the layout is added
        from the pose of the known ones.
        """
        corners = {i: np.asarray(c, np.float64).reshape(4, 2) for i, c in corners.items()}
        corners = {i: c for i, c in corners.items() if i in self.ids}
        if not corners:
            return None
        if self.reference_angle is None:
            self._start(corners)
        known = [i for i in self.ids if i in corners and i in self.layout]
        if not known:
            return None
        fit = self._fit(corners, known)
        used, fit = self._without_outlier(corners, known, fit)
        self._learn(corners, fit, used)
        angle = float(np.angle(np.exp(1j * (self.reference_angle + fit.rotation))))
        return BodyPose(
            angle=angle, sigma=fit.rotation_sigma, used=tuple(used), residual_px=fit.residual_px
        )
