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

The scalar equation is solved by Halley's method (``models.elements.wire_kinetics``). Steps
where no branch can move xi (outside the windows, or against the ratchet) skip the solve. The
loop is compiled with numba (``cache=True``: compiled once, then loaded from the cache that
``models.numba_cache`` sets up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numba import njit

from models.constitutive.liang_rogers import check_temperatures
from models.elements.wire_kinetics import (
    AMBIENT,
    EA,
    EM,
    EPS_INST,
    EPS_L,
    LOAD_CODES,
    THETA,
    moving_branch,
    solve_kinetics,
    solve_transformation,
    wire_stress,
)
from models.errors import ProtocolError, SetupError, SimulationError
from models.thermal import (
    convective_conductance,
    current_power,
    exponential_step,
    time_constant,
    voltage_power,
    wire_resistance,
)

STANDARD_GRAVITY = 9.80665  # m/s^2, for dead weights given as a mass
XI_TOLERANCE = 1e-13  # |residual| bound of the kinetics solve; the residual's slope is >= 1
# the Heun predictor's xi only sets the mean resistance of the step: an error of 1e-10 in it
# moves T by < 1e-12 K (dT/dxi_pred ~ (1 - exp(-dt/tau)) dR/R (T_target - T_amb) / 2)
PREDICTOR_TOLERANCE = 1e-10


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


@dataclass(frozen=True, kw_only=True)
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


@dataclass(frozen=True, kw_only=True)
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
        """The constants array of the compiled kernels (positions AS ... AMBIENT, wire_kinetics)."""
        m = self.material
        return np.array(
            [
                m.As,
                m.Af,
                m.Ms,
                m.Mf,
                m.CA,
                m.CM,
                m.Ea,
                m.Em,
                m.eps_L,
                m.Theta,
                self.sigma0,
                self.eps_inst,
                self.kappa,
                ambient_c,
            ]
        )


def integrate_wire(
    material: WireMaterial,
    geometry: WireGeometry,
    load: WireLoad,
    *,
    ambient_c: float,
    drive_kind: str,
    time: np.ndarray,
    drive: np.ndarray,
) -> WireHistory:
    """Step the wire over the grid ``time`` [s]; ``drive[n]`` holds over [time[n], time[n+1]).

    ``drive_kind`` is ``"current"`` [A] or ``"voltage"`` [V]. The wire starts at ``ambient_c``,
    fully martensite, at rest.
    """
    if drive_kind not in ("current", "voltage"):
        raise ProtocolError(
            f"sma wire: expected a drive kind 'current' or 'voltage', found {drive_kind!r}"
        )
    mech = WireMechanics(material, geometry, load)
    m = material
    d, length = geometry.diameter, geometry.length
    c = mech.constants(ambient_c)
    r_austenite = wire_resistance(0.0, m.rho_eA, m.rho_eM, length, d)
    r_martensite = wire_resistance(1.0, m.rho_eA, m.rho_eM, length, d)
    # rows: temperature, xi, stress (the stepper), strain, displacement, force, resistance
    states = np.empty((7, time.size))
    _integrate(
        np.ascontiguousarray(time, dtype=np.float64),
        np.ascontiguousarray(drive, dtype=np.float64),
        drive_kind == "current",
        c,
        mech.code,
        time_constant(m.rho, m.c_p, d, m.h),
        convective_conductance(m.h, d, length),
        m.dH / m.c_p,  # temperature change per unit change of xi [K]
        r_austenite,
        r_martensite,
        states[0],
        states[1],
        states[2],
    )
    if not _observables(
        states, mech.code, c, r_austenite, r_martensite, mech.parent_length, geometry.area
    ):
        raise SimulationError("sma wire: temperature became non-finite; check h, c_p and the drive")
    temperature, xi, stress, strain, displacement, force, resistance = states
    return WireHistory(
        time=time,
        temperature=temperature,
        martensite_fraction=xi,
        stress=stress,
        strain=strain,
        displacement=displacement,
        force=force,
        resistance=resistance,
    )


@njit(cache=True)
def _observables(states, code, c, r_austenite, r_martensite, parent_length, area):
    """Fill rows 3-6 of ``states`` (strain, displacement, force, resistance) from rows 0-2.

    Strain from the constitutive law (eps_inst when blocked). False if a temperature is not
    finite.
    """
    finite = True
    for k in range(states.shape[1]):
        T, xi, sigma = states[0, k], states[1, k], states[2, k]
        finite &= math.isfinite(T)
        strain = c[EPS_INST]
        if code != 2:
            e = c[EA] + xi * (c[EM] - c[EA])
            strain = (sigma - c[THETA] * (T - c[AMBIENT])) / e + c[EPS_L] * xi
        states[3, k] = strain
        states[4, k] = parent_length * (c[EPS_INST] - strain)
        states[5, k] = sigma * area
        states[6, k] = r_martensite * xi + r_austenite * (1.0 - xi)
    return finite


@njit(cache=True)
def _integrate(
    time,
    drive,
    current_drive,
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
    dz = 0.0  # change of xi over the last step: the next kinetics solve starts at xi + dz
    T_out[0], xi_out[0], sigma_out[0] = T, xi, wire_stress(code, xi, 0.0, c)
    for k in range(time.size - 1):
        dt = time[k + 1] - time[k]
        decay = math.exp(-dt / tau)
        target = _target(current_drive, drive[k], xi, r_austenite, r_martensite, h_area, ambient)
        T_pred = exponential_step(T, target, decay)
        sigma_pred = wire_stress(code, xi, T_pred - ambient, c)
        branch, candidate = moving_branch(xi, T_pred, sigma_pred, xi_h, xi_a, c)
        if branch == 0:
            # no branch moves xi (outside the windows, or the ratchet holds): no solve
            T, sigma, dz = T_pred, sigma_pred, 0.0
        else:
            # latent heat released at a constant rate over the step relaxes like the rest:
            # its share left at the end of the step is tau/dt (1 - exp(-dt/tau))
            latent_step = latent * (1.0 - decay) * tau / dt
            step = solve_transformation(
                branch,
                candidate,
                xi,
                T_pred,
                latent_step,
                xi_h,
                xi_a,
                xi + dz,
                PREDICTOR_TOLERANCE,
                c,
                code,
            )
            if step[0] != xi:
                # transforming: redo the thermal step with the power at the mean fraction (Heun)
                x_mean = 0.5 * (xi + step[0])
                target = _target(
                    current_drive, drive[k], x_mean, r_austenite, r_martensite, h_area, ambient
                )
                T_pred = exponential_step(T, target, decay)
                step = solve_kinetics(
                    xi, T_pred, latent_step, xi_h, xi_a, step[0], XI_TOLERANCE, c, code
                )
            dz = step[0] - xi
            xi, T, sigma, xi_h, xi_a = step
        T_out[k + 1], xi_out[k + 1], sigma_out[k + 1] = T, xi, sigma


@njit(cache=True)
def _target(current_drive, drive, xi, r_austenite, r_martensite, h_area, ambient):
    """Temperature [degC] the wire relaxes to at fraction xi (drive kind fixed per call)."""
    r = r_martensite * xi + r_austenite * (1.0 - xi)
    if current_drive:
        return ambient + current_power(drive, r) / h_area
    return ambient + voltage_power(drive, r) / h_area
