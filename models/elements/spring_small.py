"""A small-deformation SMA helical spring (seed 004): rate, shear law, kinetics and Joule heating.

Spring (seed 004 eqs 7-9, R = mean coil radius, r = wire radius, N = active turns)::

    y = 4 F R^3 N / (r^4 G),   k = r^4 G / (4 R^3 N)                          (7)
    tau = G gamma + (Omega / sqrt 3) xi                                         (8)
    H = 4 R^3 N F / (G r^4) - 2 pi Omega N R^2 xi / (sqrt 3 G r)                (9)
    K(xi) = K_A + xi (K_M - K_A)                                                (12)

Eq 9 is eq 8 integrated along the wire (length 2 pi R N) with the surface shear stress of a
coil under an axial force, tau = 2 F R / (pi r^3). For seed 004's spring (index 24) a 100 mm
extension is a 0.2 % surface shear strain and eq 9's transformation term is metres long, so the
spring works as a stiffness switch K(xi) (SEED_NOTES A 3.3); the device uses eq 12 only.

Kinetics: Liang-Rogers cosine windows (seed 004 eqs 4-6) with turning-point memory
(models.constitutive.liang_rogers). C_A and C_M are not given in seed 004 and the stress shift
is below 1.5 degC at the forces reached, so the windows are not shifted (SEED_NOTES A 3.2).

Heat balance of the spring's wire (models.thermal; latent heat is not modelled, seed 004 has
no value)::

    m c_p dT/dt = I^2 R(xi) - h A_s (T - T_amb),   wire length L_w = 2 pi R N, diameter 2 r

Each step: an exact exponential thermal step at frozen power, then the kinetics at the new
temperature; a step that transforms is redone with the resistance at the mean fraction (Heun).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from models.constitutive.liang_rogers import (
    check_temperatures,
    cooling_base_through,
    cooling_shape,
    heating_amplitude_through,
    heating_shape,
)
from models.errors import SetupError, SimulationError
from models.thermal import (
    convective_conductance,
    current_power,
    exponential_step,
    time_constant,
    wire_resistance,
)

SQRT3 = math.sqrt(3.0)
START_THRESHOLD = 1e-15  # a branch must move xi by more than this to count as transforming


@dataclass(frozen=True)
class SpringGeometry:
    """Mean coil radius R [m], wire radius r [m] and active turns N [1] (seed 004 Table I)."""

    coil_radius: float
    wire_radius: float
    turns: float

    def __post_init__(self) -> None:
        for key, value in (
            ("coil_radius_m", self.coil_radius),
            ("wire_radius_m", self.wire_radius),
            ("turns", self.turns),
        ):
            if not (math.isfinite(value) and value > 0):
                raise SetupError(f"geometry.spring.{key}: must be > 0, found {value!r}")
        if not self.wire_radius < self.coil_radius:
            raise SetupError(
                f"geometry.spring.wire_radius_m: must be below coil_radius_m "
                f"({self.coil_radius!r} m), found {self.wire_radius!r}"
            )

    @property
    def wire_length(self) -> float:
        """Length of the coiled wire, 2 pi R N [m] (pitch neglected)."""
        return 2.0 * math.pi * self.coil_radius * self.turns

    @property
    def wire_diameter(self) -> float:
        """Wire diameter 2 r [m]."""
        return 2.0 * self.wire_radius


@dataclass(frozen=True, kw_only=True)
class SpringMaterial:
    """Transformation temperatures [degC], shear moduli [Pa] and the wire's thermal constants."""

    As: float
    Af: float
    Ms: float
    Mf: float
    Ga: float
    Gm: float
    h: float
    c_p: float
    rho: float
    rho_eA: float
    rho_eM: float

    def __post_init__(self) -> None:
        check_temperatures(self.As, self.Af, self.Ms, self.Mf)


@dataclass(frozen=True, kw_only=True)
class SpringHistory:
    """States of one spring on the integration grid (arrays of equal length)."""

    time: np.ndarray  # [s]
    temperature: np.ndarray  # [degC]
    martensite_fraction: np.ndarray  # [1]
    stiffness: np.ndarray  # [N/m], eq 12
    resistance: np.ndarray  # [ohm]


def spring_rate(shear_modulus: float, geometry: SpringGeometry) -> float:
    """Axial rate k = r^4 G / (4 R^3 N) [N/m] of a close-coiled spring, eq 7."""
    g = geometry
    return g.wire_radius**4 * shear_modulus / (4.0 * g.coil_radius**3 * g.turns)


@njit(cache=True)
def stiffness(xi: float, rate_austenite: float, rate_martensite: float) -> float:
    """K(xi) = K_A + xi (K_M - K_A) [N/m], eq 12."""
    return rate_austenite + xi * (rate_martensite - rate_austenite)


def shear_stress(gamma: float, xi: float, shear_modulus: float, *, omega: float) -> float:
    """tau = G gamma + (Omega / sqrt 3) xi [Pa], eq 8 (Omega = -eps_L E, eq 3)."""
    return shear_modulus * gamma + omega / SQRT3 * xi


