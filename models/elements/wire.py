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
in xi), so stress feedback and latent heat never overshoot. A step that transforms is redone
with the power at the mean fraction (Heun), and the latent heat of a step relaxes like the
rest of the temperature, which makes the scheme second order in the step.

The loop is compiled with numba (``cache=True``: compiled once, then loaded from __pycache__).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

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
from models.thermal import exponential_step, joule_power, time_constant, wire_resistance

STANDARD_GRAVITY = 9.80665  # m/s^2, for dead weights given as a mass
XI_TOLERANCE = 1e-13  # |residual| bound of the kinetics solve; the residual's slope is >= 1
START_THRESHOLD = 1e-15  # a branch must move xi by more than this to count as transforming
MAX_ITERATIONS = 200  # of the kinetics solve; Illinois converges in ~10, bisection in ~45
LOAD_CODES = {"dead_weight": 0, "bias_spring": 1, "blocked": 2}
# positions in the constants array the compiled kernel receives
(AS, AF, MS, MF, CA, CM, EA, EM, EPS_L, THETA, SIGMA0, EPS_INST, KAPPA, AMBIENT) = range(14)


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
        self.code = LOAD_CODES[load.kind]

    def constants(self, ambient_c: float) -> np.ndarray:
        """The constants array of the compiled kernel (positions AS ... AMBIENT)."""
        m = self.material
        return np.array(
            [m.As, m.Af, m.Ms, m.Mf, m.CA, m.CM, m.Ea, m.Em, m.eps_L, m.Theta,
             self.sigma0, self.eps_inst, self.kappa, ambient_c]
        )  # fmt: skip

    def strain(self, xi: np.ndarray, dT: np.ndarray, stress: np.ndarray) -> np.ndarray:
        """Strain [1] from the constitutive law (equal to eps_inst when blocked)."""
        if self.load.kind == "blocked":
            return np.full_like(np.asarray(xi, dtype=float), self.eps_inst)
        m = self.material
        e = m.Ea + xi * (m.Em - m.Ea)
        return (stress - m.Theta * dT) / e + m.eps_L * xi


@njit(cache=True)
def _stress(code: int, xi: float, dT: float, c: np.ndarray) -> float:
    if code == 0:  # dead weight
        return c[SIGMA0]
    e = c[EA] + xi * (c[EM] - c[EA])
    if code == 1:
        # sigma = E(eps - eps_L xi) + Theta dT  and  sigma = sigma0 + kappa (eps_inst - eps)
        s = c[SIGMA0] + c[KAPPA] * c[EPS_INST]
        return (e * (s - c[KAPPA] * c[EPS_L] * xi) + c[KAPPA] * c[THETA] * dT) / (e + c[KAPPA])
    return e * (c[EPS_INST] - c[EPS_L] * xi) + c[THETA] * dT  # blocked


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
    n = time.size
    temperature, xi_out, sigma_out = np.empty(n), np.empty(n), np.empty(n)
    _integrate(
        np.ascontiguousarray(time, dtype=np.float64),
        np.ascontiguousarray(drive, dtype=np.float64),
        drive_kind,
        mech.constants(ambient_c),
        mech.code,
        time_constant(m.rho, m.c_p, d, m.h),
        m.h * math.pi * d * length,
        m.dH / m.c_p,  # temperature change per unit change of xi [K]
        wire_resistance(0.0, m.rho_eA, m.rho_eM, length, d),
        wire_resistance(1.0, m.rho_eA, m.rho_eM, length, d),
        temperature,
        xi_out,
        sigma_out,
    )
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


