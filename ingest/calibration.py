"""Sensor calibration curves: ``value = p(raw)``, a polynomial fitted to known points by least
squares (`numpy.polynomial.Polynomial.fit`), or a given scale and offset.

Numerics only, no I/O. The curve works in whatever units its points are in; the caller decides
what they are (`ingest.sensors` applies it in the channel's declared unit, then converts to SI).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Polynomial


@dataclass(frozen=True, kw_only=True)
class CalibrationCurve:
    """A calibration ``value = polynomial(raw)`` and, when fitted, how well it fits its points.

    Parameters
    ----------
    polynomial : the curve (numpy's Polynomial, with its own domain mapping for conditioning).
    degree : its degree (1: a straight line).
    n_points : the known points it was fitted to (0 for a given scale and offset).
    residual_rms : root of the mean squared residual over the points, in the value unit
        (None for a given scale and offset).
    raw_range : the smallest and largest raw reading of the points (None without points).
    """

    polynomial: Polynomial
    degree: int
    n_points: int = 0
    residual_rms: float | None = None
    raw_range: tuple[float, float] | None = None

    def __call__(self, raw: np.ndarray) -> np.ndarray:
        """The calibrated values of ``raw`` as a new float64 array (NaN stays NaN)."""
        x = np.asarray(raw, dtype=np.float64)
        if self.degree == 1:
            offset, scale = self.polynomial.convert().coef
            values = scale * x
            values += offset  # in place: one new array, not two
            return values
        # Horner's scheme in the polynomial's mapped domain, in place (two arrays in all).
        shift, factor = self.polynomial.mapparms()
        u = factor * x
        u += shift
        coef = self.polynomial.coef
        values = np.full_like(u, coef[-1])
        for c in coef[-2::-1]:
            values *= u
            values += c
        return values

    @property
    def mean_slope(self) -> float:
        """d value / d raw averaged over the points' raw range (the scale of a straight line).

        A raw noise amplitude times this is the value's noise amplitude.
        """
        if self.degree == 1 or self.raw_range is None:
            return float(self.polynomial.convert().coef[1])
        low, high = self.raw_range
        return float((self.polynomial(high) - self.polynomial(low)) / (high - low))

    def count_outside(self, raw: np.ndarray) -> int:
        """How many finite raw readings lie outside the points' raw range (extrapolated)."""
        if self.raw_range is None:
            return 0
        x = np.asarray(raw, dtype=np.float64)
        low, high = self.raw_range
        return int(np.count_nonzero((x < low) | (x > high)))


def linear_calibration(scale: float, offset: float = 0.0) -> CalibrationCurve:
    """The curve ``value = scale * raw + offset`` of a given scale and offset."""
    return CalibrationCurve(polynomial=Polynomial([offset, scale]), degree=1)


def fit_calibration_curve(
    raw: np.ndarray, known: np.ndarray, *, degree: int = 1
) -> CalibrationCurve:
    """Least-squares polynomial of ``degree`` through the points ``(raw[i], known[i])``.

    Raises
    ------
    ValueError
        A degree below 1, points of unequal length, or fewer distinct raw readings than
        the degree + 1 coefficients (``degree >= number of points`` is refused).
    """
    x = np.asarray(raw, dtype=np.float64)
    y = np.asarray(known, dtype=np.float64)
    if not isinstance(degree, int | np.integer) or degree < 1:
        raise ValueError(f"degree must be a whole number >= 1, found {degree!r}")
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError(
            f"expected as many raw readings as known values, found {x.shape} and {y.shape}"
        )
    if x.size <= degree:
        raise ValueError(
            f"degree {degree} needs at least {degree + 1} points, found {x.size}; "
            "give more points or a lower degree"
        )
    distinct = np.unique(x).size
    if distinct <= degree:
        raise ValueError(
            f"degree {degree} needs at least {degree + 1} distinct raw readings, found {distinct}"
        )
    polynomial = Polynomial.fit(x, y, degree)
    residual = y - polynomial(x)
    return CalibrationCurve(
        polynomial=polynomial,
        degree=int(degree),
        n_points=int(x.size),
        residual_rms=float(np.sqrt(np.mean(residual**2))),
        raw_range=(float(x.min()), float(x.max())),
    )
