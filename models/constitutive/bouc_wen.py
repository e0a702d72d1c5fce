"""Bouc hysteresis with intrinsic time (seed 002 eqs 11-13): the SMA muscle's force law.

With input u (muscle displacement [m]) and output w (force [N])::

    w = A0 u + z,    dz = A du - beta z dtheta,    dtheta = |du|          (eqs 11-12)

i.e. Bouc-Wen with n = 1 and gamma = 0, with the kernel mu(theta) = A exp(-beta theta) (eq 13)
and the fixes of SEED_NOTES B 2.1 (A = B2^2/D2, beta = D2/b2, A0 = C2 - B2^2/D2 >= 0). The law
is linear in z along theta, so on a monotone branch of direction s = sign(du)::

    z = s A/beta + (z0 - s A/beta) exp(-beta |u - u0|)

which is exact for any input that is monotone between consecutive samples (a held or linearly
interpolated protocol sampled at its break points). The stabilised loop between u_min and
u_max = u_min + Delta has z* = (A/beta) tanh(beta Delta / 2) at its tips and area
2 (A/beta) Delta - 2 (z* + A/beta)(1 - exp(-beta Delta)) / beta.

References
----------
.. [1] R. Bouc, Acustica 24 (1971) 16-25; seed 002 eqs 11-13; SEED_NOTES B 2.1, 2.3.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from models.errors import ParameterError


def check_bouc(A0: float, A: float, beta: float) -> None:
    """Raise ParameterError unless A0 >= 0, A > 0 and beta > 0 (eqs 8 and 13)."""
    for name, value, ok in (("A0", A0, A0 >= 0.0), ("A", A, A > 0.0), ("beta", beta, beta > 0.0)):
        if not (math.isfinite(value) and ok):
            bound = ">= 0" if name == "A0" else "> 0"
            raise ParameterError(f"parameter '{name}': must be {bound}, found {value!r}")


@njit(cache=True)
def branch_z(z0: float, du: float, A: float, beta: float) -> float:
    """z [N] after a monotone input change ``du`` [m] from ``z0`` (exact solution of eq 12)."""
    if du == 0.0:
        return z0
    limit = A / beta if du > 0.0 else -A / beta
    return limit + (z0 - limit) * math.exp(-beta * abs(du))


@njit(cache=True)
def hysteretic_path(u: np.ndarray, z0: float, A: float, beta: float) -> np.ndarray:
    """z at every sample of ``u`` [m], exact when u is monotone between consecutive samples."""
    z = np.empty(u.size)
    z[0] = z0
    for k in range(1, u.size):
        z[k] = branch_z(z[k - 1], u[k] - u[k - 1], A, beta)
    return z


def muscle_force(u: np.ndarray, A0: float, A: float, *, beta: float, z0: float = 0.0) -> np.ndarray:
    """Force w = A0 u + z [N] along the displacement history ``u`` [m] (eq 12).

    Parameters
    ----------
    u : displacement samples [m]; the path between samples is taken as monotone.
    A0 : hardening stiffness [N/m], >= 0.
    A : hysteretic stiffness [N/m], > 0.
    beta : hysteretic decay rate [1/m], > 0.
    z0 : hysteretic force at the first sample [N] (0: virgin material).
    """
    check_bouc(A0, A, beta)
    u = np.ascontiguousarray(u, dtype=np.float64)
    return A0 * u + hysteretic_path(u, float(z0), A, beta)


def first_loading_force(u: np.ndarray, A0: float, A: float, *, beta: float) -> np.ndarray:
    """Virgin loading from u = 0, z = 0 to u >= 0 [m]: w = A0 u + (A/beta)(1 - exp(-beta u))."""
    u = np.asarray(u, dtype=np.float64)
    return A0 * u - (A / beta) * np.expm1(-beta * u)


def calibrate_A(force: float, u: float, A0: float, *, beta: float) -> float:
    """A [N/m] such that virgin loading to ``u`` [m] gives ``force`` [N] (SEED_NOTES B 2.2, CAL)."""
    A = -beta * (force - A0 * u) / math.expm1(-beta * u)
    if not A > 0.0:
        raise ParameterError(
            f"parameter 'A': {force!r} N at {u!r} m needs A > 0 with A0 = {A0!r} N/m, found {A!r}"
        )
    return A


def stabilised_tip(delta: float, A: float, beta: float) -> float:
    """z* [N] at the tips of the stabilised loop of amplitude ``delta`` = u_max - u_min [m]."""
    return A / beta * math.tanh(beta * delta / 2.0)


def loop_area(delta: float, A: float, beta: float) -> float:
    """Energy dissipated per stabilised cycle [J] (N*m) for an input range ``delta`` [m]."""
    tip = stabilised_tip(delta, A, beta)
    return 2.0 * A / beta * delta + 2.0 * (tip + A / beta) * math.expm1(-beta * delta) / beta


def tangent_stiffness(z: float, direction: float, A0: float, *, A: float, beta: float) -> float:
    """dw/du [N/m] at state ``z`` when u moves in ``direction`` (+1 or -1): A0 + A - s beta z."""
    return A0 + A - math.copysign(1.0, direction) * beta * z
