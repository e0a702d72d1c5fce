"""``snake_wire``: the seed 000 snake robot, two joints each turned by a voltage-driven SMA wire.

Each joint (models.elements.snake_joint) has its own wire (inputs ``wire_1``, ``wire_2``, voltage
steps) and return spring; joint 1 turns links 2+3, joint 2 turns link 3. Outputs: the joint
rotations away from the 90 deg rest pose (``angle_1``, ``angle_2``), the wire temperatures and
martensite fractions. The kinetics is chosen in the setup: ``windowed`` (default, the textbook
Liang-Rogers law) or ``paper`` (the unswitched rate law that produces the paper's angles and
is singular for some parameter sets, SEED_NOTES A 1.3).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from models.base import (
    Experiment,
    Headline,
    Inputs,
    InputSpec,
    OutputSpec,
    Simulation,
    check_inputs,
)
from models.elements.snake_joint import (
    KERNELS,
    JointGeometry,
    JointHistory,
    JointMaterial,
    integrate_joint,
    link_inertias,
)
from models.errors import SetupError
from models.grid import integration_grid
from models.material import ParamRow, parameter_specs, shared, shared_rows
from models.parameter_sets.seed000 import SEED000, SEED000_GEOMETRY, XI_M
from models.parameters import ParameterSet, ParamSpec
from models.protocol import Protocol
from models.setup_keys import GeometryUnits, keys_of, number, only_keys

VERSION = "1"
# s; 1/140 of the shortest mechanical period (0.07 s). Halving it changes the angles by
# < 1e-5 (paper RK4) and < 5e-4 (windowed Verlet) of their range (test_snake_wire.py)
DEFAULT_MAX_STEP = 5e-4
PULSE_END = 20.0  # s, end of the seed experiment's pulse (SEED_NOTES A 1.2, ASSUMED)
PLATEAU_WINDOW = 2.0  # s; the plateau rotation is the mean over the pulse's last 2 s (A 1.4)

_DECLARED = [
    *shared_rows("As", "Af", "CA"),
    shared("Ms", "martensite start temperature (windowed law only)"),
    shared("Mf", "martensite finish temperature (windowed law only)"),
    shared("CM", "stress influence on Ms, Mf (windowed law only)"),
    ParamRow(
        name="D",
        unit="Pa",
        lower=1e9,
        upper=2e11,
        description="Young's modulus of the Liang-Rogers law (eq 6)",
    ),
    ParamRow(
        name="Omega",
        unit="Pa",
        lower=-2e10,
        upper=0.0,
        description="transformation tensor, Omega = -eps_L D (eq 6)",
    ),
    shared("Theta", "thermoelastic coefficient (eq 6)"),
    shared("h", "convection coefficient (eq 5)"),
    shared("c_p", "specific heat (eq 5)"),
    shared("rho", "density (wire mass of eq 5)"),
    *shared_rows("rho_eA", "rho_eM"),
    ParamRow(
        name="c_d",
        unit="N*m*s/rad",
        lower=0.0,
        upper=10.0,
        description="viscous damping of each joint (eq 4)",
    ),
]

PARAMETERS: tuple[ParamSpec, ...] = parameter_specs(_DECLARED, SEED000)

GEOMETRY_UNITS: GeometryUnits = {
    "links.half_length_m": "m",
    "links.mass_kg": "kg",
    "wire.radius_m": "m",
    "wire.length_m": "m",
    "spring.stiffness_n_m_per_rad": "N*m/rad",
}

OUTPUTS: tuple[OutputSpec, ...] = tuple(
    OutputSpec(f"{name}_{j}", unit, f"{text} {j}")
    for j in (1, 2)
    for name, unit, text in (
        ("angle", "rad", "rotation away from the 90 deg rest pose of joint"),
        ("temperature", "degC", "temperature of wire"),
        ("martensite_fraction", "1", "martensite fraction of wire"),
    )
)


@dataclass(frozen=True)
class SnakeSetup:
    """Validated geometry of both joints, the kinetics name and the ambient temperature."""

    joints: tuple[JointGeometry, JointGeometry]
    kinetics: str
    ambient_c: float


def _section(geometry: Mapping[str, Any], key: str) -> Mapping[str, Any]:
    keys = set(keys_of(GEOMETRY_UNITS, key))
    section = geometry.get(key)
    if not isinstance(section, Mapping):
        raise SetupError(f"geometry.{key}: expected a mapping with {', '.join(sorted(keys))}")
    only_keys(section, keys, f"geometry.{key}")
    return section


def _positive(section: Mapping[str, Any], key: str, where: str) -> float:
    value = number(section, key, where)
    if not (math.isfinite(value) and value > 0):
        raise SetupError(f"{where}.{key}: expected a positive number, found {value!r}")
    return value


class SnakeWire:
    """The ``snake_wire`` device (see the module docstring)."""

    name = "snake_wire"
    version = VERSION
    description = "Seed 000 snake robot: two joints, each an SMA wire against a torsional spring"
    seed = "000"
    parameters = PARAMETERS
    default_free = ("As", "Af", "CA", "h")
    inputs = (
        InputSpec("wire_1", ("voltage",), "voltage across the wire of joint 1 [V]"),
        InputSpec("wire_2", ("voltage",), "voltage across the wire of joint 2 [V]"),
    )
    outputs = OUTPUTS
    geometry_units = GEOMETRY_UNITS

    def setup(self, geometry: Mapping[str, Any], ambient_c: float) -> SnakeSetup:
        """SnakeSetup from ``geometry: {links: {half_length_m, mass_kg}, wire: {radius_m,
        length_m}, spring: {stiffness_n_m_per_rad}, kinetics: windowed | paper}``."""
        only_keys(geometry, {"links", "wire", "spring", "kinetics"}, "geometry")
        links, wire, spring = (_section(geometry, key) for key in ("links", "wire", "spring"))
        kinetics = geometry.get("kinetics", "windowed")
        if kinetics not in KERNELS:
            raise SetupError(
                f"geometry.kinetics: expected one of {', '.join(KERNELS)}, found {kinetics!r}"
            )
        if not math.isfinite(ambient_c):
            raise SetupError(f"ambient_c: must be finite, found {ambient_c!r}")
        arm = _positive(links, "half_length_m", "geometry.links")
        inertias = link_inertias(arm, _positive(links, "mass_kg", "geometry.links"))
        joints = tuple(
            JointGeometry(
                arm=arm,
                wire_radius=_positive(wire, "radius_m", "geometry.wire"),
                wire_length=_positive(wire, "length_m", "geometry.wire"),
                stiffness=_positive(spring, "stiffness_n_m_per_rad", "geometry.spring"),
                inertia=inertia,
            )
            for inertia in inertias
        )
        return SnakeSetup(joints, kinetics, float(ambient_c))  # type: ignore[arg-type]

    def simulate(
        self,
        params: ParameterSet,
        inputs: Inputs,
        time: np.ndarray,
        *,
        setup: SnakeSetup,
        max_step: float = DEFAULT_MAX_STEP,
    ) -> Simulation:
        """Outputs at ``time`` [s]; both joints start at rest, martensite, at min(0, t0)."""
        check_inputs(self.name, self.inputs, inputs)
        material = JointMaterial(**{spec.name: params[spec.name] for spec in PARAMETERS})
        if not material.As < material.Af:
            raise SetupError(
                f"parameters 'As' ({material.As!r}) and 'Af' ({material.Af!r}): As must be below Af"
            )
        breaks = np.concatenate([inputs["wire_1"].time, inputs["wire_2"].time])
        grid, index = integration_grid(np.asarray(time, dtype=float), breaks, max_step)
        midpoints = 0.5 * (grid[:-1] + grid[1:])
        outputs: dict[str, np.ndarray] = {}
        for j, joint in enumerate(setup.joints, start=1):
            history: JointHistory = integrate_joint(
                material,
                joint,
                setup.ambient_c,
                kinetics=setup.kinetics,
                time=grid,
                voltage=inputs[f"wire_{j}"].value_at(midpoints),
                xi_M=XI_M,
            )
            outputs[f"angle_{j}"] = history.angle[index]
            outputs[f"temperature_{j}"] = history.temperature[index]
            outputs[f"martensite_fraction_{j}"] = history.martensite_fraction[index]
        return Simulation(
            device=self.name,
            time=grid[index],
            outputs=outputs,
            units={o.name: o.unit for o in OUTPUTS},
            info={"steps": grid.size - 1, "max_step_s": max_step, "kinetics": setup.kinetics},
        )

    def seed_experiment(self) -> Experiment:
        """6 V on both wires from 0 to 20 s, then off to 50 s; K = 110 N m/rad, L_w = 0.7 m."""
        pulse = Protocol.steps("voltage", [[0.0, 6.0], [PULSE_END, 0.0]])
        return Experiment(
            description="seed 000 Fig. 7: 6 V on both wires 0-20 s, then cooling to 50 s; "
            "K = 110 N m/rad, L_w = 0.7 m, r_w = 0.25 mm",
            inputs={"wire_1": pulse, "wire_2": pulse},
            geometry=copy.deepcopy(SEED000_GEOMETRY),
            ambient_c=23.0,
            t_end=50.0,
        )

    def headlines(self, simulation: Simulation) -> tuple[Headline, ...]:
        """Peak wire temperature and plateau rotation of each joint, next to 80 degC / 5.5 deg."""
        kinetics = simulation.info.get("kinetics", "windowed")
        source = (
            f"seed 000 Fig. 7 / Tables III-IV; simulated with the {kinetics} Liang-Rogers "
            "kinetics (the paper's 5.5 deg needs 'paper'; SEED_NOTES A 1.3-1.4)"
        )
        plateau = (simulation.time >= PULSE_END - PLATEAU_WINDOW) & (simulation.time <= PULSE_END)
        lines = []
        for j in (1, 2):
            lines.append(
                Headline(
                    name=f"peak temperature, wire {j}",
                    value=float(np.max(simulation[f"temperature_{j}"])),
                    unit="degC",
                    paper=80.0,
                    source=source,
                )
            )
            rotation = (
                np.degrees(np.mean(simulation[f"angle_{j}"][plateau]))
                if plateau.any()
                else math.nan
            )
            lines.append(
                Headline(
                    name=f"plateau rotation, joint {j}",
                    value=float(rotation),
                    unit="deg",
                    paper=5.5,
                    source=source,
                )
            )
        return tuple(lines)
