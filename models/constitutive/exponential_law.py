"""Exponential martensite-fraction law with major and minor loops (seed 003 eq 1).

Heating and cooling branches (Ikuta / Dickinson-Wen form, k^H, k^C > 0)::

    R_m^H(T) = R_a^H f_H(T) + R_b^H,    f_H(T) = 1 / (1 + exp(k^H (T - beta^H)))
    R_m^C(T) = R_a^C f_C(T) + R_b^C,    f_C(T) = 1 / (1 + exp(k^C (T - beta^C)))

R_a, R_b hold while the wire keeps heating or keeps cooling and are re-set at every reversal
(T_r, R_r) by the continuity / common-origin / common-limit rules (SEED_NOTES A 2.1):

- heating:  R_b^H = 0 (every heating curve tends to 0),  R_a^H = R_r / f_H(T_r);
- cooling:  R_a^C + R_b^C = 1 (every cooling curve tends to 1),
            R_a^C = (1 - R_r) / (1 - f_C(T_r)).

So on a heating branch R = R_r f_H(T) / f_H(T_r) and on a cooling branch
1 - R = (1 - R_r) (1 - f_C(T)) / (1 - f_C(T_r)); both ratios are evaluated as differences of
softplus terms, so they stay finite where f underflows. Properties (proved in the tests' terms):
R stays in [0, 1]; it is continuous at reversals; |dR/dT| <= k on every branch and <= k/4 on the
major ones; with k^H = k^C and beta^C < beta^H every minor loop lies inside the major loop.

The scalar functions are compiled with numba so device steppers can call them from their loops.

References
----------
.. [1] K. Ikuta, M. Tsukamoto, S. Hirose, IEEE ICRA (1988); seed 003 eq 1; SEED_NOTES A 2.1.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from models.errors import ParameterError

HEATING = 1  # branch codes of the memory state
COOLING = -1


@njit(cache=True)
def softplus(x: float) -> float:
    """log(1 + exp(x)) without overflow."""
    if x > 0.0:
        return x + math.log1p(math.exp(-x))
    return math.log1p(math.exp(x))


@njit(cache=True)
def major_fraction(T: float, k: float, beta: float) -> float:
    """f(T) = 1 / (1 + exp(k (T - beta))) [1]: the major curve of eq 1 (R_a = 1, R_b = 0)."""
    x = k * (T - beta)
    if x > 0.0:
        e = math.exp(-x)
        return e / (1.0 + e)
    return 1.0 / (1.0 + math.exp(x))


@njit(cache=True)
def heating_branch(T: float, T_r: float, R_r: float, k: float, beta: float) -> float:
    """R on the heating branch from the reversal (T_r, R_r): R_r f_H(T) / f_H(T_r)."""
    # f_H(T)/f_H(T_r) = exp(softplus(k (T_r - beta)) - softplus(k (T - beta)))
    return R_r * math.exp(softplus(k * (T_r - beta)) - softplus(k * (T - beta)))


@njit(cache=True)
def cooling_branch(T: float, T_r: float, R_r: float, k: float, beta: float) -> float:
    """R on the cooling branch from (T_r, R_r): 1 - (1 - R_r)(1 - f_C(T)) / (1 - f_C(T_r))."""
    # 1 - f_C(T) = 1 / (1 + exp(-k (T - beta))); the ratio as a softplus difference
    ratio = math.exp(softplus(-k * (T_r - beta)) - softplus(-k * (T - beta)))
    return 1.0 - (1.0 - R_r) * ratio


@njit(cache=True)
def advance(
    T: float,
    T_prev: float,
    R_prev: float,
    branch: int,
    T_r: float,
    R_r: float,
    kH: float,
    betaH: float,
    kC: float,
    betaC: float,
):
    """One update of R with turning-point memory; returns (R, branch, T_r, R_r).

    A rise of T on a cooling branch (or a fall on a heating branch) is a reversal at the
    previous state (T_prev, R_prev), which becomes the new branch's origin. T unchanged keeps
    the branch. Within one call T is taken as monotone from T_prev to T.
    """
    if branch == COOLING and T > T_prev:
        branch, T_r, R_r = HEATING, T_prev, R_prev
    elif branch == HEATING and T < T_prev:
        branch, T_r, R_r = COOLING, T_prev, R_prev
    if branch == HEATING:
        R = heating_branch(T, T_r, R_r, kH, betaH)
    else:
        R = cooling_branch(T, T_r, R_r, kC, betaC)
    return R, branch, T_r, R_r


@njit(cache=True)
def _path(T, R0, kH, betaH, kC, betaC, out):
    R, branch, T_r, R_r = R0, COOLING, T[0], R0
    out[0] = R0
    for i in range(1, T.size):
        R, branch, T_r, R_r = advance(T[i], T[i - 1], R, branch, T_r, R_r, kH, betaH, kC, betaC)
        out[i] = R


def check_exponential_law(*, kH: float, betaH: float, kC: float, betaC: float) -> None:
    """Raise ParameterError unless k_H, k_C > 0 (seed 003: 'in any physical SMA') and all finite."""
    for name, value in (("k_H", kH), ("beta_H", betaH), ("k_C", kC), ("beta_C", betaC)):
        if not math.isfinite(value):
            raise ParameterError(f"parameter '{name}': must be finite, found {value!r}")
    for name, value in (("k_H", kH), ("k_C", kC)):
        if not value > 0.0:
            raise ParameterError(f"parameter '{name}': must be > 0 1/K, found {value!r}")


def fraction_path(
    temperature: np.ndarray, R0: float, *, kH: float, betaH: float, kC: float, betaC: float
) -> np.ndarray:
    """R_m [1] along a temperature history [degC], starting at R0 on a cooling branch.

    The start (T_0, R0) is the first branch origin: a wire that rests at ambient after cooling.
    The history is taken as monotone between consecutive samples.
    """
    check_exponential_law(kH=kH, betaH=betaH, kC=kC, betaC=betaC)
    if not 0.0 <= R0 <= 1.0:
        raise ParameterError(f"initial martensite fraction: expected 0..1, found {R0!r}")
    T = np.ascontiguousarray(temperature, dtype=np.float64)
    out = np.empty(T.size)
    _path(T, float(R0), kH, betaH, kC, betaC, out)
    return out
