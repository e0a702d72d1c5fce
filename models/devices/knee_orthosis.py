"""``knee_orthosis`` (seed 004): antagonistic SMA springs on a pulley, and a geared DC motor.

Springs A and B pull on the two sides of the knee pulley (radius r_p) through a belt; their
extensions are (seed 004 eq 10) h_A = h_A0 + r_p theta and h_B = h_B0 - r_p theta, and a belt
only pulls, so F = K(xi) max(h, 0) with K(xi) of eq 12 (models.elements.spring_small).

- Clutch disengaged: the pulley is massless and unloaded, so it sits at the torque balance of
  eq 11, r_p (K_B h_B - K_A h_A) = 0, i.e. theta = (K_B h_B0 - K_A h_A0) / (r_p (K_A + K_B)).
- Clutch engaged: the motor's output shaft drives the knee through a belt of ratio N_b
  (d theta/dt = omega / N_b) against the springs' torque T_d = r_p (F_A - F_B) / N_b (eqs 16-17
  with the knee and leg inertia left out: seed 004 gives no numbers for them, SEED_NOTES A 4).
  On disengagement the massless pulley returns to the balance of eq 11.

Each spring is Joule heated by its own current (models.elements.spring_small); the motor follows
eqs 13-14 (models.elements.dc_motor), its load torque frozen at the step's mid-point (Heun).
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
from models.elements.dc_motor import MotorConstants, efficiency, motor_step, steady_state
from models.elements.spring_small import (
    SpringGeometry,
    SpringMaterial,
    integrate_spring,
    spring_rate,
)
from models.errors import ProtocolError, SetupError, SimulationError
from models.grid import integration_grid
from models.material import ParamRow, parameter_specs, shared, shared_rows
from models.parameter_sets import seed004
from models.parameter_sets.seed004 import SEED_004
from models.parameters import ParameterSet, ParamSpec
from models.protocol import Protocol
from models.setup_keys import GeometryUnits, keys_of

VERSION = "1"
DEFAULT_MAX_STEP = 0.01  # s; halving it changes every output by < 1e-6 of its range (tests)
RPM = 60.0 / (2.0 * math.pi)  # rpm per rad/s

_SPRING_ROWS = [  # the SMA springs' material (models.elements.spring_small.SpringMaterial)
    shared("As", "austenite start temperature"),
    shared("Af", "austenite finish temperature"),
    shared("Ms", "martensite start temperature"),
    shared("Mf", "martensite finish temperature"),
    *shared_rows("Ga", "Gm"),
    shared("h", "convection coefficient of the spring wire"),
    *shared_rows("c_p", "rho", "rho_eA", "rho_eM"),
]
_MOTOR_ROWS = [
    ParamRow(name="R_m", unit="ohm", lower=1e-3, upper=10.0, description="motor phase resistance"),
    ParamRow(name="L_m", unit="H", lower=1e-7, upper=1e-1, description="motor phase inductance"),
    ParamRow(
        name="K_b",
        unit="V*s/rad",
        lower=1e-3,
        upper=10.0,
        description="back-EMF constant, referred to the gear output shaft",
    ),
    ParamRow(
        name="K_t",
        unit="N*m/A",
        lower=1e-3,
        upper=10.0,
        description="torque constant, referred to the gear output shaft",
    ),
    ParamRow(
        name="J_m",
        unit="kg*m^2",
        lower=1e-8,
        upper=1e-2,
        description="rotor inertia on the motor shaft",
    ),
    ParamRow(
        name="K_f",
        unit="N*m*s/rad",
        lower=0.0,
        upper=1.0,
        description="viscous friction (eq 14), output shaft",
    ),
    ParamRow(
        name="tau_c",
        unit="N*m",
        lower=0.0,
        upper=10.0,
        description="break-away friction torque (eq 14), output shaft",
    ),
]

PARAMETERS: tuple[ParamSpec, ...] = parameter_specs(_SPRING_ROWS + _MOTOR_ROWS, SEED_004)
_SPRING_NAMES = tuple(row.name for row in _SPRING_ROWS)

INPUTS: tuple[InputSpec, ...] = (
    InputSpec("current_a", ("current",), "heating current of spring A [A]"),
    InputSpec("current_b", ("current",), "heating current of spring B [A]"),
    InputSpec("motor_voltage", ("voltage",), "motor supply voltage [V]"),
    InputSpec("clutch", ("command",), "electromagnetic clutch: 1 engaged, 0 disengaged"),
)

OUTPUTS: tuple[OutputSpec, ...] = (
    OutputSpec("angle", "rad", "knee pulley angle theta of eq 10"),
    OutputSpec("force", "N", "tension of spring A"),
    OutputSpec("force_b", "N", "tension of spring B"),
    OutputSpec("angular_velocity", "rad/s", "speed of the motor's gear output shaft"),
    OutputSpec("motor_current", "A", "motor phase current"),
    OutputSpec("temperature_a", "degC", "temperature of spring A"),
    OutputSpec("temperature_b", "degC", "temperature of spring B"),
    OutputSpec("martensite_fraction_a", "1", "martensite fraction of spring A"),
    OutputSpec("martensite_fraction_b", "1", "martensite fraction of spring B"),
)

GEOMETRY_UNITS: GeometryUnits = {
    "spring.coil_radius_m": "m",
    "spring.wire_radius_m": "m",
    "spring.turns": "1",
    "pulley.radius_m": "m",
    "pulley.prestretch_a_m": "m",
    "pulley.prestretch_b_m": "m",
    "motor.gear_ratio": "1",
    "motor.belt_ratio": "1",
}
_KEYS = {section: keys_of(GEOMETRY_UNITS, section) for section in ("spring", "pulley", "motor")}


@dataclass(frozen=True, kw_only=True)
class KneeSetup:
    """Validated spring geometry, pulley, transmission and ambient temperature."""

    spring: SpringGeometry
    pulley_radius: float  # r_p [m]
    prestretch_a: float  # h_A0 [m]
    prestretch_b: float  # h_B0 [m]
    gear_ratio: float  # N_m [1]
    belt_ratio: float  # N_b [1]
    ambient_c: float


def _section(geometry: Mapping[str, Any], name: str) -> dict[str, float]:
    """The numbers of ``geometry[name]``, exactly the keys of ``_KEYS[name]``."""
    where = f"geometry.{name}"
    section = geometry.get(name)
    if not isinstance(section, Mapping):
        raise SetupError(f"{where}: required, a mapping with {', '.join(_KEYS[name])}")
    unknown = sorted(set(section) - set(_KEYS[name]))
    if unknown:
        raise SetupError(f"{where}.{unknown[0]}: unknown key; expected {', '.join(_KEYS[name])}")
    values = {}
    for key in _KEYS[name]:
        value = section.get(key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise SetupError(f"{where}.{key}: expected a number, found {value!r}")
        values[key] = float(value)
    return values


def _positive(where: str, value: float, allow_zero: bool = False) -> float:
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise SetupError(f"{where}: must be {bound}, found {value!r}")
    return value


@njit(cache=True)
def _balance(k_a, k_b, h_a0, h_b0, r_p):
    """Pulley angle of the torque balance, eq 11 [rad]."""
    return (k_b * h_b0 - k_a * h_a0) / (r_p * (k_a + k_b))


@njit(cache=True)
def _load(theta, k_a, k_b, h_a0, h_b0, r_p, n_b):
    """Springs' torque against the motor at its output shaft, r_p (F_A - F_B) / N_b [N m]."""
    f_a = k_a * max(h_a0 + r_p * theta, 0.0)
    f_b = k_b * max(h_b0 - r_p * theta, 0.0)
    return r_p * (f_a - f_b) / n_b