@njit(cache=True)
def _integrate(
    time,
    drive,
    drive_kind,
    c,
    code,
    tau,
    h_area,
    latent,
    r_austenite,
    r_martensite,
    T_out,
    xi_out,
    sigma_out,
):
    """Fill T_out, xi_out, sigma_out over the grid; the wire starts at rest, martensite."""
    ambient = c[AMBIENT]
    T, xi, xi_h, xi_a = ambient, 1.0, 1.0, 1.0
    T_out[0], xi_out[0], sigma_out[0] = T, xi, _stress(code, xi, 0.0, c)
    for k in range(time.size - 1):
        dt = time[k + 1] - time[k]
        decay = math.exp(-dt / tau)
        # latent heat released at a constant rate over the step relaxes like the rest:
        # its share left at the end of the step is tau/dt (1 - exp(-dt/tau))
        latent_step = latent * (1.0 - decay) * tau / dt
        r = r_martensite * xi + r_austenite * (1.0 - xi)
        target = ambient + joule_power(drive_kind, drive[k], r) / h_area
        T_pred = exponential_step(T, target, decay)
        step = _kinetics(xi, T_pred, latent_step, xi_h, xi_a, c, code)
        if step[0] != xi:
            # transforming: redo the thermal step with the power at the mean fraction (Heun)
            x_mean = 0.5 * (xi + step[0])
            r = r_martensite * x_mean + r_austenite * (1.0 - x_mean)
            target = ambient + joule_power(drive_kind, drive[k], r) / h_area
            step = _kinetics(
                xi, exponential_step(T, target, decay), latent_step, xi_h, xi_a, c, code
            )
        xi, T, sigma, xi_h, xi_a = step
        T_out[k + 1], xi_out[k + 1], sigma_out[k + 1] = T, xi, sigma


@njit(cache=True)
def _kinetics(xi, T_pred, latent, xi_h, xi_a, c, code):
    """(xi, T, sigma, xi_h, xi_A) after a step whose thermal prediction (frozen xi) is T_pred.

    ``latent`` [K] is the temperature change per unit change of xi within the step; xi_h and
    xi_A are the branch memory (models.constitutive.liang_rogers).
    """
    ambient = c[AMBIENT]
    sigma_pred = _stress(code, xi, T_pred - ambient, c)
    # the branch value at frozen (xi, sigma) brackets the root with xi: stress feedback and
    # latent heat only hold the transformation back (the residual is increasing in z)
    heating_candidate = xi_h * heating_shape(T_pred - sigma_pred / c[CA], c[AS], c[AF])
    if heating_candidate < xi - START_THRESHOLD:
        z = _solve(True, heating_candidate, xi, xi, T_pred, latent, xi_h, c, code)
        T = T_pred + latent * (z - xi)
        sigma = _stress(code, z, T - ambient, c)
        return z, T, sigma, xi_h, cooling_base_through(z, T - sigma / c[CM], c[MS], c[MF])
    cooling_candidate = xi_a + (1.0 - xi_a) * cooling_shape(
        T_pred - sigma_pred / c[CM], c[MS], c[MF]
    )
    if cooling_candidate > xi + START_THRESHOLD:
        z = _solve(False, xi, cooling_candidate, xi, T_pred, latent, xi_a, c, code)
        T = T_pred + latent * (z - xi)
        sigma = _stress(code, z, T - ambient, c)
        return z, T, sigma, heating_amplitude_through(z, T - sigma / c[CA], c[AS], c[AF]), xi_a
    return xi, T_pred, sigma_pred, xi_h, xi_a


@njit(cache=True)
def _residual(z, heating, xi, T_pred, latent, memory, c, code):
    """z - branch(T(z) - sigma(z)/C), T(z) = T_pred + latent (z - xi): slope >= 1 in z."""
    t = T_pred + latent * (z - xi)
    s = _stress(code, z, t - c[AMBIENT], c)
    if heating:
        return z - memory * heating_shape(t - s / c[CA], c[AS], c[AF])
    return z - (memory + (1.0 - memory) * cooling_shape(t - s / c[CM], c[MS], c[MF]))


@njit(cache=True)
def _solve(heating, lo, hi, xi, T_pred, latent, memory, c, code):
    """Root of the monotone residual on [lo, hi] (residual(lo) <= 0 <= residual(hi)).

    Illinois (regula falsi that halves a stale end's value). The residual's slope is at least
    1, so |residual(z)| <= XI_TOLERANCE bounds the error in z by the same amount.
    """
    f_lo = _residual(lo, heating, xi, T_pred, latent, memory, c, code)
    f_hi = _residual(hi, heating, xi, T_pred, latent, memory, c, code)
    if f_lo >= 0.0:
        return lo
    if f_hi <= 0.0:
        return hi
    side = 0
    z = lo
    for _ in range(MAX_ITERATIONS):
        z = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        if not lo < z < hi:
            z = 0.5 * (lo + hi)
        f = _residual(z, heating, xi, T_pred, latent, memory, c, code)
        if abs(f) <= XI_TOLERANCE:
            return z
        if f < 0.0:
            lo, f_lo = z, f
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = z, f
            if side == 1:
                f_lo *= 0.5
            side = 1
    return z
