"""The unswitched Liang-Rogers rate law of seed 000 (eqs 6-9), in closed form.

Seed 000 integrates the rate form of the Liang-Rogers law (SEED_NOTES A 1.1)::

    (6)  dsigma/dt = D deps/dt + Theta dT/dt + Omega dxi/dt
    (7)  dxi/dt    = -(xi_M/2) (a_A dT/dt + b_A dsigma/dt) sin(a_A (T - As) + b_A sigma)
         a_A = pi/(Af - As),  b_A = -a_A/C_A

With s = -(xi_M/2) sin(phi), phi = a_A (T - As) + b_A sigma, (6)-(7) are linear in the two
rates and solve in closed form (eq 9)::

    dsigma/dt = [D deps/dt + (Theta + Omega s a_A) dT/dt] / (1 - Omega s b_A)
    dxi/dt    = s (a_A dT/dt + b_A dsigma/dt)

There is **no window**: the law transforms at any phi, also outside 0 <= phi <= pi, which is
how the paper's rotations arise (SEED_NOTES A 1.3). The denominator 1 - Omega s b_A can reach
zero (e.g. Omega = -1.12e9 Pa or D = 75e9 Pa at 6 V): the rates then have a pole, and the
caller must stop with a SimulationError instead of stepping across it.

References
----------
.. [1] C. Liang, C. A. Rogers, J. Intell. Mater. Syst. Struct. 1 (1990) 207-234.
.. [2] Kheirikhah, Khodayari, Rabiee, IJMO 1(4) (2011), seed 000, eqs 6-9.
"""

from __future__ import annotations

import math

from numba import njit

# The rates grow as 1/(1 - Omega s b_A): below this value they exceed 1000 times the elastic
# response D deps/dt, and a finite step can jump across the pole (SEED_NOTES A 1.3).
SINGULAR_DENOMINATOR = 1e-3


@njit(cache=True)
def phase_angle(T: float, sigma: float, As: float, Af: float, CA: float) -> float:
    """phi = a_A (T - As) + b_A sigma [rad], b_A = -a_A/C_A (eq 7); T in degC, sigma in Pa."""
    a_A = math.pi / (Af - As)
    return a_A * (T - As) - a_A / CA * sigma


@njit(cache=True)
def denominator(
    T: float, sigma: float, As: float, Af: float, CA: float, Omega: float, xi_M: float
) -> float:
    """1 - Omega s b_A of eq 9 [1]; the law is singular where it vanishes."""
    a_A = math.pi / (Af - As)
    s = -0.5 * xi_M * math.sin(phase_angle(T, sigma, As, Af, CA))
    return 1.0 + Omega * s * a_A / CA


@njit(cache=True)
def rates(
    T: float,
    sigma: float,
    dT_dt: float,
    deps_dt: float,
    As: float,
    Af: float,
    CA: float,
    D: float,
    Omega: float,
    Theta: float,
    xi_M: float,
) -> tuple[float, float, float]:
    """(dsigma/dt [Pa/s], dxi/dt [1/s], denominator) of eq 9 at (T [degC], sigma [Pa]).

    ``dT_dt`` [K/s] and ``deps_dt`` [1/s] are the imposed thermal and strain rates. The caller
    checks the returned denominator against ``SINGULAR_DENOMINATOR``; the rates are returned
    as computed (infinite or of the wrong sign beyond the pole).
    """
    a_A = math.pi / (Af - As)
    b_A = -a_A / CA
    s = -0.5 * xi_M * math.sin(a_A * (T - As) + b_A * sigma)
    den = 1.0 - Omega * s * b_A
    dsigma = (D * deps_dt + (Theta + Omega * s * a_A) * dT_dt) / den
    dxi = s * (a_A * dT_dt + b_A * dsigma)
    return dsigma, dxi, den
