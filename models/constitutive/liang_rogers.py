"""Liang-Rogers cosine phase kinetics with stress-shifted windows and turning-point memory.

Heating (martensite -> austenite), seed 004 eq 4 / seed 001 eq 11::

    xi = xi_h * f_H(T - sigma/CA),   f_H(x) = (cos(a_A (x - As)) + 1) / 2,  a_A = pi/(Af - As)

Cooling (austenite -> martensite), seed 004 eq 5 / seed 001 eq 12::

    xi = xi_A + (1 - xi_A) * f_C(T - sigma/CM),   f_C(x) = (cos(a_M (x - Mf)) + 1) / 2

with f_H = 1 below As and 0 above Af, f_C = 0 above Ms and 1 below Mf. The amplitudes xi_h and
xi_A are the turning-point memory: after every transformation step the *other* branch is
re-anchored so that it passes through the current state, so a reversal inside a window
continues from its turning point (a minor loop) instead of jumping to the major curve.
The ratchet (xi only falls on the heating branch and only rises on the cooling branch) is the
Elahinia-Ahmadian switching logic of seed 001 eq 13.

The scalar functions are compiled with numba so the wire stepper (models.elements.wire) can
call them from its compiled loop; they are ordinary functions to Python callers.

References
----------
.. [1] C. Liang, C. A. Rogers, J. Intell. Mater. Syst. Struct. 1 (1990) 207-234.
"""

from __future__ import annotations

import math

from numba import njit

from models.errors import ParameterError


@njit(cache=True)
def heating_shape(x: float, As: float, Af: float) -> float:
    """f_H: 1 at or below As, 0 at or above Af, cosine between. ``x`` = T - sigma/CA [degC]."""
    if x <= As:
        return 1.0
    if x >= Af:
        return 0.0
    return 0.5 * (math.cos(math.pi * (x - As) / (Af - As)) + 1.0)


@njit(cache=True)
def cooling_shape(x: float, Ms: float, Mf: float) -> float:
    """f_C: 0 at or above Ms, 1 at or below Mf, cosine between. ``x`` = T - sigma/CM [degC]."""
    if x >= Ms:
        return 0.0
    if x <= Mf:
        return 1.0
    return 0.5 * (math.cos(math.pi * (x - Mf) / (Ms - Mf)) + 1.0)


@njit(cache=True)
def heating_fraction(
    temperature: float, stress: float, xi_start: float, As: float, Af: float, CA: float
) -> float:
    """Martensite fraction on a heating branch that started at ``xi_start`` [1].

    Equals ``xi_start`` at T = As + sigma/CA and 0 at T = Af + sigma/CA (stress in Pa,
    CA in Pa/degC, temperatures in degC).
    """
    return xi_start * heating_shape(temperature - stress / CA, As, Af)


@njit(cache=True)
def cooling_fraction(
    temperature: float, stress: float, xi_start: float, Ms: float, Mf: float, CM: float
) -> float:
    """Martensite fraction on a cooling branch that started at ``xi_start`` [1].

    Equals ``xi_start`` at T = Ms + sigma/CM and 1 at T = Mf + sigma/CM.
    """
    return xi_start + (1.0 - xi_start) * cooling_shape(temperature - stress / CM, Ms, Mf)


@njit(cache=True)
def cooling_base_through(xi: float, x_m: float, Ms: float, Mf: float) -> float:
    """Cooling base xi_A of the branch through (x_m, xi), re-anchored after a heating step.

    xi = xi_A + (1 - xi_A) f_C(x_m)  ->  xi_A = (xi - f_C) / (1 - f_C); at f_C = 1 (below Mf)
    no branch fits and xi itself is kept. ``x_m`` = T - sigma/CM [degC].
    """
    f_c = cooling_shape(x_m, Ms, Mf)
    return xi if f_c >= 1.0 else (xi - f_c) / (1.0 - f_c)


@njit(cache=True)
def heating_amplitude_through(xi: float, x_a: float, As: float, Af: float) -> float:
    """Heating amplitude xi_h of the branch through (x_a, xi), re-anchored after a cooling step.

    xi = xi_h f_H(x_a)  ->  xi_h = xi / f_H; at f_H = 0 (above Af) xi itself is kept.
    ``x_a`` = T - sigma/CA [degC].
    """
    f_h = heating_shape(x_a, As, Af)
    return xi if f_h <= 0.0 else xi / f_h


def check_temperatures(As: float, Af: float, Ms: float, Mf: float) -> None:
    """Raise ParameterError unless As < Af and Mf < Ms (the windows must not be inverted)."""
    if not As < Af:
        raise ParameterError(f"parameters 'As' ({As!r}) and 'Af' ({Af!r}): As must be below Af")
    if not Mf < Ms:
        raise ParameterError(f"parameters 'Mf' ({Mf!r}) and 'Ms' ({Ms!r}): Mf must be below Ms")