def surface_shear_stress(force: float, geometry: SpringGeometry) -> float:
    """Torsional shear stress at the wire surface, tau = 2 F R / (pi r^3) [Pa]."""
    return 2.0 * force * geometry.coil_radius / (math.pi * geometry.wire_radius**3)


def extension(
    force: float, xi: float, shear_modulus: float, *, omega: float, geometry: SpringGeometry
) -> float:
    """Axial extension H [m] of eq 9: elastic part (eq 7) plus the transformation term."""
    g = geometry
    elastic = 4.0 * g.coil_radius**3 * g.turns * force / (shear_modulus * g.wire_radius**4)
    transformation = (
        2.0
        * math.pi
        * omega
        * g.turns
        * g.coil_radius**2
        * xi
        / (SQRT3 * shear_modulus * g.wire_radius)
    )
    return elastic - transformation


@njit(cache=True)
def kinetics_step(
    temperature: float,
    xi: float,
    xi_h: float,
    xi_a: float,
    As: float,
    Af: float,
    Ms: float,
    Mf: float,
) -> tuple[float, float, float]:
    """(xi, xi_h, xi_A) at ``temperature`` [degC] from the state (xi, xi_h, xi_A), eqs 4-6.

    xi only falls on the heating branch xi_h f_H(T) and only rises on the cooling branch
    xi_A + (1 - xi_A) f_C(T); after a step the other branch is re-anchored through the new
    state, so a reversal inside a window continues from its turning point.
    """
    on_heating = xi_h * heating_shape(temperature, As, Af)
    if on_heating < xi - START_THRESHOLD:
        return on_heating, xi_h, cooling_base_through(on_heating, temperature, Ms, Mf)
    on_cooling = xi_a + (1.0 - xi_a) * cooling_shape(temperature, Ms, Mf)
    if on_cooling > xi + START_THRESHOLD:
        return on_cooling, heating_amplitude_through(on_cooling, temperature, As, Af), xi_a
    return xi, xi_h, xi_a


@njit(cache=True)
def _integrate(time, current, ambient, c, T_out, xi_out):
    """Fill T_out, xi_out; c = (As, Af, Ms, Mf, tau, h A_s, R_austenite, R_martensite)."""
    As, Af, Ms, Mf, tau, h_area, r_a, r_m = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    T, xi, xi_h, xi_a = ambient, 1.0, 1.0, 1.0
    T_out[0], xi_out[0] = T, xi
    for k in range(time.size - 1):
        decay = math.exp(-(time[k + 1] - time[k]) / tau)
        target = ambient + current_power(current[k], r_m * xi + r_a * (1.0 - xi)) / h_area
        T_new = exponential_step(T, target, decay)
        step = kinetics_step(T_new, xi, xi_h, xi_a, As, Af, Ms, Mf)
        if step[0] != xi:
            # transforming: redo the thermal step with the resistance at the mean fraction (Heun)
            x_mean = 0.5 * (xi + step[0])
            power = current_power(current[k], r_m * x_mean + r_a * (1.0 - x_mean))
            T_new = exponential_step(T, ambient + power / h_area, decay)
            step = kinetics_step(T_new, xi, xi_h, xi_a, As, Af, Ms, Mf)
        T = T_new
        xi, xi_h, xi_a = step
        T_out[k + 1], xi_out[k + 1] = T, xi


def integrate_spring(
    material: SpringMaterial,
    geometry: SpringGeometry,
    ambient_c: float,
    *,
    time: np.ndarray,
    current: np.ndarray,
) -> SpringHistory:
    """Step one Joule-heated spring over the grid ``time`` [s]; ``current[n]`` [A] holds over
    [time[n], time[n+1]). The spring starts at ``ambient_c``, fully martensite (xi = 1).
    """
    m, d, length = material, geometry.wire_diameter, geometry.wire_length
    r_a = wire_resistance(0.0, m.rho_eA, m.rho_eM, length, d)
    r_m = wire_resistance(1.0, m.rho_eA, m.rho_eM, length, d)
    constants = np.array(
        [
            m.As,
            m.Af,
            m.Ms,
            m.Mf,
            time_constant(m.rho, m.c_p, d, m.h),
            convective_conductance(m.h, d, length),
            r_a,
            r_m,
        ]
    )
    n = time.size
    temperature, xi = np.empty(n), np.empty(n)
    _integrate(
        np.ascontiguousarray(time, dtype=np.float64),
        np.ascontiguousarray(current, dtype=np.float64),
        float(ambient_c),
        constants,
        temperature,
        xi,
    )
    if not np.all(np.isfinite(temperature)):
        raise SimulationError("sma spring: temperature became non-finite; check h, c_p and current")
    k_a, k_m = spring_rate(m.Ga, geometry), spring_rate(m.Gm, geometry)
    return SpringHistory(
        time=time,
        temperature=temperature,
        martensite_fraction=xi,
        stiffness=k_a + xi * (k_m - k_a),
        resistance=r_m * xi + r_a * (1.0 - xi),
    )
