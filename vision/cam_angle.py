"""Cam angle from marker positions: relative to the datum line, unwrapped, with 1-sigma.

Pure, streaming numerics (one frame at a time). Angles follow DESIGN.md: positive
counter-clockwise as seen in the image (x right, y down), so a direction (dx, dy) has angle
atan2(-dy, dx).
"""

from __future__ import annotations

import numpy as np

# Before any scatter is seen, a centroid is taken as good to this [px] (a pessimistic prior
# for a sub-pixel centroid of a marker tens of pixels wide).
PRIOR_SIGMA_PX = 0.5
# Samples of scatter needed before the running estimate replaces the prior.
WARMUP_SAMPLES = 5
# Weight of a new squared difference in the running variance: about 50 frames of memory.
SCATTER_GAIN = 1.0 / 50.0
# Differences beyond this many sigma are clipped so one bad frame does not inflate sigma.
SCATTER_CLIP = 5.0


def wrap(angle: float | np.ndarray) -> float | np.ndarray:
    """Wrap to (-pi, pi] [rad]."""
    return -((-np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi)


def direction_angle(start: np.ndarray, end: np.ndarray) -> float:
    """Angle of the direction start -> end [rad], counter-clockwise as seen in the image."""
    d = np.asarray(end, dtype=np.float64) - np.asarray(start, dtype=np.float64)
    return float(np.arctan2(-d[1], d[0]))


class ScatterEstimator:
    """Running 1-sigma of a slowly varying quantity from its frame-to-frame differences.

    For white noise of variance s^2 on a constant, a difference has variance 2 s^2; a slow
    change of the quantity adds little to a one-frame difference.

    Parameters
    ----------
    prior_sigma : sigma returned until WARMUP_SAMPLES differences have been seen.
    circular : wrap differences to (-pi, pi] (for angles).
    """

    def __init__(self, prior_sigma: float, circular: bool = False) -> None:
        self.prior_sigma = prior_sigma
        self.circular = circular
        self.previous: float | None = None
        self.mean_square = 0.0
        self.count = 0

    @property
    def sigma(self) -> float:
        if self.count < WARMUP_SAMPLES:
            return self.prior_sigma
        return float(np.sqrt(self.mean_square / 2.0))

    def update(self, value: float) -> float:
        """Add one sample and return the current sigma."""
        if self.previous is not None:
            step = value - self.previous
            if self.circular:
                step = float(wrap(step))
            square = step * step
            if self.count >= WARMUP_SAMPLES:
                square = min(square, (SCATTER_CLIP * self.sigma) ** 2 * 2.0)
            self.count += 1
            gain = max(1.0 / self.count, SCATTER_GAIN)
            self.mean_square += gain * (square - self.mean_square)
        self.previous = value
        return self.sigma


class Unwrapper:
    """Unwrap an angle online, predicting across gaps with the last angular rate."""

    def __init__(self) -> None:
        self.last: float | None = None
        self.last_time = 0.0
        self.rate = 0.0  # [rad/s]

    def update(self, time: float, raw: float) -> float:
        """Return the unwrapped angle [rad] closest to the prediction at ``time`` [s]."""
        if self.last is None:
            value = float(raw)
        else:
            dt = time - self.last_time
            predicted = self.last + self.rate * dt
            value = predicted + float(wrap(raw - predicted))
            if dt > 0:
                self.rate = (value - self.last) / dt
        self.last, self.last_time = value, time
        return value


class ShapeAngleEstimator:
    """Cam angle from the circle -> cross line against the square_0 -> square_1 datum line.

    Sigma combines the cam line's direction noise, taken from the scatter of the circle-cross
    separation L (isotropic centroid noise moves the line's end across it as much as along
    it: sigma_cam = sigma_L / L), and the scatter of the datum line's own angle.
    """

    def __init__(self, prior_sigma: float = PRIOR_SIGMA_PX) -> None:
        self.separation = ScatterEstimator(prior_sigma * np.sqrt(2.0))
        self.datum = ScatterEstimator(np.nan, circular=True)
        self.unwrapper = Unwrapper()
        self.prior_sigma = prior_sigma

    def update(
        self,
        time: float,
        circle: np.ndarray,
        cross: np.ndarray,
        square_0: np.ndarray,
        square_1: np.ndarray,
    ) -> tuple[float, float]:
        """Return (angle [rad], sigma [rad]) for one frame with all four markers found."""
        cam_length = float(np.hypot(*(np.asarray(cross) - circle)))
        datum_length = float(np.hypot(*(np.asarray(square_1) - square_0)))
        datum_angle = direction_angle(square_0, square_1)
        raw = float(wrap(direction_angle(circle, cross) - datum_angle))
        sigma_length = self.separation.update(cam_length)
        self.datum.prior_sigma = self.prior_sigma * np.sqrt(2.0) / datum_length
        sigma_datum = self.datum.update(datum_angle)
        sigma = float(np.hypot(sigma_length / cam_length, sigma_datum))
        return self.unwrapper.update(time, raw), sigma
