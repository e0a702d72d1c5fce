"""Cam angle from marker positions: relative to the datum line, unwrapped, with 1-sigma.

Pure, streaming numerics (one frame at a time). Directions are positive counter-clockwise as
seen in the image (x right, y down), so a direction (dx, dy) has angle atan2(-dy, dx); with a
plane mapping the same holds in the cam plane, which keeps the image's handedness.

Convention of the drawn-shape layout (``ShapeAngleEstimator``, DESIGN.md): the cam angle is the
direction of the line from the cross to the circle (the circle marks the cam's nose) minus the
direction of the datum line from square_0 (the follower with the smaller image x when the
tracks start: the left one) to square_1, positive counter-clockwise as seen in the image. 0
means the circle points the way the datum runs (towards square_1); +90 deg, the circle points
up the image when the datum runs to the right. The circle and the cross are told apart, so the
angle is defined over a whole turn; it is unwrapped from its first tracked frame, whose value
is taken in [-90, 270) deg (FIRST_BRANCH_LOW): a cam at rest near 0 or near 180 deg reads the
same in every run, whatever the noise (only a start within noise of -90 deg could go either
way; a sensor's ``zero:``/``offset:`` moves the reading anywhere).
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
# Lower end of the branch of the first unwrapped shape angle [rad]: [-90, 270) deg keeps the
# two usual rest positions, 0 and 180 deg, a quarter turn from the cut.
FIRST_BRANCH_LOW = -np.pi / 2.0
# Datum samples taken before the first robust (median) estimate; until then their median is used.
DATUM_WARMUP = 5
# A datum sample farther than this many of its sigmas from the estimate is an outlier (a
# follower mistaken, partly hidden, or one square of a swapped pair): left out.
DATUM_GATE = 5.0
# Consecutive outliers after which the datum is estimated afresh (the camera was moved).
DATUM_RESTART = 30
# The unwrapper extrapolates the last rate across a gap only as long as the cam's last
# acceleration could have taken it at most this far [rad] off the constant-rate path (a quarter
# of the half turn at which the branch would be missed); beyond that the rate seen before the
# gap says nothing, and the cam is taken to have stopped.
EXTRAPOLATION_SLACK = np.pi / 4.0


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
    """Unwrap an angle online, predicting across gaps with the last angular rate.

    The prediction runs at the last rate for at most sqrt(2 EXTRAPOLATION_SLACK / a), a the
    larger of the last two accelerations seen: a cam turning steadily is followed across a
    long gap, a cam caught in a step (which ends within a few frames) is not sent round
    another turn by a rate it has long stopped having.

    ``first_low`` [rad], when given, puts the first value in [first_low, first_low + 2 pi)
    instead of leaving it as given.
    """

    def __init__(self, first_low: float | None = None) -> None:
        self.first_low = first_low
        self.last: float | None = None
        self.last_time = 0.0
        self.rate = 0.0  # [rad/s] over the last step
        self.last_step = 0.0  # [s] that step's length
        self.accelerations = (0.0, 0.0)  # [rad/s^2] the last two, magnitudes

    def horizon(self, dt: float) -> float:
        """Part of a gap of ``dt`` [s] over which the last rate is extrapolated [s]."""
        acceleration = max(self.accelerations)
        if acceleration <= 0.0:
            return dt
        return min(dt, float(np.sqrt(2.0 * EXTRAPOLATION_SLACK / acceleration)))

    def update(self, time: float, raw: float) -> float:
        """Return the unwrapped angle [rad] closest to the prediction at ``time`` [s]."""
        if self.last is None:
            value = float(raw)
            if self.first_low is not None:
                value = self.first_low + (value - self.first_low) % (2.0 * np.pi)
        else:
            dt = time - self.last_time
            predicted = self.last + self.rate * self.horizon(dt)
            value = predicted + float(wrap(raw - predicted))
            if dt > 0:
                rate = (value - self.last) / dt
                if self.last_step > 0:  # rates are means over their steps: mid-step to mid-step
                    change = abs(rate - self.rate) / (0.5 * (dt + self.last_step))
                    self.accelerations = (self.accelerations[1], change)
                self.rate, self.last_step = rate, dt
        self.last, self.last_time = value, time
        return value


class DatumEstimator:
    """Direction of the datum line (square_0 -> square_1), estimated over the clip.

    The followers slide along one guide, so the line through them keeps its direction while
    they move: each frame with both squares gives one sample with its own sigma, and the
    estimate is the inverse-variance weighted mean of the samples that agree with it (the
    median of the first DATUM_WARMUP before that). It holds while a follower is missing.
    """

    def __init__(self) -> None:
        self._reset()

    def _reset(self) -> None:
        self.reference: float | None = None  # [rad] samples are kept relative to it
        self.warmup: list[tuple[float, float]] = []
        self.weight = 0.0  # sum of 1 / sigma^2 [1/rad^2]
        self.weighted = 0.0  # sum of (sample - reference) / sigma^2
        self.floor = 0.0  # [rad] systematic part, which no averaging removes
        self.rejected = 0

    @property
    def known(self) -> bool:
        return self.reference is not None

    @property
    def angle(self) -> float:
        """Current estimate [rad], counter-clockwise as seen."""
        if self.weight > 0.0:
            return float(wrap(self.reference + self.weighted / self.weight))
        return float(self.reference)

    @property
    def sigma(self) -> float:
        """1-sigma of the estimate [rad]."""
        if self.weight > 0.0:
            return float(np.hypot(1.0 / np.sqrt(self.weight), self.floor))
        return float(np.median([s for _, s in self.warmup])) if self.warmup else np.inf

    def update(self, angle: float, sigma: float, floor: float = 0.0) -> bool:
        """Add one sample (direction [rad], its 1-sigma and systematic floor [rad]).

        Returns False when the sample was left out as an outlier.
        """
        if self.weight == 0.0:
            self.warmup.append((angle, sigma))
            first = self.warmup[0][0]
            offsets = [float(wrap(a - first)) for a, _ in self.warmup]
            self.reference = float(wrap(first + np.median(offsets)))
            if len(self.warmup) >= DATUM_WARMUP:
                for a, s in self.warmup:  # the samples that agree with the median start the mean
                    if abs(float(wrap(a - self.reference))) <= DATUM_GATE * s:
                        self._add(a, s, floor)
                self.warmup = []
            return True
        if abs(float(wrap(angle - self.angle))) > DATUM_GATE * np.hypot(sigma, self.sigma):
            self.rejected += 1
            if self.rejected >= DATUM_RESTART:
                self._reset()
            return False
        self.rejected = 0
        self._add(angle, sigma, floor)
        return True

    def _add(self, angle: float, sigma: float, floor: float) -> None:
        offset = float(wrap(angle - self.reference))
        w = 1.0 / max(sigma, 1e-12) ** 2
        self.weight += w
        self.weighted += w * offset
        self.floor = max(self.floor, floor)


class ShapeAngleEstimator:
    """Cam angle of the cross -> circle line against the datum line (module docstring).

    Sigma is propagated, not fitted: each centroid's 1-sigma (``vision.blob_measure``, in the
    units of the points given) moves the cam line's direction by sigma / L across it, so
    sigma_cam = hypot(sigma_circle, sigma_cross) / L; the datum's own sigma adds in quadrature.
    """

    def __init__(self) -> None:
        self.unwrapper = Unwrapper(first_low=FIRST_BRANCH_LOW)

    def update(
        self,
        time: float,
        circle: np.ndarray,
        cross: np.ndarray,
        *,
        sigmas: tuple[float, float],
        datum: tuple[float, float],
    ) -> tuple[float, float]:
        """Return (angle [rad], sigma [rad]) of one frame.

        ``sigmas`` are the circle's and the cross's centroid 1-sigma (units of the points);
        ``datum`` is the datum line's (direction [rad], 1-sigma [rad]).
        """
        cam_length = float(np.hypot(*(np.asarray(cross) - circle)))
        raw = float(wrap(direction_angle(cross, circle) - datum[0]))
        sigma_cam = float(np.hypot(*sigmas)) / cam_length
        return self.unwrapper.update(time, raw), float(np.hypot(sigma_cam, datum[1]))
