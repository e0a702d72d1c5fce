"""Noise settings from the data: measurement noise from a quiet segment, process noise by
maximum likelihood. Pure numerics; every chosen value is returned so it can be reported.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from ingest.errors import NoiseTuningError

MIN_QUIET_SAMPLES = 10  # fewer samples than this give a sigma uncertain by more than ~25 %
# The quiet segment ends one sample period before the first change of the input: the last
# sample before it may already hold the response (a sensor's latency, a sync offset or a
# logger that stamps the end of its averaging window are each up to about one period).
QUIET_GUARD_PERIODS = 1.0
QUIET_GUARD_RTOL = 1e-6  # of a period: stamps k * dt off by rounding still count as k * dt
ML_SEARCH_DECADES = (-12.0, 3.0)  # log10 range of q / q_equal searched (see maximize_likelihood)
ML_XATOL_DECADES = 0.005  # log10 resolution of the optimum: 1.2 % in q
ML_GRID_DECADES = 0.5  # coarse grid first: gating and level changes make the curve multimodal


@dataclass(frozen=True, kw_only=True)
class LikelihoodResult:
    """The maximum-likelihood value of one process-noise density and how it was found.

    Parameters
    ----------
    value : the chosen density [unit^2 / s^(2m-1)].
    log_likelihood : the filter's log-likelihood at ``value``.
    evaluations : number of filter runs.
    lower, upper : the searched interval; ``at_bound`` is True when the optimum lies on it.
    """

    value: float
    log_likelihood: float
    evaluations: int
    lower: float
    upper: float
    at_bound: bool


def quiet_samples(time: np.ndarray, start_s: float, end_s: float) -> np.ndarray:
    """Which samples at ``time`` [s] are in the quiet segment from ``start_s`` up to a change at
    ``end_s``: the half-open [start_s, end_s - guard), guard = QUIET_GUARD_PERIODS median sample
    periods. A sample at the change is never in it, nor the last one before it (on a regular
    grid exactly one sample before the change is left out, wherever the change falls).
    """
    t = np.asarray(time, dtype=float)
    period = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    end = end_s - QUIET_GUARD_PERIODS * (1.0 + QUIET_GUARD_RTOL) * period
    return (t >= start_s) & (t < end)


def quiet_segment_sigma(
    time: np.ndarray, values: np.ndarray, *, start_s: float, end_s: float, what: str = "channel"
) -> float:
    """1-sigma white noise of ``values`` in the quiet segment before a change at ``end_s`` [s].

    The segment is `quiet_samples`: from ``start_s`` up to one sample period before ``end_s``
    (half-open). It may hold a constant or a slow linear drift, so a straight line is fitted
    and the residual standard deviation is returned with 2 degrees of freedom removed.

    Raises
    ------
    NoiseTuningError
        If the segment holds fewer than MIN_QUIET_SAMPLES finite samples, or no noise.
    """
    t, x = np.asarray(time, dtype=float), np.asarray(values, dtype=float)
    inside = quiet_samples(t, start_s, end_s) & np.isfinite(x)
    count = int(inside.sum())
    if count < MIN_QUIET_SAMPLES:
        raise NoiseTuningError(
            f"{what}: quiet segment {start_s!r}..{end_s!r} s: expected at least "
            f"{MIN_QUIET_SAMPLES} finite samples, found {count}"
        )
    ts, xs = t[inside], x[inside]
    design = np.column_stack([np.ones(count), ts - ts.mean()])
    coef, *_ = np.linalg.lstsq(design, xs, rcond=None)
    residual = xs - design @ coef
    sigma = math.sqrt(float(residual @ residual) / (count - 2))
    if not sigma > 0:
        raise NoiseTuningError(f"{what}: quiet segment {start_s!r}..{end_s!r} s is constant")
    return sigma


def maximize_likelihood(
    log_likelihood: Callable[[float], float], q_equal: float
) -> LikelihoodResult:
    """The density q that maximises ``log_likelihood(q)``, searched on a log scale.

    ``q_equal`` is the density at which one step's process noise equals the measurement
    variance (q dt^(2m-1) = r); the search covers
    ``q_equal * 10**ML_SEARCH_DECADES``: a grid every ML_GRID_DECADES first (far from the
    optimum, gating and level changes make the curve flat and bumpy), then a bounded Brent
    search in log10 q over the grid cells either side of the best grid point.
    """
    if not (math.isfinite(q_equal) and q_equal > 0):
        raise NoiseTuningError(f"likelihood search: q_equal must be positive, found {q_equal!r}")
    lo, hi = (math.log10(q_equal) + d for d in ML_SEARCH_DECADES)
    calls = [0]

    def cost(log_q: float) -> float:
        calls[0] += 1
        value = log_likelihood(10.0**log_q)
        return -value if math.isfinite(value) else math.inf

    grid = np.arange(lo, hi + 0.5 * ML_GRID_DECADES, ML_GRID_DECADES)
    best = int(np.argmin([cost(g) for g in grid]))
    a, b = grid[max(best - 1, 0)], grid[min(best + 1, grid.size - 1)]
    found = minimize_scalar(
        cost, bounds=(a, b), method="bounded", options={"xatol": ML_XATOL_DECADES}
    )
    log_q = float(found.x)
    at_bound = min(log_q - lo, hi - log_q) < 2 * ML_XATOL_DECADES
    return LikelihoodResult(
        value=10.0**log_q,
        log_likelihood=-float(found.fun),
        evaluations=calls[0],
        lower=10.0**lo,
        upper=10.0**hi,
        at_bound=at_bound,
    )
