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

References
----------
.. [1] C. Liang, C. A. Rogers, J. Intell. Mater. Syst. Struct. 1 (1990) 207-234.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from models.errors import ParameterError


def heating_shape(x: float, As: float, Af: float) -> float:
    """f_H: 1 at or below As, 0 at or above Af, cosine between. ``x`` = T - sigma/CA [degC]."""
    if x <= As:
        return 1.0
    if x >= Af:
        return 0.0
    return 0.5 * (math.cos(math.pi * (x - As) / (Af - As)) + 1.0)


def cooling_shape(x: float, Ms: float, Mf: float) -> float:
    """f_C: 0 at or above Ms, 1 at or below Mf, cosine between. ``x`` = T - sigma/CM [degC]."""
    if x >= Ms:
        return 0.0
    if x <= Mf:
        return 1.0
    return 0.5 * (math.cos(math.pi * (x - Mf) / (Ms - Mf)) + 1.0)


def heating_fraction(
    temperature: float, stress: float, xi_start: float, As: float, Af: float, CA: float
) -> float:
    """Martensite fraction on a heating branch that started at ``xi_start`` [1].

    Equals ``xi_start`` at T = As + sigma/CA and 0 at T = Af + sigma/CA (stress in Pa,
    CA in Pa/degC, temperatures in degC).
    """
    return xi_start * heating_shape(temperature - stress / CA, As, Af)


def cooling_fraction(
    temperature: float, stress: float, xi_start: float, Ms: float, Mf: float, CM: float
) -> float:
    """Martensite fraction on a cooling branch that started at ``xi_start`` [1].

    Equals ``xi_start`` at T = Ms + sigma/CM and 1 at T = Mf + sigma/CM.
    """
    return xi_start + (1.0 - xi_start) * cooling_shape(temperature - stress / CM, Ms, Mf)


def check_temperatures(As: float, Af: float, Ms: float, Mf: float) -> None:
    """Raise ParameterError unless As < Af and Mf < Ms (the windows must not be inverted)."""
    if not As < Af:
        raise ParameterError(f"parameters 'As' ({As!r}) and 'Af' ({Af!r}): As must be below Af")
    if not Mf < Ms:
        raise ParameterError(f"parameters 'Mf' ({Mf!r}) and 'Ms' ({Ms!r}): Mf must be below Ms")


@dataclass(frozen=True)
class BranchMemory:
    """Turning-point memory: heating amplitude ``xi_h`` and cooling base ``xi_A`` [1].

    A fully martensitic start is ``BranchMemory(xi_h=1.0, xi_A=1.0)``.
    """

    xi_h: float
    xi_A: float

    @classmethod
    def at_rest(cls, xi: float) -> BranchMemory:
        """Memory of a specimen at fraction ``xi`` below every window (no transformation yet)."""
        return cls(xi_h=xi, xi_A=xi)


def reanchor_after_heating(
    xi: float, x_m: float, Ms: float, Mf: float, memory: BranchMemory
) -> BranchMemory:
    """Cooling branch through (x_m, xi) after a heating step; x_m = T - sigma/CM [degC]."""
    f_c = cooling_shape(x_m, Ms, Mf)
    # xi = xi_A + (1 - xi_A) f_C  ->  xi_A = (xi - f_C) / (1 - f_C); at f_C = 1 no branch fits.
    xi_a = xi if f_c >= 1.0 else (xi - f_c) / (1.0 - f_c)
    return BranchMemory(memory.xi_h, xi_a)


def reanchor_after_cooling(
    xi: float, x_a: float, As: float, Af: float, memory: BranchMemory
) -> BranchMemory:
    """Heating branch through (x_a, xi) after a cooling step; x_a = T - sigma/CA [degC]."""
    f_h = heating_shape(x_a, As, Af)
    # xi = xi_h f_H  ->  xi_h = xi / f_H; at f_H = 0 (above Af) no branch fits.
    xi_h = xi if f_h <= 0.0 else xi / f_h
    return BranchMemory(xi_h, memory.xi_A)
