"""The heating wire under a dead weight as an ODE for scipy's solvers (a second implementation).

On a monotone heating branch at constant stress, xi = xi_h f_H(T - sigma/CA) is a function of T,
so with s = dxi/dT the heat balance with latent heat becomes one ODE::

    dT/dt = (P(xi) - h A_s (T - T_amb)) / (m (c_p - dH s)),   xi = xi_h f_H(T - sigma/CA)

It has no turning-point memory (cooling is out of its scope), which is why the library steps
the wire with ``models.elements.wire.integrate_wire``. It serves as an independent check of
that stepper and as the LSODA baseline of ``benchmarks/bench_simulate.py``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp

from models.elements.wire import WireGeometry, WireMaterial
from models.errors import SimulationError
from models.thermal import convective_conductance, joule_power_of, wire_resistance


def heating_rhs(
    material: WireMaterial,
    geometry: WireGeometry,
    stress: float,
    *,
    ambient_c: float,
    drive_kind: str,
    drive: float,
) -> Callable[[float, np.ndarray], list[float]]:
    """Right-hand side f(t, [T]) of the heating ODE, as a plain Python function."""
    m = material
    d, length = geometry.diameter, geometry.length
    mass = m.rho * geometry.area * length
    h_area = convective_conductance(m.h, d, length)
    joule_power = joule_power_of(drive_kind)
    a_A = math.pi / (m.Af - m.As)

    def rhs(t: float, y: np.ndarray) -> list[float]:
        T = y[0]
        x = T - stress / m.CA
        if x <= m.As:
            xi, slope = 1.0, 0.0
        elif x >= m.Af:
            xi, slope = 0.0, 0.0
        else:
            xi = 0.5 * (math.cos(a_A * (x - m.As)) + 1.0)
            slope = -0.5 * a_A * math.sin(a_A * (x - m.As))
        power = joule_power(drive, wire_resistance(xi, m.rho_eA, m.rho_eM, length, d))
        return [(power - h_area * (T - ambient_c)) / (mass * (m.c_p - m.dH * slope))]

    return rhs


def solve_heating(
    material: WireMaterial,
    geometry: WireGeometry,
    stress: float,
    *,
    ambient_c: float,
    drive_kind: str,
    drive: float,
    time: np.ndarray,
    method: str = "LSODA",
    rtol: float = 1e-9,
) -> tuple[np.ndarray, np.ndarray]:
    """Temperature [degC] and martensite fraction [1] at ``time`` for a constant drive from t=0."""
    rhs = heating_rhs(
        material, geometry, stress, ambient_c=ambient_c, drive_kind=drive_kind, drive=drive
    )
    sol = solve_ivp(
        rhs,
        (0.0, float(time[-1])),
        [ambient_c],
        method=method,
        t_eval=time,
        rtol=rtol,
        atol=rtol * 1e-2,
    )
    if not sol.success:
        raise SimulationError(f"{method} failed: {sol.message}")
    T = sol.y[0]
    x = T - stress / material.CA
    phase = np.clip((x - material.As) / (material.Af - material.As), 0.0, 1.0)
    return T, 0.5 * (np.cos(math.pi * phase) + 1.0)
