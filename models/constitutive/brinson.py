"""Brinson kinetics: stress-induced (detwinned) and temperature-induced (twinned) martensite.

The martensite fraction is split, xi = xi_S + xi_T; only xi_S carries transformation strain,
sigma = E(xi) (eps - eps_L xi_S) + Theta (T - T_0). Brinson 1993, eqs 12-14:

Conversion to detwinned martensite, with the effective stress
sigma_eff = sigma - C_M (T - Ms) for T > Ms and sigma_eff = sigma for T <= Ms::

    xi_S = (1 - xi_S0)/2 cos{pi/(sigma_s^cr - sigma_f^cr) [sigma_eff - sigma_f^cr]} + (1 + xi_S0)/2
    xi_T = xi_T0 - xi_T0/(1 - xi_S0) (xi_S - xi_S0)          for sigma_s^cr < sigma_eff < sigma_f^cr

Temperature-induced twinned martensite, Mf < T < Ms::

    xi_T = xi_T0 + (1 - xi_S - xi_T0)/2 {cos[a_M (T - Mf)] + 1},   a_M = pi/(Ms - Mf)

(Brinson's Delta_T xi with the amplitude 1 - xi_T0 written as the austenite that is left,
1 - xi_S - xi_T0; equal for xi_S = 0, and it keeps xi <= 1 when both kinds are present.)

Conversion to austenite, As + sigma/CA < T < Af + sigma/CA::

    xi = xi_0/2 {cos[a_A (T - As - sigma/CA)] + 1},   xi_S = xi_S0 xi/xi_0,  xi_T = xi_T0 xi/xi_0

xi_S0, xi_T0 and xi_0 are the values where the current transformation started. They are
held as the same turning-point memory as in models.constitutive.liang_rogers: after every
step the other branches are re-anchored through the current state, so a reversal inside a
window continues from its turning point.

References
----------
.. [1] L. C. Brinson, J. Intell. Mater. Syst. Struct. 4 (1993) 229-242.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from models.constitutive.liang_rogers import cooling_shape as twinning_shape
from models.constitutive.liang_rogers import heating_amplitude_through, heating_shape

START_THRESHOLD = 1e-15  # a branch must move a fraction by more than this to count
# positions in the constants array of ``update``
(AS, AF, MS, MF, CA, CM, SIGMA_S, SIGMA_F) = range(8)
# positions in the state array of ``update``: fractions, then the branch memory
(XI_S, XI_T, XI_0, XI_S0, XI_TB) = range(5)

# Brinson 1993 Table 1 (material of Liang & Rogers 1990); units of DESIGN.md (degC, Pa)
BRINSON_1993: dict[str, tuple[float, str]] = {
    "As": (34.5, "Brinson 1993 Table 1 (not re-verified here)"),
    "Af": (49.0, "Brinson 1993 Table 1 (not re-verified here)"),
    "Ms": (18.4, "Brinson 1993 Table 1 (not re-verified here)"),
    "Mf": (9.0, "Brinson 1993 Table 1 (not re-verified here)"),
    "CA": (13.8e6, "Brinson 1993 Table 1 (not re-verified here)"),
    "CM": (8.0e6, "Brinson 1993 Table 1 (not re-verified here)"),
    "Ea": (67e9, "Brinson 1993 Table 1 (not re-verified here)"),
    "Em": (26.3e9, "Brinson 1993 Table 1 (not re-verified here)"),
    "eps_L": (0.067, "Brinson 1993 Table 1 (not re-verified here)"),
    "sigma_s_cr": (100e6, "Brinson 1993 Table 1 (not re-verified here)"),
    "sigma_f_cr": (170e6, "Brinson 1993 Table 1 (not re-verified here)"),
}


@njit(cache=True)
def effective_stress(T: float, sigma: float, Ms: float, CM: float) -> float:
    """sigma - C_M (T - Ms) above Ms, sigma below [Pa] (the critical-stress lines of eq 12)."""
    return sigma - CM * (T - Ms) if T > Ms else sigma


@njit(cache=True)
def detwinning_shape(sigma_eff: float, sigma_s: float, sigma_f: float) -> float:
    """g = (1 - cos(pi u))/2, u = (sigma_eff - sigma_s^cr)/(sigma_f^cr - sigma_s^cr), in [0, 1]."""
    if sigma_eff <= sigma_s:
        return 0.0
    if sigma_eff >= sigma_f:
        return 1.0
    return 0.5 * (1.0 - math.cos(math.pi * (sigma_eff - sigma_s) / (sigma_f - sigma_s)))


@njit(cache=True)
def stress_induced_fraction(
    T: float, sigma: float, xi_s0: float, Ms: float, CM: float, sigma_s: float, sigma_f: float
) -> float:
    """xi_S on the detwinning branch that started at ``xi_s0``, Brinson's eq 12 as printed.

    Equals xi_s0 at sigma_eff = sigma_s^cr and 1 at sigma_eff = sigma_f^cr.
    """
    s = effective_stress(T, sigma, Ms, CM)
    if s <= sigma_s:
        return xi_s0
    if s >= sigma_f:
        return 1.0
    phase = math.pi / (sigma_s - sigma_f) * (s - sigma_f)
    return 0.5 * (1.0 - xi_s0) * math.cos(phase) + 0.5 * (1.0 + xi_s0)


@njit(cache=True)
def _through(value: float, amplitude: float, shape: float) -> float:
    """Base b of the branch value = b + (amplitude - b) shape through ``value`` (kept at shape 1)."""
    return value if shape >= 1.0 else (value - amplitude * shape) / (1.0 - shape)


@njit(cache=True)
def _reanchor_cooling(T: float, sigma: float, state: np.ndarray, c: np.ndarray) -> None:
    """Detwinning and twinning bases through the current state (after a heating step)."""
    g = detwinning_shape(effective_stress(T, sigma, c[MS], c[CM]), c[SIGMA_S], c[SIGMA_F])
    state[XI_S0] = _through(state[XI_S], 1.0, g)
    f = twinning_shape(T, c[MS], c[MF])
    state[XI_TB] = _through(state[XI_T], 1.0 - state[XI_S], f)


@njit(cache=True)
def update(T: float, sigma: float, state: np.ndarray, c: np.ndarray) -> None:
    """Advance ``state`` = [xi_S, xi_T, xi_0, xi_S0, xi_T base] to (T [degC], sigma [Pa]).

    Called once per sample of a path; the path must be resolved finely enough that T and
    sigma are monotone between samples (turning points are samples).
    """
    xi = state[XI_S] + state[XI_T]
    x_a = T - sigma / c[CA]
    heated = state[XI_0] * heating_shape(x_a, c[AS], c[AF])
    if heated < xi - START_THRESHOLD:  # conversion to austenite: both kinds scale with xi
        scale = heated / xi
        state[XI_S] *= scale
        state[XI_T] *= scale
        _reanchor_cooling(T, sigma, state, c)
        return
    moved = False
    xi_s = stress_induced_fraction(T, sigma, state[XI_S0], c[MS], c[CM], c[SIGMA_S], c[SIGMA_F])
    if xi_s > state[XI_S] + START_THRESHOLD:  # detwinning keeps xi_T/(1 - xi_S) (eq 12)
        scale = (1.0 - xi_s) / (1.0 - state[XI_S])
        state[XI_T] *= scale
        state[XI_TB] *= scale  # the twinning branch scales with the austenite that is left
        state[XI_S] = xi_s
        moved = True
    f = twinning_shape(T, c[MS], c[MF])
    xi_t = state[XI_TB] + (1.0 - state[XI_S] - state[XI_TB]) * f
    if xi_t > state[XI_T] + START_THRESHOLD:
        state[XI_T] = xi_t
        moved = True
    if moved:
        state[XI_0] = heating_amplitude_through(state[XI_S] + state[XI_T], x_a, c[AS], c[AF])
        f = twinning_shape(T, c[MS], c[MF])
        state[XI_TB] = _through(state[XI_T], 1.0 - state[XI_S], f)
