"""Lumped Joule heating of a thin SMA wire with free convection and latent heat.

Heat balance per wire (seed 000 eq 5, seed 001 eq 14)::

    m c_p dT/dt = P(t) - h A_s (T - T_amb) + m dH dxi/dt

with m = rho pi d^2 L / 4, A_s = pi d L, and P = I^2 R(xi) (current drive) or V^2 / R(xi)
(voltage drive), R(xi) = 4 L / (pi d^2) [xi rho_eM + (1 - xi) rho_eA]. With P and xi constant the
solution is exponential with time constant tau = rho c_p d / (4 h) towards
T_amb + P / (h A_s); the integrator uses that exact step. The functions are compiled with
numba so the steppers' compiled loops can call them (the wire, spring, bipennate and snake
steppers and ``models.thermal_pwm``).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from numba import njit

from models.errors import ProtocolError


@njit(cache=True)
def cross_section(diameter: float) -> float:
    """Cross-section pi d^2 / 4 [m^2] of a wire of diameter ``diameter`` [m]."""
    return math.pi * diameter * diameter / 4.0


@njit(cache=True)
def wire_resistance(
    xi: float, rho_eA: float, rho_eM: float, length: float, diameter: float
) -> float:
    """Electrical resistance [ohm] of a wire at martensite fraction ``xi`` (rule of mixtures)."""
    return length / cross_section(diameter) * (xi * rho_eM + (1.0 - xi) * rho_eA)


@njit(cache=True)
def current_power(current: float, resistance: float) -> float:
    """Joule power I^2 R [W] of a current drive."""
    return current * current * resistance


@njit(cache=True)
def voltage_power(voltage: float, resistance: float) -> float:
    """Joule power V^2 / R [W] of a voltage drive."""
    return voltage * voltage / resistance


JOULE_POWER = {"current": current_power, "voltage": voltage_power}


def joule_power_of(kind: str) -> Callable[[float, float], float]:
    """The Joule power (drive, resistance) -> [W] of a drive ``kind``, "current" or "voltage";
    ProtocolError names any other kind."""
    try:
        return JOULE_POWER[kind]
    except KeyError:
        raise ProtocolError(
            f"joule power: expected a drive kind 'current' or 'voltage', found {kind!r}"
        ) from None


@njit(cache=True)
def convective_conductance(h: float, diameter: float, length: float) -> float:
    """h A_s = h pi d L [W/K]: the heat a wire's lateral surface loses per kelvin above ambient."""
    return h * math.pi * diameter * length


@njit(cache=True)
def time_constant(rho: float, c_p: float, diameter: float, h: float) -> float:
    """Thermal time constant tau = m c_p / (h A_s) = rho c_p d / (4 h) [s] of a wire."""
    return rho * c_p * diameter / (4.0 * h)


@njit(cache=True)
def steady_state_temperature(
    power: float, ambient_c: float, h: float, diameter: float, length: float
) -> float:
    """T_amb + P / (h pi d L) [degC]: where a wire settles at constant power ``power`` [W]."""
    return ambient_c + power / convective_conductance(h, diameter, length)


@njit(cache=True)
def exponential_step(temperature: float, target: float, decay: float) -> float:
    """Exact step of dT/dt = (target - T)/tau over dt, with ``decay`` = exp(-dt/tau)."""
    return target + (temperature - target) * decay
