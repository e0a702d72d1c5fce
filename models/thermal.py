"""Lumped Joule heating of a thin SMA wire with free convection and latent heat.

Heat balance per wire (seed 000 eq 5, seed 001 eq 14)::

    m c_p dT/dt = P(t) - h A_s (T - T_amb) + m dH dxi/dt

with m = rho pi d^2 L / 4, A_s = pi d L, and P = I^2 R(xi) (current drive) or V^2 / R(xi)
(voltage drive), R(xi) = 4 L / (pi d^2) [xi rho_eM + (1 - xi) rho_eA]. With P and xi constant the
solution is exponential with time constant tau = rho c_p d / (4 h) towards
T_amb + P / (h A_s); the integrator uses that exact step. The functions are compiled with
numba so the wire stepper's compiled loop can call them.
"""

from __future__ import annotations

import math

from numba import njit

from models.errors import ProtocolError


@njit(cache=True)
def wire_resistance(
    xi: float, rho_eA: float, rho_eM: float, length: float, diameter: float
) -> float:
    """Electrical resistance [ohm] of a wire at martensite fraction ``xi`` (rule of mixtures)."""
    area = math.pi * diameter * diameter / 4.0
    return length / area * (xi * rho_eM + (1.0 - xi) * rho_eA)


@njit(cache=True)
def joule_power(kind: str, drive: float, resistance: float) -> float:
    """Joule power [W]: I^2 R for ``kind == "current"``, V^2 / R for ``kind == "voltage"``;
    ProtocolError for any other kind (compiled: the message cannot name it)."""
    if kind == "current":
        return drive * drive * resistance
    if kind == "voltage":
        return drive * drive / resistance
    raise ProtocolError("joule_power: expected a drive kind 'current' or 'voltage'")


@njit(cache=True)
def time_constant(rho: float, c_p: float, diameter: float, h: float) -> float:
    """Thermal time constant tau = m c_p / (h A_s) = rho c_p d / (4 h) [s] of a wire."""
    return rho * c_p * diameter / (4.0 * h)


@njit(cache=True)
def steady_state_temperature(
    power: float, ambient_c: float, h: float, diameter: float, length: float
) -> float:
    """T_amb + P / (h pi d L) [degC]: where a wire settles at constant power ``power`` [W]."""
    return ambient_c + power / (h * math.pi * diameter * length)


@njit(cache=True)
def exponential_step(temperature: float, target: float, decay: float) -> float:
    """Exact step of dT/dt = (target - T)/tau over dt, with ``decay`` = exp(-dt/tau)."""
    return target + (temperature - target) * decay
