"""Elahinia-Ahmadian stress-dependent phase kinetics in shear (seed 001 eqs 11-13).

Heating (martensite -> austenite), eq 11::

    xi = (xi_0/2) [cos(a_A (T - A_s) + b_A tau) + 1],  a_A = pi/(A_f - A_s), b_A = -a_A/C_A

for A_s + tau/C_A <= T <= A_f + tau/C_A (xi = xi_0 below, 0 above). Cooling, eq 12::

    xi = ((1 - xi_0)/2) cos(a_M (T - M_f) + b_M tau) + (1 + xi_0)/2,  a_M = pi/(M_s - M_f)

for M_f + tau/C_M <= T <= M_s + tau/C_M (xi = xi_0 above, 1 below). Rates, eq 13:
dxi/dt = eta_tau dtau/dt + eta_T dT/dt. C_A and C_M multiply the shear stress and are the
tensile coefficients over sqrt(3) (SEED_NOTES B 1.1). The "enhanced" switching is a ratchet:
with the current on, xi = min(xi_prev, xi_eq); with it off, xi = max(xi_prev, xi_eq).

xi_0 is the turning-point memory: after a transforming step the other branch is re-anchored
through the current state (``models.constitutive.liang_rogers``), so a partial cycle turns into
a minor loop instead of jumping to the major curve.

References
----------
.. [1] M. H. Elahinia, M. Ahmadian, Smart Mater. Struct. 14 (2005) 1297-1308.
.. [2] Seed 001, eqs 11-13; SEED_NOTES B 1.1.
"""

from __future__ import annotations

import math

from numba import njit

from models.constitutive.liang_rogers import cooling_base_through, heating_amplitude_through


@njit(cache=True)
def heating_phase(T: float, tau: float, As: float, Af: float, CA_tau: float) -> float:
    """Phase a_A (T - A_s) + b_A tau [rad] of eq 11, clamped to [0, pi] (outside the window)."""
    a_A = math.pi / (Af - As)
    phase = a_A * (T - As) - a_A / CA_tau * tau
    return min(max(phase, 0.0), math.pi)


@njit(cache=True)
def cooling_phase(T: float, tau: float, Ms: float, Mf: float, CM_tau: float) -> float:
    """Phase a_M (T - M_f) + b_M tau [rad] of eq 12, clamped to [0, pi] (outside the window)."""
    a_M = math.pi / (Ms - Mf)
    phase = a_M * (T - Mf) - a_M / CM_tau * tau
    return min(max(phase, 0.0), math.pi)


@njit(cache=True)
def heating_fraction(
    T: float, tau: float, xi0: float, As: float, Af: float, CA_tau: float
) -> float:
    """Eq 11: martensite fraction [1] on heating from ``xi0`` at T [degC], shear stress [Pa]."""
    return 0.5 * xi0 * (math.cos(heating_phase(T, tau, As, Af, CA_tau)) + 1.0)


@njit(cache=True)
def cooling_fraction(
    T: float, tau: float, xi0: float, Ms: float, Mf: float, CM_tau: float
) -> float:
    """Eq 12: martensite fraction [1] on cooling from ``xi0`` at T [degC], shear stress [Pa]."""
    phase = cooling_phase(T, tau, Ms, Mf, CM_tau)
    return 0.5 * (1.0 - xi0) * math.cos(phase) + 0.5 * (1.0 + xi0)


@njit(cache=True)
def heating_rates(
    T: float, tau: float, xi0: float, As: float, Af: float, CA_tau: float
) -> tuple[float, float]:
    """Eq 13 on heating: (eta_T [1/K], eta_tau [1/Pa]); both zero outside the window."""
    a_A = math.pi / (Af - As)
    phase = a_A * (T - As) - a_A / CA_tau * tau
    if phase <= 0.0 or phase >= math.pi:
        return 0.0, 0.0
    s = -0.5 * xi0 * math.sin(phase)
    return s * a_A, -s * a_A / CA_tau


@njit(cache=True)
def cooling_rates(
    T: float, tau: float, xi0: float, Ms: float, Mf: float, CM_tau: float
) -> tuple[float, float]:
    """Eq 13 on cooling: (eta_T [1/K], eta_tau [1/Pa]); both zero outside the window."""
    a_M = math.pi / (Ms - Mf)
    phase = a_M * (T - Mf) - a_M / CM_tau * tau
    if phase <= 0.0 or phase >= math.pi:
        return 0.0, 0.0
    s = -0.5 * (1.0 - xi0) * math.sin(phase)
    return s * a_M, -s * a_M / CM_tau


@njit(cache=True)
def ratchet(heating: bool, xi_prev: float, xi_eq: float) -> float:
    """The enhanced switching: min(xi_prev, xi_eq) with the current on, max() with it off."""
    return min(xi_prev, xi_eq) if heating else max(xi_prev, xi_eq)


@njit(cache=True)
def branch_fraction(
    heating: bool,
    T: float,
    tau: float,
    memory: float,
    As: float,
    Af: float,
    Ms: float,
    Mf: float,
    CA_tau: float,
    CM_tau: float,
) -> float:
    """xi_eq of the active branch: eq 11 from ``memory`` on heating, eq 12 from it on cooling."""
    if heating:
        return heating_fraction(T, tau, memory, As, Af, CA_tau)
    return cooling_fraction(T, tau, memory, Ms, Mf, CM_tau)


@njit(cache=True)
def reanchor(
    heating: bool,
    xi: float,
    T: float,
    tau: float,
    As: float,
    Af: float,
    Ms: float,
    Mf: float,
    CA_tau: float,
    CM_tau: float,
) -> float:
    """Memory of the *other* branch after a transforming step, re-anchored through (T, tau, xi).

    After heating this is the cooling start xi_0 of eq 12; after cooling, the heating start
    xi_0 of eq 11 (the turning-point memory of liang_rogers).
    """
    if heating:
        return cooling_base_through(xi, T - tau / CM_tau, Ms, Mf)
    return heating_amplitude_through(xi, T - tau / CA_tau, As, Af)
