"""Measurement noise estimated from the data itself (pure numerics on arrays).

Until the Kalman stage gives per-sample sigmas, each channel is weighted by a robust estimate
of its white noise from second differences: for a signal that is smooth on the scale of the
sample spacing, d2 = x[i+1] - 2 x[i] + x[i-1] is dominated by the noise, with variance 6 sigma^2.
The median absolute deviation makes steps and spikes count as outliers, not noise.
"""

from __future__ import annotations

import math

import numpy as np

MAD_TO_SIGMA = 1.4826  # sigma of a normal distribution per unit median absolute deviation


def estimate_noise_sigma(values: np.ndarray) -> float:
    """1-sigma white noise of ``values`` from the MAD of second differences.

    A floor of resolution / sqrt(12) (the smallest non-zero step between samples, the
    quantisation of the logger) keeps a quantised, quiet channel from getting zero noise.
    Raises ValueError for fewer than 5 finite samples.
    """
    x = np.asarray(values, dtype=np.float64)
    x = x[np.isfinite(x)]
    if x.size < 5:
        raise ValueError(f"noise estimate needs at least 5 finite samples, found {x.size}")
    d2 = x[2:] - 2.0 * x[1:-1] + x[:-2]
    sigma = MAD_TO_SIGMA * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(6.0)
    steps = np.abs(np.diff(x))
    steps = steps[steps > 0]
    floor = float(steps.min()) / math.sqrt(12.0) if steps.size else 0.0
    sigma = max(sigma, floor)
    if not sigma > 0:
        raise ValueError("noise estimate: the channel is constant; give its sigma in the manifest")
    return sigma
