"""95 % profile-likelihood intervals of parameters fitted through a transform (the upper end Af
of an ordered pair, fitted through its position above As).

``lmfit.conf_interval`` profiles only the parameters it varies directly. An upper end such as Af
is a function of two varied ones, so here it is profiled with the same criterion: Af is fixed
at a trial value v, everything else is refitted (``refit(v)``, which keeps As below v by its
bound), and the F-test of that fit against the best one gives the probability; the interval
ends are where it reaches 0.95 (bracketed by stepping out in standard errors, then found by
Brent's method). An end that the probability does not reach within the bounds is the bound.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from lmfit.confidence import f_compare
from scipy.optimize import brentq

LEVEL = 0.95
STEP_SIGMAS = (1.0, 2.0, 4.0, 8.0, 16.0)  # trial distances of the bracket, in standard errors
X_TOLERANCE = 1e-3  # of an interval end, in standard errors


def profile_interval(
    refit: Callable[[float], Any],
    *,
    best: Any,
    centre: float,
    sigma: float | None,
    bounds: tuple[float, float],
    name: str,
) -> tuple[list[float], bool]:
    """[lo, hi] of ``name`` at 95 %, and whether an end stopped at a bound of ``bounds``.

    ``refit(value)`` is the lmfit result of the fit with ``name`` fixed at ``value``; ``best``
    the best fit, ``centre`` its value of ``name`` and ``sigma`` its standard error.
    """
    if not (sigma and math.isfinite(sigma) and sigma > 0):
        raise ValueError(f"'{name}' has no standard error to start its profile from")

    def excess(value: float) -> float:
        return f_compare(best, refit(value)) - LEVEL

    ends, at_bound = [], False
    for direction, bound in ((-1.0, bounds[0]), (1.0, bounds[1])):
        inner, end = centre, None
        for k in STEP_SIGMAS:
            trial = centre + direction * k * sigma
            if direction * (trial - bound) >= 0:
                trial = bound
            if excess(trial) >= 0:
                end = brentq(excess, inner, trial, xtol=X_TOLERANCE * sigma)
                break
            if trial == bound:
                break
            inner = trial
        if end is None:
            end, at_bound = (bound if direction * (inner - bound) < 0 else inner), True
        ends.append(float(end))
    return ends, at_bound