@njit(cache=True)
def _couple(time, voltage, engaged, k_a, k_b, geo, motor, theta_out, i_out, w_out):
    """Fill pulley angle, motor current and speed; geo = (h_A0, h_B0, r_p, N_b)."""
    h_a0, h_b0, r_p, n_b = geo
    R, L, K_b, K_t, J, K_f, tau_c = motor
    i, w, stuck = 0.0, 0.0, True
    theta = _balance(k_a[0], k_b[0], h_a0, h_b0, r_p)
    theta_out[0], i_out[0], w_out[0] = theta, i, w
    for n in range(time.size - 1):
        dt, u = time[n + 1] - time[n], voltage[n]
        if engaged[n]:
            ka, kb = 0.5 * (k_a[n] + k_a[n + 1]), 0.5 * (k_b[n] + k_b[n + 1])
            t_d = _load(theta, ka, kb, h_a0, h_b0, r_p, n_b)
            da = motor_step(i, w, stuck, u, t_d, dt, R, L, K_b, K_t, J, K_f, tau_c)[2]
            # Heun: the load torque at the mid-point angle of the predicted step
            t_d = _load(theta + 0.5 * da / n_b, ka, kb, h_a0, h_b0, r_p, n_b)
            i, w, da, stuck = motor_step(i, w, stuck, u, t_d, dt, R, L, K_b, K_t, J, K_f, tau_c)
            theta += da / n_b
        else:
            i, w, _, stuck = motor_step(i, w, stuck, u, 0.0, dt, R, L, K_b, K_t, J, K_f, tau_c)
            theta = _balance(k_a[n + 1], k_b[n + 1], h_a0, h_b0, r_p)
        theta_out[n + 1], i_out[n + 1], w_out[n + 1] = theta, i, w


