"""Measurement noise estimated from the data itself (pure numerics on arrays).

Until the Kalman stage gives per-sample sigmas, each channel is weighted by a robust estimate
of its white noise from second differences: for a signal that is smooth on the scale of the
sample spacing, d2 = x[i+1] - 2 x[i] + x[i-1] is dominated by the noise, with variance 6 sigma^2.
The median absolute deviation makes steps and spikes count as outliers, not noise.
"""

from __future__ import annotations

import math

import numpy as np

from ingest.errors import NoiseEstimateError

MIN_NOISE_SAMPLES = 5  # the second differences need 3; their median wants a few more
MAD_TO_SIGMA = 1.4826  # sigma of a normal distribution per unit median absolute deviation


def noise_problem(values: np.ndarray, unit: str = "") -> str | None:
    """Why no noise can be estimated from ``values`` [``unit``] (too few finite samples, or all
    the same: a constant channel), or None when `estimate_noise_sigma` gives a positive sigma."""
    x = np.asarray(values, dtype=np.float64)
    x = x[np.isfinite(x)]
    if x.size < MIN_NOISE_SAMPLES:
        return f"noise estimate needs at least {MIN_NOISE_SAMPLES} finite samples, found {x.size}"
    if np.all(x == x[0]):
        value = f"{float(x[0])!r} {unit}".strip()
        return f"the channel is constant (every sample is {value})"
    return None


def estimate_noise_sigma(values: np.ndarray) -> float:
    """1-sigma white noise of ``values`` from the MAD of second differences.

    A floor of resolution / sqrt(12) (the smallest non-zero step between samples, the
    quantisation of the logger) keeps a quantised, quiet channel from getting zero noise, so
    the sigma is positive unless every sample is the same.

    Raises
    ------
    NoiseEstimateError
        For fewer than MIN_NOISE_SAMPLES finite samples, or a constant channel (`noise_problem`).
    """
    problem = noise_problem(values)
    if problem is not None:
        raise NoiseEstimateError(f"{problem}; give its sigma in the manifest")
    x = np.asarray(values, dtype=np.float64)
    x = x[np.isfinite(x)]
    d2 = x[2:] - 2.0 * x[1:-1] + x[:-2]
    sigma = MAD_TO_SIGMA * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(6.0)
    steps = np.abs(np.diff(x))
    steps = steps[steps > 0]
    floor = float(steps.min()) / math.sqrt(12.0) if steps.size else 0.0
    sigma = max(sigma, floor)  # > 0 unless the smallest step underflows in the division
    if not sigma > 0:
        raise NoiseEstimateError(f"noise estimate: found {sigma!r}; give its sigma in the manifest")
    return sigma
