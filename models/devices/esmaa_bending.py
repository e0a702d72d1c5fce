"""``esmaa_bending``: seed 003's planar bending ESMAA, open loop or under the P+ controller.

An elastic rod with an actuating wire w1 ("U" memory, on the axis) and a restoring wire w2
(straight memory, at offset d_1). Each wire is PWM-heated (models.thermal_pwm), its martensite
fraction follows the exponential law with minor loops (models.constitutive.exponential_law), and
the rod curvature follows eq 26 (models.elements.bending_rod). Both wires start at ambient, fully
martensite (R = 1), on a cooling branch; the rod starts straight.

Two devices share the plant:

- ``EsmaaBending`` (``esmaa_bending``): inputs ``duty_1`` and ``duty_2`` (kind duty);
- ``EsmaaBendingPPlus`` (``esmaa_bending_pplus``): the paper's P+ loop, duty_1 =
  clip(Kp (k_ref - k), 0, 1) computed at t_0 + j Ts and held for Ts (zero-order hold),
  duty_2 = 0. The reference comes from ``geometry.curvature_reference: [[t, k_ref], ...]``
  (steps, 1/m) because protocols have no curvature kind.

Temperatures are stepped exactly at constant duty, and R is an algebraic function of T on each
branch, so held duties give results that do not depend on the step; linearly interpolated duties
use the midpoint duty of each step (second order).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from models.base import (
    Experiment,
    Headline,
    Inputs,
    InputSpec,
    OutputSpec,
    Simulation,
    check_inputs,
)
from models.constitutive.exponential_law import COOLING, advance, check_exponential_law
from models.elements.bending_rod import (
    max_curvature,
    restoring_wire_curvature,
    rod_curvature,
    stiffness_ratio,
)
from models.errors import SetupError, SimulationError
from models.grid import integration_grid
from models.material import ParamRow, parameter_specs, shared
from models.parameter_sets.seed003 import AMBIENT_C, PAPER_AIR_RESTORING, PAPER_K_MAX, SEED_003
from models.parameters import ParameterSet
from models.protocol import Protocol
from models.setup_keys import GeometryUnits
from models.thermal_pwm import (
    check_duty,
    full_duty_rise,
    hold_duty,
    pwm_step,
    sample_instants,
    wire_time_constant,
)

VERSION = "1"
DEFAULT_MAX_STEP = 0.01  # s; held duties are exact at any step, ramps converge (tests)
STRAIGHT_FRACTION = 0.98  # R_m1 at which the rod counts as straight (SEED_NOTES A 2.3)

_DECLARED = [
    ParamRow(
        name="E_rod", unit="Pa", lower=1e3, upper=1e11, description="Young's modulus of the rod"
    ),
    ParamRow(name="R_r", unit="m", lower=1e-4, upper=0.1, description="rod radius"),
    shared("Ea", "Young's modulus of the wire, austenite"),
    shared("Em", "Young's modulus of the wire, martensite"),
    ParamRow(
        name="d_1",
        unit="m",
        lower=0.0,
        upper=0.05,
        description="offset of the restoring wire w2 from the rod axis",
    ),
    ParamRow(name="r_s", unit="m", lower=1e-5, upper=5e-3, description="wire radius"),
    ParamRow(
        name="k_r",
        unit="1/m",
        lower=0.1,
        upper=1e4,
        description="recoverable curvature of the actuating wire, k'_max",
    ),
    ParamRow(
        name="L", unit="m", lower=1e-3, upper=1.0, description="actuator (rod and wire) length"
    ),
    ParamRow(
        name="k_H",
        unit="1/degC",
        lower=1e-3,
        upper=100.0,
        description="exponential-law constant, heating (eq 1)",
    ),
    ParamRow(
        name="beta_H",
        unit="degC",
        lower=-50.0,
        upper=250.0,
        description="exponential-law mid temperature, heating (eq 1)",
    ),
    ParamRow(
        name="k_C",
        unit="1/degC",
        lower=1e-3,
        upper=100.0,
        description="exponential-law constant, cooling (eq 1)",
    ),
    ParamRow(
        name="beta_C",
        unit="degC",
        lower=-50.0,
        upper=250.0,
        description="exponential-law mid temperature, cooling (eq 1)",
    ),
    shared("rho", "wire density", 1000.0, upper=20000.0),
    shared("c_p", "wire specific heat", 50.0, upper=5000.0),
    ParamRow(
        name="rho_e",
        unit="ohm*m",
        lower=1e-8,
        upper=1e-5,
        description="wire electrical resistivity",
    ),
    ParamRow(name="I_max", unit="A", lower=1e-3, upper=100.0, description="current at duty 1"),
    shared("h", "effective heat transfer coefficient, wire -> rod -> air"),
]
_CONTROLLER = [
    ParamRow(
        name="Kp",
        unit="m",
        lower=1e-6,
        upper=10.0,
        description="P+ gain: duty per 1/m of curvature error",
    ),
    ParamRow(
        name="Ts",
        unit="s",
        lower=1e-5,
        upper=10.0,
        description="P+ sampling period (zero-order hold)",
    ),
]

PARAMETERS = parameter_specs(_DECLARED, SEED_003)
PPLUS_PARAMETERS = PARAMETERS + parameter_specs(_CONTROLLER, SEED_003)

OUTPUTS: tuple[OutputSpec, ...] = (
    OutputSpec("curvature", "1/m", "rod curvature (eq 26)"),
    OutputSpec("temperature_1", "degC", "temperature of the actuating wire w1"),
    OutputSpec("temperature_2", "degC", "temperature of the restoring wire w2"),
    OutputSpec("martensite_fraction_1", "1", "martensite fraction R_m of w1"),
    OutputSpec("martensite_fraction_2", "1", "martensite fraction R_m of w2"),
    OutputSpec("duty_1", "1", "PWM duty applied to w1 (held over each step)"),
    OutputSpec("duty_2", "1", "PWM duty applied to w2 (held over each step)"),
)

# positions in the constants array of the compiled kernel
(AMB, RISE, TAU, KH, BH, KC, BC, KR, KMAX2, ALPHA, D1, KP) = range(12)


@dataclass(frozen=True, kw_only=True)
class EsmaaSetup:
    """Ambient temperature [degC], the wire modulus used in alpha, and the P+ reference."""

    ambient_c: float
    wire_modulus: str
    reference_time: np.ndarray | None = None  # [s], break points of k_ref
    reference_value: np.ndarray | None = None  # [1/m]


def _parse_setup(geometry: Mapping[str, Any], ambient_c: float, closed: bool) -> EsmaaSetup:
    allowed = {"wire_modulus", "curvature_reference"} if closed else {"wire_modulus"}
    unknown = sorted(set(geometry) - allowed)
    if unknown:
        raise SetupError(
            f"geometry.{unknown[0]}: unknown key; expected one of: {', '.join(sorted(allowed))}"
        )
    if not math.isfinite(ambient_c):
        raise SetupError(f"ambient_c: must be finite, found {ambient_c!r}")
    modulus = geometry.get("wire_modulus", "martensite")
    if modulus not in ("martensite", "austenite"):
        raise SetupError(
            f"geometry.wire_modulus: expected martensite or austenite, found {modulus!r}"
        )
    if not closed:
        return EsmaaSetup(ambient_c=float(ambient_c), wire_modulus=modulus)
    steps = np.asarray(geometry.get("curvature_reference", []), dtype=float)
    if steps.ndim != 2 or steps.shape[1] != 2 or steps.shape[0] == 0:
        raise SetupError(
            f"geometry.curvature_reference: expected [[t_s, k_per_m], ...], found shape {steps.shape}"
        )
    if not np.all(np.isfinite(steps)) or np.any(np.diff(steps[:, 0]) <= 0):
        raise SetupError("geometry.curvature_reference: times must be finite and increasing")
    return EsmaaSetup(
        ambient_c=float(ambient_c),
        wire_modulus=modulus,
        reference_time=steps[:, 0].copy(),
        reference_value=steps[:, 1].copy(),
    )


def plant_constants(params: ParameterSet, setup: EsmaaSetup) -> np.ndarray:
    """The constants array of the compiled kernel (positions AMB ... KP) from ``params``."""
    p = params
    check_exponential_law(kH=p["k_H"], betaH=p["beta_H"], kC=p["k_C"], betaC=p["beta_C"])
    e_wire = p["Em"] if setup.wire_modulus == "martensite" else p["Ea"]
    alpha = stiffness_ratio(p["E_rod"], p["R_r"], e_wire, wire_radius=p["r_s"])
    k_max2 = restoring_wire_curvature(max_curvature(p["k_r"], alpha), alpha, p["d_1"])
    gain = p["Kp"] if "Kp" in tuple(p) else 0.0  # ParameterSet.__contains__ raises
    return np.array(
        [
            setup.ambient_c,
            full_duty_rise(p["I_max"], p["rho_e"], p["h"], radius=p["r_s"]),
            wire_time_constant(p["rho"], p["c_p"], p["r_s"], h=p["h"]),
            p["k_H"],
            p["beta_H"],
            p["k_C"],
            p["beta_C"],
            p["k_r"],
            k_max2,
            alpha,
            p["d_1"],
            gain,
        ]
    )


@njit(cache=True)
def _integrate(time, duty1, duty2, closed, sampled, reference, c, out):
    """Fill out[0:7] = curvature, T1, T2, R1, R2, duty1, duty2 over the grid ``time``."""
    T1 = T2 = c[AMB]
    R1 = R2 = 1.0
    b1 = b2 = COOLING
    Tr1 = Tr2 = c[AMB]
    Rr1 = Rr2 = 1.0
    k = rod_curvature(R1, R2, c[KR], c[KMAX2], c[ALPHA], c[D1])
    d1 = d2 = 0.0
    n = time.size
    out[0, 0], out[1, 0], out[2, 0], out[3, 0], out[4, 0] = k, T1, T2, R1, R2
    for i in range(n - 1):
        if closed:
            if sampled[i]:
                d1 = hold_duty(c[KP] * (reference[i] - k))  # P+: proportional, then the diode
        else:
            d1, d2 = duty1[i], duty2[i]
        out[5, i], out[6, i] = d1, d2
        decay = math.exp(-(time[i + 1] - time[i]) / c[TAU])
        T1n = pwm_step(T1, d1, c[AMB], c[RISE], decay)
        T2n = pwm_step(T2, d2, c[AMB], c[RISE], decay)
        R1, b1, Tr1, Rr1 = advance(T1n, T1, R1, b1, Tr1, Rr1, c[KH], c[BH], c[KC], c[BC])
        R2, b2, Tr2, Rr2 = advance(T2n, T2, R2, b2, Tr2, Rr2, c[KH], c[BH], c[KC], c[BC])
        T1, T2 = T1n, T2n
        k = rod_curvature(R1, R2, c[KR], c[KMAX2], c[ALPHA], c[D1])
        out[0, i + 1], out[1, i + 1], out[2, i + 1], out[3, i + 1], out[4, i + 1] = (
            k,
            T1,
            T2,
            R1,
            R2,
        )
    if closed and sampled[n - 1]:  # the last node is a sample instant: its own duty
        d1 = hold_duty(c[KP] * (reference[n - 1] - k))
    out[5, n - 1], out[6, n - 1] = d1, d2


def _simulation(name: str, grid, index, *, out, info) -> Simulation:
    outputs = {spec.name: out[row][index] for row, spec in enumerate(OUTPUTS)}
    return Simulation(
        device=name,
        time=grid[index],
        outputs=outputs,
        units={o.name: o.unit for o in OUTPUTS},
        info=info,
    )


def restoring_time(simulation: Simulation, switch_off: float) -> float:
    """Time [s] after ``switch_off`` until R_m1 first reaches STRAIGHT_FRACTION (interpolated).

    NaN when the rod never bent before ``switch_off`` or never straightened after it.
    """
    t, r = simulation.time, simulation["martensite_fraction_1"]
    after = np.flatnonzero((t >= switch_off) & (r >= STRAIGHT_FRACTION))
    if after.size == 0 or not np.any(r[t <= switch_off] < STRAIGHT_FRACTION):
        return math.nan  # never straightened, or never bent
    j = int(after[0])
    if j == 0 or t[j - 1] < switch_off:
        return float(t[j] - switch_off)
    share = (STRAIGHT_FRACTION - r[j - 1]) / (r[j] - r[j - 1])
    return float(t[j - 1] + share * (t[j] - t[j - 1]) - switch_off)


class EsmaaBending:
    """The ``esmaa_bending`` device, open loop (see the module docstring)."""

    name = "esmaa_bending"
    version = VERSION
    seed = "003"
    description = "Planar bending ESMAA: rod with actuating and restoring SMA wires, PWM duty"
    parameters = PARAMETERS
    default_free = ("k_H", "beta_H", "k_C", "beta_C", "h")
    inputs = (
        InputSpec("duty_1", ("duty",), "PWM duty of the actuating wire w1, 0..1"),
        InputSpec("duty_2", ("duty",), "PWM duty of the restoring wire w2, 0..1"),
    )
    outputs = OUTPUTS
    geometry_units: GeometryUnits = {}  # no number of the geometry can be a per-session parameter

    def setup(self, geometry: Mapping[str, Any], ambient_c: float) -> EsmaaSetup:
        """EsmaaSetup from ``geometry: {wire_modulus: martensite | austenite}`` (optional)."""
        return _parse_setup(geometry, ambient_c, closed=False)

    def simulate(
        self,
        params: ParameterSet,
        inputs: Inputs,
        time: np.ndarray,
        *,
        setup: EsmaaSetup,
        max_step: float = DEFAULT_MAX_STEP,
    ) -> Simulation:
        """Outputs at ``time`` [s] for the duties ``inputs["duty_1"]``, ``inputs["duty_2"]``."""
        check_inputs(self.name, self.inputs, inputs)
        for name in ("duty_1", "duty_2"):
            check_duty(name, inputs[name].values)
        breaks = np.union1d(inputs["duty_1"].time, inputs["duty_2"].time)
        grid, index = integration_grid(np.asarray(time, dtype=float), breaks, max_step)
        mid = 0.5 * (grid[:-1] + grid[1:])
        duties = [np.append(inputs[n].value_at(mid), 0.0) for n in ("duty_1", "duty_2")]
        out = np.empty((7, grid.size))
        _integrate(
            grid,
            duties[0],
            duties[1],
            False,
            np.zeros(grid.size, np.bool_),
            np.zeros(grid.size),
            plant_constants(params, setup),
            out,
        )
        return _simulation(self.name, grid, index, out=out, info={"steps": grid.size - 1})

    def seed_experiment(self) -> Experiment:
        """w1 at duty 0.141 (about 85 degC) for 20 s, then air cooling for 10 s."""
        return Experiment(
            description="actuating wire w1 at duty 0.141 (steady 85 degC) for 20 s, then air "
            "cooling; restoring wire w2 off",
            inputs={
                "duty_1": Protocol.steps("duty", [[0.0, 0.141], [20.0, 0.0]]),
                "duty_2": Protocol.steps("duty", [[0.0, 0.0]]),
            },
            geometry={"wire_modulus": "martensite"},
            ambient_c=AMBIENT_C,
            t_end=30.0,
        )

    def headlines(self, simulation: Simulation) -> tuple[Headline, ...]:
        """Largest curvature (paper 28.5 1/m) and the air restoring time after w1 switches off."""
        duty = simulation["duty_1"]
        on = np.flatnonzero(duty > 0.0)
        off = float(simulation.time[on[-1] + 1]) if on.size and on[-1] + 1 < duty.size else 0.0
        return (
            Headline(
                name="maximum curvature",
                value=float(simulation["curvature"].max()),
                unit="1/m",
                paper=PAPER_K_MAX,
                source="seed 003 V.A (measured); SEED_NOTES A 2.3: 27.63 1/m",
            ),
            Headline(
                name="air restoring time (R_m1 back to 0.98)",
                value=restoring_time(simulation, off),
                unit="s",
                paper=PAPER_AIR_RESTORING,
                source="seed 003 Table 2; h is DERIVED from it (SEED_NOTES A 2.3), not a check",
            ),
        )


class EsmaaBendingPPlus:
    """The ``esmaa_bending_pplus`` device: the P+ loop on w1 (see the module docstring)."""

    name = "esmaa_bending_pplus"
    version = VERSION
    seed = "003"
    description = "Planar bending ESMAA under the paper's P+ curvature controller"
    parameters = PPLUS_PARAMETERS
    default_free = ("k_H", "beta_H", "k_C", "beta_C", "h")
    inputs: tuple[InputSpec, ...] = ()
    outputs = OUTPUTS
    geometry_units: GeometryUnits = {}  # no number of the geometry can be a per-session parameter

    def setup(self, geometry: Mapping[str, Any], ambient_c: float) -> EsmaaSetup:
        """EsmaaSetup from ``geometry: {curvature_reference: [[t, k_ref], ...], wire_modulus}``."""
        return _parse_setup(geometry, ambient_c, closed=True)

    def simulate(
        self,
        params: ParameterSet,
        inputs: Inputs,
        time: np.ndarray,
        *,
        setup: EsmaaSetup,
        max_step: float = DEFAULT_MAX_STEP,
    ) -> Simulation:
        """Closed-loop outputs at ``time`` [s]; the controller samples from the grid start on."""
        check_inputs(self.name, self.inputs, inputs)
        if setup.reference_time is None:
            raise SetupError("geometry.curvature_reference: required by the P+ device")
        time = np.asarray(time, dtype=float)
        if time.ndim != 1 or time.size == 0:
            raise SimulationError("output times must be a non-empty 1-D array")
        start = min(0.0, float(time[0]))  # the grid start, where the controller first samples
        instants = sample_instants(start, float(time[-1]), params["Ts"])
        grid, index = integration_grid(time, instants, max_step)
        sampled = np.isin(grid, instants)
        at = np.clip(np.searchsorted(setup.reference_time, grid, side="right") - 1, 0, None)
        reference = setup.reference_value[at]  # steps: hold from each break point on
        out = np.empty((7, grid.size))
        _integrate(
            grid,
            np.zeros(grid.size),
            np.zeros(grid.size),
            True,
            sampled,
            reference,
            plant_constants(params, setup),
            out,
        )
        info = {"steps": grid.size - 1, "samples": int(sampled.sum()), "Kp": params["Kp"]}
        return _simulation(self.name, grid, index, out=out, info=info)

    def seed_experiment(self) -> Experiment:
        """A 10 1/m curvature step at t = 0, held for 5 s."""
        return Experiment(
            description="P+ control (Kp 0.05, Ts 15.4 ms) of a 10 1/m curvature step",
            inputs={},
            geometry={"wire_modulus": "martensite", "curvature_reference": [[0.0, 10.0]]},
            ambient_c=AMBIENT_C,
            t_end=5.0,
        )

    def headlines(self, simulation: Simulation) -> tuple[Headline, ...]:
        """Final curvature, duty, and the steady-state error duty / Kp."""
        kp = float(simulation.info["Kp"])
        note = "SEED_NOTES A 2.3: e_ss = duty_ss / Kp, 2.2-2.3 1/m for k_ref 5-20 (assumed plant)"
        return (
            Headline(
                name="final curvature",
                value=float(simulation["curvature"][-1]),
                unit="1/m",
                paper=None,
                source=note,
            ),
            Headline(
                name="final duty",
                value=float(simulation["duty_1"][-1]),
                unit="1",
                paper=None,
                source=note,
            ),
            Headline(
                name="steady-state error duty/Kp",
                value=float(simulation["duty_1"][-1]) / kp,
                unit="1/m",
                paper=None,
                source=note,
            ),
        )
