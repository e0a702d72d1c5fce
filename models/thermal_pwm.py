"""PWM Joule heating of an embedded wire: duty ratio held over sample periods.

Heat balance (SEED_NOTES A 2.1, the standard form seed 003 does not print)::

    m c dT/dt = duty * I_max^2 R_el - h A (T - T_amb),    0 <= duty <= 1

with the PWM carrier much faster than the thermal time constant, so the wire sees the mean
power duty * I_max^2 R_el. Here m = rho pi r_s^2 L, A = 2 pi r_s L (the lateral surface; the
ends are neglected) and R_el = rho_e L / (pi r_s^2). With duty constant the solution is an
exponential towards T_amb + duty * dT_full, dT_full = I_max^2 R_el / (h A), with time constant
tau = rho c r_s / (2 h); the steppers take that exact step. A controller's duty is held for its
sample period (zero-order hold).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from models.errors import ProtocolError
from models.thermal import time_constant


def full_duty_rise(current_max: float, rho_e: float, h: float, *, radius: float) -> float:
    """Steady temperature rise [K] at duty 1: I_max^2 R_el / (h A); independent of the length."""
    # I^2 rho_e L / (pi r^2) / (h 2 pi r L)
    return current_max * current_max * rho_e / (2.0 * math.pi**2 * radius**3 * h)


def wire_time_constant(rho: float, c_p: float, radius: float, *, h: float) -> float:
    """tau = m c / (h A) = rho c r_s / (2 h) [s] of a wire of radius ``radius`` [m]
    (``models.thermal.time_constant`` at d = 2 r_s: the same bits)."""
    return time_constant(rho, c_p, 2.0 * radius, h)


@njit(cache=True)
def pwm_step(T: float, duty: float, ambient: float, rise_full: float, decay: float) -> float:
    """Exact step of the heat balance at constant ``duty``; ``decay`` = exp(-dt/tau)."""
    target = ambient + duty * rise_full
    return target + (T - target) * decay


@njit(cache=True)
def hold_duty(command: float) -> float:
    """The duty a PWM stage can apply: ``command`` clipped to [0, 1] (the P+ 'diode')."""
    return min(max(command, 0.0), 1.0)


def check_duty(name: str, values: np.ndarray) -> None:
    """Raise ProtocolError unless every duty of input ``name`` lies in [0, 1]."""
    values = np.asarray(values, dtype=float)
    bad = (values < 0.0) | (values > 1.0)
    if np.any(bad):
        found = float(values[np.argmax(bad)])
        raise ProtocolError(f"input '{name}': duty must lie in [0, 1], found {found!r}")


def sample_instants(start: float, end: float, period: float) -> np.ndarray:
    """Sample instants start + k * period [s] of a zero-order-hold controller, up to ``end``."""
    if not (math.isfinite(period) and period > 0.0):
        raise ProtocolError(f"sample period: must be > 0 s, found {period!r}")
    count = math.floor((end - start) / period + 1e-9) + 1
    return start + np.arange(count) * period
