"""Tanaka exponential phase kinetics with stress-shifted windows and turning-point memory.

Heating (martensite -> austenite), Tanaka 1986::

    xi = xi_h * f_H(T - sigma/CA),   f_H(x) = exp(-a_A (x - As))  for x > As,  1 below

Cooling (austenite -> martensite)::

    xi = xi_A + (1 - xi_A) * f_C(T - sigma/CM),   f_C(x) = 1 - exp(a_M (x - Ms))  for x < Ms,  0 above

The exponential never completes, so the finish temperatures are defined by a fraction:
a_A = ln(100)/(Af - As) and a_M = ln(100)/(Ms - Mf), so that at Af 1 % of the martensite is
left (f_H = 0.01) and at Mf 99 % of the austenite has transformed (f_C = 0.99). In Tanaka's own
notation this is xi = exp[a_A (As - T) + b_A sigma] and xi = 1 - exp[a_M (Ms - T) + b_M sigma]
with b_A = a_A/CA, b_M = a_M/CM.

The amplitudes xi_h and xi_A are the same turning-point memory as in
models.constitutive.liang_rogers: after every transformation step the other branch is
re-anchored through the current state (``heating_amplitude_through``, ``cooling_base_through``),
so a reversal inside a window continues from its turning point.

References
----------
.. [1] K. Tanaka, Res Mechanica 18 (1986) 251-263.
"""

from __future__ import annotations

import math

from numba import njit

WINDOW_FRACTION = 0.01  # f_H(Af) = 0.01 and 1 - f_C(Mf) = 0.01: the 1 % / 99 % definitions
RATE_FACTOR = math.log(1.0 / WINDOW_FRACTION)  # ln(100): a_A (Af - As) = a_M (Ms - Mf)


@njit(cache=True)
def heating_shape(x: float, As: float, Af: float) -> float:
    """f_H: 1 at or below As, exp(-a_A (x - As)) above; 0.01 at Af. ``x`` = T - sigma/CA [degC]."""
    if x <= As:
        return 1.0
    return math.exp(-RATE_FACTOR * (x - As) / (Af - As))


@njit(cache=True)
def cooling_shape(x: float, Ms: float, Mf: float) -> float:
    """f_C: 0 at or above Ms, 1 - exp(a_M (x - Ms)) below; 0.99 at Mf. ``x`` = T - sigma/CM."""
    if x >= Ms:
        return 0.0
    return 1.0 - math.exp(RATE_FACTOR * (x - Ms) / (Ms - Mf))


@njit(cache=True)
def heating_fraction(
    temperature: float, stress: float, xi_start: float, As: float, Af: float, CA: float
) -> float:
    """Martensite fraction on a heating branch that started at ``xi_start`` [1].

    Equals ``xi_start`` at T = As + sigma/CA and 0.01 xi_start at T = Af + sigma/CA.
    """
    return xi_start * heating_shape(temperature - stress / CA, As, Af)


@njit(cache=True)
def cooling_fraction(
    temperature: float, stress: float, xi_start: float, Ms: float, Mf: float, CM: float
) -> float:
    """Martensite fraction on a cooling branch that started at ``xi_start`` [1].

    Equals ``xi_start`` at T = Ms + sigma/CM; 99 % of the austenite has gone at Mf + sigma/CM.
    """
    return xi_start + (1.0 - xi_start) * cooling_shape(temperature - stress / CM, Ms, Mf)


@njit(cache=True)
def cooling_base_through(xi: float, x_m: float, Ms: float, Mf: float) -> float:
    """Cooling base xi_A of the branch through (x_m, xi): xi_A = (xi - f_C)/(1 - f_C).

    Where f_C rounds to 1 (far below Mf) no branch fits and xi itself is kept.
    """
    f_c = cooling_shape(x_m, Ms, Mf)
    return xi if f_c >= 1.0 else (xi - f_c) / (1.0 - f_c)


@njit(cache=True)
def heating_amplitude_through(xi: float, x_a: float, As: float, Af: float) -> float:
    """Heating amplitude xi_h of the branch through (x_a, xi): xi_h = xi / f_H.

    Where f_H underflows to 0 (far above Af) xi itself is kept.
    """
    f_h = heating_shape(x_a, As, Af)
    return xi if f_h <= 0.0 else xi / f_h
