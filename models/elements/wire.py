"""A NiTi wire against a load: 1-D constitutive law, load closure and the time stepper.

Constitutive law (Liang-Rogers / Brinson, total form; strain from the austenite length)::

    sigma = E(xi) (eps - eps_L xi) + Theta (T - T_amb),   E(xi) = Ea + xi (Em - Ea)

The wire is installed at ambient, fully martensite (xi = 1), under the load's preload
sigma_0 = F_0 / A, so its installed strain is eps_inst = eps_L + sigma_0 / Em. Loads:

- dead weight:  sigma = sigma_0 (constant);
- bias spring:  A sigma = F_0 + k L_p (eps_inst - eps)  (the spring stretches as the wire shortens);
- blocked:      eps = eps_inst (the load cell does not move; force is the output).

Each step: an exact exponential thermal step at frozen power, then the kinetics solved
implicitly together with the load closure and the latent heat (one monotone scalar equation
in xi, solved by Brent's method), so stress feedback and latent heat never overshoot.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.optimize import brentq

from models.constitutive.liang_rogers import (
    BranchMemory,
    check_temperatures,
    cooling_shape,
    heating_shape,
    reanchor_after_cooling,
    reanchor_after_heating,
)
from models.errors import SetupError, SimulationError
from models.thermal import joule_power, time_constant, wire_resistance

STANDARD_GRAVITY = 9.80665  # m/s^2, for dead weights given as a mass
XI_TOLERANCE = 1e-13  # absolute tolerance of the implicit kinetics solve [1]
START_THRESHOLD = 1e-15  # a branch must move xi by more than this to count as transforming


@dataclass(frozen=True)
class WireGeometry:
    """Wire diameter [m] and installed length [m] (at ambient, martensite, under preload)."""

    diameter: float
    length: float

    def __post_init__(self) -> None:
        for name, value in (("diameter_m", self.diameter), ("length_m", self.length)):
            if not (math.isfinite(value) and value > 0):
                raise SetupError(
                    f"geometry.wire.{name}: must be a positive length in m, found {value!r}"
                )

    @property
    def area(self) -> float:
        """Cross-section [m^2]."""
        return math.pi * self.diameter**2 / 4.0


@dataclass(frozen=True)
class WireLoad:
    """What the wire pulls against: ``kind``, preload [N] and (bias spring) stiffness [N/m]."""

    kind: Literal["dead_weight", "bias_spring", "blocked"]
    preload: float
    stiffness: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in ("dead_weight", "bias_spring", "blocked"):
            raise SetupError(
                f"geometry.load.kind: expected dead_weight, bias_spring or blocked, found '{self.kind}'"
            )
        if not (math.isfinite(self.preload) and self.preload >= 0):
            raise SetupError(f"geometry.load: preload must be >= 0 N, found {self.preload!r}")
        if self.kind == "bias_spring" and not (
            math.isfinite(self.stiffness) and self.stiffness > 0
        ):
            raise SetupError(
                f"geometry.load.stiffness_n_per_m: must be > 0 for a bias spring, found {self.stiffness!r}"
            )


@dataclass(frozen=True)
class WireMaterial:
    """The material and thermal parameters the wire needs (units as in models.devices.sma_wire)."""

    As: float
    Af: float
    Ms: float
    Mf: float
    CA: float
    CM: float
    Ea: float
    Em: float
    eps_L: float
    Theta: float
    h: float
    c_p: float
    rho: float
    rho_eA: float
    rho_eM: float
    dH: float

    def __post_init__(self) -> None:
        check_temperatures(self.As, self.Af, self.Ms, self.Mf)


@dataclass(frozen=True)
class WireHistory:
    """States of the wire on the integration grid (arrays of equal length)."""

    time: np.ndarray  # [s]
    temperature: np.ndarray  # [degC]
    martensite_fraction: np.ndarray  # [1]
    stress: np.ndarray  # [Pa]
    strain: np.ndarray  # [1]
    displacement: np.ndarray  # [m], contraction from the installed length
    force: np.ndarray  # [N]
    resistance: np.ndarray  # [ohm]


class WireMechanics:
    """Load closure of one wire: stress and strain from (xi, T - T_amb)."""

    def __init__(self, material: WireMaterial, geometry: WireGeometry, load: WireLoad) -> None:
        self.material, self.geometry, self.load = material, geometry, load
        area = geometry.area
        self.sigma0 = load.preload / area
        self.eps_inst = material.eps_L + self.sigma0 / material.Em
        self.parent_length = geometry.length / (1.0 + self.eps_inst)
        self.kappa = load.stiffness * self.parent_length / area  # spring stiffness as a stress [Pa]
        self.stress: Callable[[float, float], float] = {
            "dead_weight": self._stress_dead_weight,
            "bias_spring": self._stress_bias_spring,
            "blocked": self._stress_blocked,
        }[load.kind]

    def modulus(self, xi: float) -> float:
        m = self.material
        return m.Ea + xi * (m.Em - m.Ea)

    def _stress_dead_weight(self, xi: float, dT: float) -> float:
        return self.sigma0

    def _stress_bias_spring(self, xi: float, dT: float) -> float:
        # sigma = E(eps - eps_L xi) + Theta dT  and  sigma = sigma0 + kappa (eps_inst - eps)
        m, kappa = self.material, self.kappa
        e = m.Ea + xi * (m.Em - m.Ea)
        s = self.sigma0 + kappa * self.eps_inst
        return (e * (s - kappa * m.eps_L * xi) + kappa * m.Theta * dT) / (e + kappa)

    def _stress_blocked(self, xi: float, dT: float) -> float:
        m = self.material
        return (m.Ea + xi * (m.Em - m.Ea)) * (self.eps_inst - m.eps_L * xi) + m.Theta * dT

    def strain(self, xi: np.ndarray, dT: np.ndarray, stress: np.ndarray) -> np.ndarray:
        """Strain [1] from the constitutive law (equal to eps_inst when blocked)."""
        if self.load.kind == "blocked":
            return np.full_like(np.asarray(xi, dtype=float), self.eps_inst)
        m = self.material
        e = m.Ea + xi * (m.Em - m.Ea)
        return (stress - m.Theta * dT) / e + m.eps_L * xi


def integrate_wire(
    material: WireMaterial,
    geometry: WireGeometry,
    load: WireLoad,
    ambient_c: float,
    drive_kind: str,
    time: np.ndarray,
    drive: np.ndarray,
) -> WireHistory:
    """Step the wire over the grid ``time`` [s]; ``drive[n]`` holds over [time[n], time[n+1]).

    ``drive_kind`` is ``"current"`` [A] or ``"voltage"`` [V]. The wire starts at ``ambient_c``,
    fully martensite, at rest.
    """
    mech = WireMechanics(material, geometry, load)
    m = material
    d, length = geometry.diameter, geometry.length
    tau = time_constant(m.rho, m.c_p, d, m.h)
    h_area = m.h * math.pi * d * length
    latent = m.dH / m.c_p  # temperature change per unit change of xi [K]
    stress = mech.stress
    n = time.size
    temperature = np.empty(n)
    xi_out = np.empty(n)
    sigma_out = np.empty(n)
    T, xi = float(ambient_c), 1.0
    memory = BranchMemory.at_rest(xi)
    sigma = stress(xi, 0.0)
    temperature[0], xi_out[0], sigma_out[0] = T, xi, sigma
    kinetics = _Kinetics(m, stress, ambient_c)
    resistance_of = _resistance_function(m, length, d)
    for k in range(n - 1):
        dt = time[k + 1] - time[k]
        decay = math.exp(-dt / tau)
        # latent heat released at a constant rate over the step relaxes like the rest:
        # its share left at the end of the step is tau/dt (1 - exp(-dt/tau))
        latent_step = latent * (1.0 - decay) * tau / dt
        u = float(drive[k])
        target = ambient_c + joule_power(drive_kind, u, resistance_of(xi)) / h_area
        step = kinetics.step(xi, target + (T - target) * decay, latent_step, memory)
        if step[0] != xi:
            # transforming: redo the thermal step with the power at the mean fraction (Heun)
            target = (
                ambient_c + joule_power(drive_kind, u, resistance_of(0.5 * (xi + step[0]))) / h_area
            )
            step = kinetics.step(xi, target + (T - target) * decay, latent_step, memory)
        xi, T, sigma, memory = step
        temperature[k + 1], xi_out[k + 1], sigma_out[k + 1] = T, xi, sigma
    if not np.all(np.isfinite(temperature)):
        raise SimulationError("sma wire: temperature became non-finite; check h, c_p and the drive")
    dT = temperature - ambient_c
    strain = mech.strain(xi_out, dT, sigma_out)
    resistance = (length / geometry.area) * (xi_out * m.rho_eM + (1.0 - xi_out) * m.rho_eA)
    return WireHistory(
        time=time,
        temperature=temperature,
        martensite_fraction=xi_out,
        stress=sigma_out,
        strain=strain,
        displacement=mech.parent_length * (mech.eps_inst - strain),
        force=sigma_out * geometry.area,
        resistance=resistance,
    )


def _resistance_function(
    m: WireMaterial, length: float, diameter: float
) -> Callable[[float], float]:
    def resistance(xi: float) -> float:
        return wire_resistance(xi, m.rho_eA, m.rho_eM, length, diameter)

    return resistance


class _Kinetics:
    """One implicit kinetics step: xi, T and sigma consistent with the branch, load and latent heat."""

    def __init__(
        self, m: WireMaterial, stress: Callable[[float, float], float], ambient: float
    ) -> None:
        self.m, self.stress, self.ambient = m, stress, ambient

    def step(
        self, xi: float, T_pred: float, latent: float, memory: BranchMemory
    ) -> tuple[float, float, float, BranchMemory]:
        """(xi, T, sigma, memory) after a step whose thermal prediction (frozen xi) is T_pred.

        ``latent`` [K] is the temperature change per unit change of xi within this step.
        """
        m, stress, ambient = self.m, self.stress, self.ambient
        sigma_pred = stress(xi, T_pred - ambient)
        if (
            memory.xi_h * heating_shape(T_pred - sigma_pred / m.CA, m.As, m.Af)
            < xi - START_THRESHOLD
        ):
            xi_new = brentq(
                self._heating_residual,
                0.0,
                xi,
                args=(xi, T_pred, latent, memory.xi_h),
                xtol=XI_TOLERANCE,
            )
            T = T_pred + latent * (xi_new - xi)
            sigma = stress(xi_new, T - ambient)
            return (
                xi_new,
                T,
                sigma,
                reanchor_after_heating(xi_new, T - sigma / m.CM, m.Ms, m.Mf, memory),
            )
        xi_a = memory.xi_A
        if (
            xi_a + (1.0 - xi_a) * cooling_shape(T_pred - sigma_pred / m.CM, m.Ms, m.Mf)
            > xi + START_THRESHOLD
        ):
            xi_new = brentq(
                self._cooling_residual, xi, 1.0, args=(xi, T_pred, latent, xi_a), xtol=XI_TOLERANCE
            )
            T = T_pred + latent * (xi_new - xi)
            sigma = stress(xi_new, T - ambient)
            return (
                xi_new,
                T,
                sigma,
                reanchor_after_cooling(xi_new, T - sigma / m.CA, m.As, m.Af, memory),
            )
        return xi, T_pred, sigma_pred, memory

    def _heating_residual(
        self, z: float, xi: float, T_pred: float, latent: float, xi_h: float
    ) -> float:
        # z - xi_h f_H(T(z) - sigma(z)/CA), T(z) = T_pred + latent (z - xi): increasing in z
        t = T_pred + latent * (z - xi)
        m = self.m
        return z - xi_h * heating_shape(t - self.stress(z, t - self.ambient) / m.CA, m.As, m.Af)

    def _cooling_residual(
        self, z: float, xi: float, T_pred: float, latent: float, xi_a: float
    ) -> float:
        # z - [xi_A + (1 - xi_A) f_C(T(z) - sigma(z)/CM)]: increasing in z
        t = T_pred + latent * (z - xi)
        m = self.m
        f_c = cooling_shape(t - self.stress(z, t - self.ambient) / m.CM, m.Ms, m.Mf)
        return z - (xi_a + (1.0 - xi_a) * f_c)