def motor_constants(params: ParameterSet, gear_ratio: float) -> MotorConstants:
    """Output-referred motor constants; the rotor inertia is reflected by N_m^2."""
    return MotorConstants(
        resistance=params["R_m"],
        inductance=params["L_m"],
        back_emf=params["K_b"],
        torque_constant=params["K_t"],
        inertia=params["J_m"] * gear_ratio**2,
        viscous=params["K_f"],
        breakaway=params["tau_c"],
    )


def _clutch_values(protocol: Protocol) -> None:
    bad = protocol.values[(protocol.values != 0.0) & (protocol.values != 1.0)]
    if bad.size:
        raise ProtocolError(
            f"knee_orthosis: input 'clutch' must be 0 or 1, found {float(bad[0])!r}"
        )


class KneeOrthosis:
    """The ``knee_orthosis`` device (see the module docstring)."""

    name = "knee_orthosis"
    version = VERSION
    description = (
        "Hybrid knee orthosis: antagonistic Joule-heated SMA springs on a pulley "
        "and a geared DC motor behind a clutch"
    )
    seed = "004"
    parameters = PARAMETERS
    default_free = ("As", "Af", "Ms", "Mf", "Ga", "Gm")
    inputs = INPUTS
    outputs = OUTPUTS
    geometry_units = GEOMETRY_UNITS

    def setup(self, geometry: Mapping[str, Any], ambient_c: float) -> KneeSetup:
        """KneeSetup from ``geometry: {spring: {...}, pulley: {...}, motor: {...}}``."""
        unknown = sorted(set(geometry) - set(_KEYS))
        if unknown:
            raise SetupError(
                f"geometry.{unknown[0]}: unknown key; expected one of: {', '.join(_KEYS)}"
            )
        spring, pulley, motor = (_section(geometry, name) for name in _KEYS)
        if not math.isfinite(ambient_c):
            raise SetupError(f"ambient_c: must be finite, found {ambient_c!r}")
        return KneeSetup(
            spring=SpringGeometry(
                spring["coil_radius_m"], spring["wire_radius_m"], spring["turns"]
            ),
            pulley_radius=_positive("geometry.pulley.radius_m", pulley["radius_m"]),
            prestretch_a=_positive(
                "geometry.pulley.prestretch_a_m", pulley["prestretch_a_m"], allow_zero=True
            ),
            prestretch_b=_positive(
                "geometry.pulley.prestretch_b_m", pulley["prestretch_b_m"], allow_zero=True
            ),
            gear_ratio=_positive("geometry.motor.gear_ratio", motor["gear_ratio"]),
            belt_ratio=_positive("geometry.motor.belt_ratio", motor["belt_ratio"]),
            ambient_c=float(ambient_c),
        )

    def simulate(
        self,
        params: ParameterSet,
        inputs: Inputs,
        time: np.ndarray,
        *,
        setup: KneeSetup,
        max_step: float = DEFAULT_MAX_STEP,
    ) -> Simulation:
        """Outputs at ``time`` [s]; everything starts at rest, at ambient, martensite, at min(0, t0)."""
        check_inputs(self.name, self.inputs, inputs)
        _clutch_values(inputs["clutch"])
        material = SpringMaterial(**{name: params[name] for name in _SPRING_NAMES})
        motor = motor_constants(params, setup.gear_ratio)
        breaks = np.concatenate([inputs[spec.name].time for spec in INPUTS])
        grid, index = integration_grid(np.asarray(time, dtype=float), breaks, max_step)
        mid = 0.5 * (grid[:-1] + grid[1:])
        springs = [
            integrate_spring(
                material,
                setup.spring,
                setup.ambient_c,
                time=grid,
                current=inputs[name].value_at(mid),
            )
            for name in ("current_a", "current_b")
        ]
        theta, current, speed = np.empty(grid.size), np.empty(grid.size), np.empty(grid.size)
        _couple(
            grid,
            inputs["motor_voltage"].value_at(mid),
            inputs["clutch"].value_at(mid) > 0.5,
            springs[0].stiffness,
            springs[1].stiffness,
            (setup.prestretch_a, setup.prestretch_b, setup.pulley_radius, setup.belt_ratio),
            motor.args(),
            theta,
            current,
            speed,
        )
        if not np.all(np.isfinite(theta) & np.isfinite(speed)):
            raise SimulationError("knee_orthosis: angle or speed became non-finite")
        h_a = setup.prestretch_a + setup.pulley_radius * theta
        h_b = setup.prestretch_b - setup.pulley_radius * theta
        outputs = {
            "angle": theta,
            "force": springs[0].stiffness * np.maximum(h_a, 0.0),
            "force_b": springs[1].stiffness * np.maximum(h_b, 0.0),
            "angular_velocity": speed,
            "motor_current": current,
            "temperature_a": springs[0].temperature,
            "temperature_b": springs[1].temperature,
            "martensite_fraction_a": springs[0].martensite_fraction,
            "martensite_fraction_b": springs[1].martensite_fraction,
        }
        return Simulation(
            device=self.name,
            time=grid[index],
            outputs={name: values[index] for name, values in outputs.items()},
            units={o.name: o.unit for o in OUTPUTS},
            info=_info(material, motor, setup, steps=grid.size - 1, max_step=max_step),
        )

    def seed_experiment(self) -> Experiment:
        """SEED_NOTES A 3.3: spring A pre-stretched 100 mm heated at 3 A, B cold, motor at 24 V."""
        steps = Protocol.steps
        return Experiment(
            description="antagonistic pair, spring A pre-stretched 100 mm (its length), B installed "
            "at its free length; "
            "3.0 A through A from 1 s to 61 s, then cooling; motor at 24 V, clutch disengaged",
            inputs={
                "current_a": steps("current", [[0.0, 0.0], [1.0, 3.0], [61.0, 0.0]]),
                "current_b": steps("current", [[0.0, 0.0]]),
                "motor_voltage": steps("voltage", [[0.0, seed004.VOLTAGE]]),
                "clutch": steps("command", [[0.0, 0.0]]),
            },
            geometry={
                "spring": dict(seed004.SPRING_GEOMETRY),
                "pulley": dict(seed004.PULLEY_GEOMETRY),
                "motor": {"gear_ratio": seed004.GEAR_RATIO, "belt_ratio": 1.0},
            },
            ambient_c=23.0,
            t_end=120.0,
        )

    def headlines(self, simulation: Simulation) -> tuple[Headline, ...]:
        """Spring rates, peak spring force, rotation, and the motor's speeds and efficiency."""
        info, notes = simulation.info, "SEED_NOTES A 3.3"
        angle = simulation["angle"]
        return (
            Headline(
                name="spring rate, austenite (eq 7)",
                value=info["spring_rate_austenite"],
                unit="N/m",
                paper=9.105,
                source=f"{notes}: eq 7 with nu = 0.33 (the paper plots Fig. 6 only)",
            ),
            Headline(
                name="spring rate, martensite (eq 7)",
                value=info["spring_rate_martensite"],
                unit="N/m",
                paper=3.642,
                source=f"{notes}: eq 7 with nu = 0.33 (the paper plots Fig. 6 only)",
            ),
            Headline(
                name="max single-spring force",
                value=float(simulation["force"].max()),
                unit="N",
                paper=0.25,
                source=f"paper text; {notes}: 0.260 N under the ASSUMED 100 mm pre-stretch",
            ),
            Headline(
                name="pulley rotation on heating",
                value=float(angle.min() - angle[0]),
                unit="rad",
                paper=None,
                source=f"{notes}: -61 deg, with the ASSUMED r_p = 20 mm",
            ),
            Headline(
                name="final motor speed",
                value=float(simulation["angular_velocity"][-1] * RPM),
                unit="rpm",
                paper=589.0,
                source="paper Table III no-load speed (clutch disengaged here)",
            ),
            Headline(
                name="speed at rated torque 4.6 N m",
                value=info["speed_at_rated_torque"] * RPM,
                unit="rpm",
                paper=469.0,
                source=f"Table III rated speed (manufacturer); {notes}: eq 13 gives 514.2",
            ),
            Headline(
                name="efficiency at rated torque",
                value=info["efficiency_at_rated_torque"],
                unit="1",
                paper=0.67,
                source=f"paper Fig. 9 maximum ~67 %; {notes}: 65.7 % at T_N with R only",
            ),
        )


def _info(
    material: SpringMaterial,
    motor: MotorConstants,
    setup: KneeSetup,
    *,
    steps: int,
    max_step: float,
) -> dict[str, float]:
    """Closed-form numbers of the run's parameters that the headlines report."""
    voltage, torque = seed004.VOLTAGE, seed004.RATED_TORQUE
    return {
        "steps": steps,
        "max_step_s": max_step,
        "spring_rate_austenite": spring_rate(material.Ga, setup.spring),
        "spring_rate_martensite": spring_rate(material.Gm, setup.spring),
        "speed_at_rated_torque": steady_state(voltage, torque, motor)[1],
        "efficiency_at_rated_torque": efficiency(voltage, torque, motor),
    }
