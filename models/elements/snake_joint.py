"""One joint of the seed 000 snake robot: an SMA wire pulling a link against a torsional spring.

Equations (SEED_NOTES A 1.1; eqs 2 and 4 are reconstructed)::

    (1)  F_w = sigma A,                     A = pi r_w^2
    (2)  d(eps)/dt = -(L / L_w) dtheta/dt   (moment arm L)
    (3)  tau_s = K theta
    (4)  I d2theta/dt2 = F_w L - K theta - c_d dtheta/dt   (c_d = 0 in the paper)
    (5)  m_w c_p dT/dt = V^2 / R - h A_s (T - T_inf),     A_s = 2 pi r_w L_w

Two kinetics:

- ``paper``: the unswitched rate law (models.constitutive.liang_rogers_rate, eq 9) with state
  [theta, dtheta/dt, T, sigma, xi], stepped by classical RK4. A step whose denominator
  1 - Omega s b_A falls below ``SINGULAR_DENOMINATOR`` stops the run (singular kinetics).
- ``windowed``: the textbook law (models.constitutive.liang_rogers) with turning-point memory,
  and eq 6 in total form, sigma = -D (L/L_w) theta + Theta (T - T_inf) + Omega (xi - xi_M).
  Each step: exact exponential thermal step, velocity-Verlet for eq 4, and the kinetics solved
  implicitly with the stress (one scalar equation in xi with slope >= 1 for Omega <= 0).

Both kernels are compiled with numba; the joint starts at rest, unstressed, xi = xi_M, T_inf.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from models.constitutive.liang_rogers import (
    cooling_base_through,
    cooling_shape,
    heating_amplitude_through,
    heating_shape,
)
from models.constitutive.liang_rogers_rate import SINGULAR_DENOMINATOR, rates
from models.errors import SimulationError
from models.roots import illinois
from models.thermal import convective_conductance, voltage_power

XI_TOLERANCE = 1e-13  # |residual| bound of the windowed kinetics solve (slope >= 1)
START_THRESHOLD = 1e-15  # a branch must move xi by more than this to count as transforming
MAX_ITERATIONS = 200  # of the kinetics solve; Illinois converges in ~10, bisection in ~45
# positions in the constants array the compiled kernels receive
(AS, AF, CA, MS, MF, CM, D, OMEGA, THETA, XI_M, AREA, ARM, WIRE_LENGTH, K, INERTIA, C_D,
 HEAT_CAPACITY, H_AREA, R_AUSTENITE, R_MARTENSITE, AMBIENT) = range(21)  # fmt: skip


def link_inertias(half_length: float, mass: float) -> tuple[float, float]:
    """(I_1, I_2) [kg m^2] of the moving parts of joints 1 and 2 (SEED_NOTES A 1.1, ASSUMED).

    Uniform thin rods of length 2L: joint 1 turns links 2+3 as a rigid L shape,
    I_1 = m(2L)^2/3 + m(2L)^2/12 + m((2L)^2 + L^2); joint 2 turns link 3, I_2 = m(2L)^2/3.
    """
    rod = mass * (2.0 * half_length) ** 2
    return rod / 3.0 + rod / 12.0 + mass * (4.0 + 1.0) * half_length**2, rod / 3.0


@dataclass(frozen=True, kw_only=True)
class JointMaterial:
    """Wire material, kinetics and heat transfer of a joint (units of models.devices.snake_wire)."""

    As: float
    Af: float
    CA: float
    Ms: float
    Mf: float
    CM: float
    D: float
    Omega: float
    Theta: float
    h: float
    c_p: float
    rho: float
    rho_eA: float
    rho_eM: float
    c_d: float


@dataclass(frozen=True, kw_only=True)
class JointGeometry:
    """Moment arm L [m], wire radius r_w [m] and length L_w [m], spring K [N m/rad], inertia [kg m^2]."""

    arm: float
    wire_radius: float
    wire_length: float
    stiffness: float
    inertia: float


@dataclass(frozen=True, kw_only=True)
class JointHistory:
    """States of one joint on the integration grid (arrays of equal length)."""

    time: np.ndarray  # [s]
    angle: np.ndarray  # [rad], rotation away from the 90 deg rest pose
    temperature: np.ndarray  # [degC]
    stress: np.ndarray  # [Pa]
    martensite_fraction: np.ndarray  # [1]


def joint_constants(
    material: JointMaterial, geometry: JointGeometry, ambient_c: float, *, xi_M: float
) -> np.ndarray:
    """The constants array of the compiled kernels (positions AS ... AMBIENT)."""
    m, g = material, geometry
    area = math.pi * g.wire_radius**2
    mass = m.rho * area * g.wire_length
    return np.array(
        [
            m.As,
            m.Af,
            m.CA,
            m.Ms,
            m.Mf,
            m.CM,
            m.D,
            m.Omega,
            m.Theta,
            xi_M,
            area,
            g.arm,
            g.wire_length,
            g.stiffness,
            g.inertia,
            m.c_d,
            mass * m.c_p,
            convective_conductance(m.h, 2.0 * g.wire_radius, g.wire_length),
            m.rho_eA * g.wire_length / area,
            m.rho_eM * g.wire_length / area,
            ambient_c,
        ]
    )


@njit(cache=True)
def paper_rhs(y: np.ndarray, voltage: float, c: np.ndarray) -> tuple[np.ndarray, float]:
    """(dy/dt, denominator) of the paper-mode state y = [theta, omega, T, sigma, xi] (eqs 1-9)."""
    theta, omega, T, sigma, xi = y[0], y[1], y[2], y[3], y[4]
    resistance = c[R_MARTENSITE] * xi + c[R_AUSTENITE] * (1.0 - xi)
    dT = (voltage_power(voltage, resistance) - c[H_AREA] * (T - c[AMBIENT])) / c[HEAT_CAPACITY]
    deps = -c[ARM] / c[WIRE_LENGTH] * omega  # eq 2
    dsigma, dxi, den = rates(
        T, sigma, dT, deps, c[AS], c[AF], c[CA], c[D], c[OMEGA], c[THETA], c[XI_M]
    )
    domega = (sigma * c[AREA] * c[ARM] - c[K] * theta - c[C_D] * omega) / c[INERTIA]  # eq 4
    out = np.empty(5)
    out[0], out[1], out[2], out[3], out[4] = omega, domega, dT, dsigma, dxi
    return out, den


@njit(cache=True)
def _integrate_paper(time, drive, c, states):
    """RK4 over the grid; ``states[k]`` = y at time[k]. Returns -1, or the failing step index."""
    y = np.zeros(5)
    y[2], y[4] = c[AMBIENT], c[XI_M]
    states[0] = y
    for k in range(time.size - 1):
        dt = time[k + 1] - time[k]
        k1, d1 = paper_rhs(y, drive[k], c)
        k2, d2 = paper_rhs(y + 0.5 * dt * k1, drive[k], c)
        k3, d3 = paper_rhs(y + 0.5 * dt * k2, drive[k], c)
        k4, d4 = paper_rhs(y + dt * k3, drive[k], c)
        if min(d1, d2, d3, d4) <= SINGULAR_DENOMINATOR:
            return k
        y = y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        states[k + 1] = y
    return -1


@njit(cache=True)
def _residual(z, heating, p, c, code):
    """z - branch(T - sigma(z)/C), sigma(z) = base + Omega z: slope >= 1 for Omega <= 0;
    p = (T, base, memory) (``code`` unused: models.roots' residual signature)."""
    T, base, memory = p
    sigma = base + c[OMEGA] * z
    if heating:
        return z - memory * heating_shape(T - sigma / c[CA], c[AS], c[AF])
    return z - (memory + (1.0 - memory) * cooling_shape(T - sigma / c[CM], c[MS], c[MF]))


@njit(cache=True)
def _solve(heating, lo, hi, T, base, memory, c):
    """Root of the monotone residual on [lo, hi] (Illinois: models.roots)."""
    return illinois(
        _residual, lo, hi, heating, (T, base, memory), c, 0, XI_TOLERANCE, MAX_ITERATIONS
    )


@njit(cache=True)
def _windowed_kinetics(theta, T, xi, xi_h, xi_a, c):
    """(xi, sigma, xi_h, xi_A) at (theta, T), with the branch memory of liang_rogers."""
    # eq 6 in total form: sigma = base + Omega xi
    base = -c[D] * c[ARM] / c[WIRE_LENGTH] * theta + c[THETA] * (T - c[AMBIENT])
    base -= c[OMEGA] * c[XI_M]
    sigma = base + c[OMEGA] * xi
    if xi_h * heating_shape(T - sigma / c[CA], c[AS], c[AF]) < xi - START_THRESHOLD:
        z = _solve(True, 0.0, xi, T, base, xi_h, c)
        sigma = base + c[OMEGA] * z
        return z, sigma, xi_h, cooling_base_through(z, T - sigma / c[CM], c[MS], c[MF])
    if xi_a + (1.0 - xi_a) * cooling_shape(T - sigma / c[CM], c[MS], c[MF]) > xi + START_THRESHOLD:
        z = _solve(False, xi, 1.0, T, base, xi_a, c)
        sigma = base + c[OMEGA] * z
        return z, sigma, heating_amplitude_through(z, T - sigma / c[CA], c[AS], c[AF]), xi_a
    return xi, sigma, xi_h, xi_a


@njit(cache=True)
def _integrate_windowed(time, drive, c, states):
    """Exponential thermal step + velocity Verlet + implicit kinetics; states and return as RK4."""
    theta, omega, T = 0.0, 0.0, c[AMBIENT]
    xi, xi_h, xi_a, sigma = c[XI_M], 1.0, 1.0, 0.0
    accel = 0.0
    states[0, 0], states[0, 1], states[0, 2], states[0, 3], states[0, 4] = 0.0, 0.0, T, 0.0, xi
    tau = c[HEAT_CAPACITY] / c[H_AREA]
    for k in range(time.size - 1):
        dt = time[k + 1] - time[k]
        resistance = c[R_MARTENSITE] * xi + c[R_AUSTENITE] * (1.0 - xi)
        target = c[AMBIENT] + voltage_power(drive[k], resistance) / c[H_AREA]
        T = target + (T - target) * math.exp(-dt / tau)  # eq 5, exact at frozen R
        theta = theta + dt * omega + 0.5 * dt * dt * accel
        xi, sigma, xi_h, xi_a = _windowed_kinetics(theta, T, xi, xi_h, xi_a, c)
        # eq 4 with the damping at the predicted velocity (exact for c_d = 0, the paper's case)
        omega_pred = omega + dt * accel
        accel_new = (sigma * c[AREA] * c[ARM] - c[K] * theta - c[C_D] * omega_pred) / c[INERTIA]
        omega = omega + 0.5 * dt * (accel + accel_new)
        accel = accel_new
        states[k + 1, 0], states[k + 1, 1], states[k + 1, 2] = theta, omega, T
        states[k + 1, 3], states[k + 1, 4] = sigma, xi
    return -1  # the windowed law has no pole


KERNELS = {"paper": _integrate_paper, "windowed": _integrate_windowed}


def integrate_joint(
    material: JointMaterial,
    geometry: JointGeometry,
    ambient_c: float,
    *,
    kinetics: str,
    time: np.ndarray,
    voltage: np.ndarray,
    xi_M: float,
) -> JointHistory:
    """Step one joint over the grid ``time`` [s]; ``voltage[n]`` [V] holds over [t_n, t_n+1).

    ``kinetics`` is ``"paper"`` or ``"windowed"``. Raises SimulationError where the paper-mode
    law is singular (1 - Omega s b_A -> 0) or a state becomes non-finite.
    """
    if kinetics not in KERNELS:
        raise SimulationError(f"kinetics: expected one of {', '.join(KERNELS)}, found {kinetics!r}")
    c = joint_constants(material, geometry, ambient_c, xi_M=xi_M)
    states = np.full((time.size, 5), np.nan)
    failed = KERNELS[kinetics](
        np.ascontiguousarray(time, dtype=np.float64),
        np.ascontiguousarray(voltage, dtype=np.float64),
        c,
        states,
    )
    if failed >= 0:
        raise SimulationError(
            f"singular kinetics: 1 - Omega s b_A fell below {SINGULAR_DENOMINATOR} at "
            f"t = {time[failed]:.3f} s (Omega = {material.Omega!r} Pa, D = {material.D!r} Pa, "
            f"r_w = {geometry.wire_radius!r} m); the unswitched Liang-Rogers law has a pole here"
        )
    if not np.all(np.isfinite(states)):
        raise SimulationError("snake joint: a state became non-finite; check the parameters")
    return JointHistory(
        time=time,
        angle=states[:, 0],
        temperature=states[:, 2],
        stress=states[:, 3],
        martensite_fraction=states[:, 4],
    )
