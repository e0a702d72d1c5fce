"""95 % profile-likelihood intervals of parameters fitted through a positive width (Af = As + w).

``lmfit.conf_interval`` profiles only the parameters it varies directly. An ordered parameter
such as Af is an expression of two varied ones, so here it is profiled by hand with the same
criterion: Af is fixed at a trial value v, the width becomes the expression ``v - As`` (As kept
below v by its upper bound), everything else is refitted, and the F-test of that fit against
the best one gives the probability; the interval ends are where it reaches 0.95 (bracketed by
stepping out in standard errors, then found by Brent's method). An end that the probability
does not reach within the parameter's bounds is the bound itself.
"""

from __future__ import annotations

import math
from typing import Any

import lmfit
from lmfit.confidence import f_compare
from scipy.optimize import brentq

LEVEL = 0.95
STEP_SIGMAS = (1.0, 2.0, 4.0, 8.0, 16.0)  # trial distances of the bracket, in standard errors
X_TOLERANCE = 1e-3  # of an interval end, in standard errors


def _refit_at(minimizer: lmfit.Minimizer, best: Any, name: str, lower: str, width: str,
              value: float) -> Any:  # fmt: skip
    """The fit with ``name`` fixed at ``value`` (its width the expression value - lower)."""
    params = best.params.copy()
    floor = params[width].min
    params[name].set(value=value, vary=False, expr="")
    params[width].set(expr=f"{name} - {lower}")
    params[lower].set(max=min(params[lower].max, value - floor))
    params[lower].set(value=min(params[lower].value, params[lower].max))
    return lmfit.Minimizer(minimizer.userfcn, params).minimize(method="least_squares")


def profile_interval(minimizer: lmfit.Minimizer, best: Any, name: str, lower: str, width: str,
                     bounds: tuple[float, float]) -> tuple[list[float], bool]:  # fmt: skip
    """[lo, hi] of ``name`` at 95 %, and whether an end stopped at a bound of ``bounds``."""
    centre, sigma = best.params[name].value, best.params[name].stderr
    if not (sigma and math.isfinite(sigma) and sigma > 0):
        raise ValueError(f"'{name}' has no standard error to start its profile from")

    def excess(value: float) -> float:
        return f_compare(best, _refit_at(minimizer, best, name, lower, width, value)) - LEVEL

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
