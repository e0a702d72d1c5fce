"""``origami_muscle``: seed 002's soft origami robot, Stewart-cable modules and a Bouc muscle.

The robot bends by Phi (input ``bend``, kind angle) in a fixed bending plane. It is a chain of
identical cable-suspended modules in constant curvature, so each module bends by
phi = Phi / n_modules (SEED_NOTES B 2.1). The SMA muscle's displacement is u = r_m Phi
(SEED_NOTES B 2.2) and its force is the Bouc law of models.constitutive.bouc_wen. Outputs: muscle
force and displacement, and the three cable lengths of one module.

The muscle starts straight and virgin (u = 0, z = 0). The Bouc law is solved exactly on the
protocol's break points and the output times, between which a held or linearly interpolated
angle is monotone, so there is no step size.
"""

from __future__ import annotations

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
from models.constitutive.bouc_wen import muscle_force
from models.elements.stewart_cables import cable_lengths, check_cable_model
from models.errors import SetupError
from models.grid import integration_grid
from models.material import ParamRow, parameter_specs
from models.parameter_sets.seed002 import MODULES, PAPER_FORCE, PAPER_STROKE, SEED_002
from models.parameters import ParameterSet, ParamSpec
from models.protocol import Protocol
from models.setup_keys import GeometryUnits

VERSION = "1"

_DECLARED = [
    ParamRow(
        name="A0",
        unit="N/m",
        lower=0.0,
        upper=1e6,
        description="Bouc hardening stiffness A0 = C2 - B2^2/D2 (eq 12)",
    ),
    ParamRow(
        name="A",
        unit="N/m",
        lower=1e-6,
        upper=1e6,
        description="Bouc hysteretic stiffness A = B2^2/D2 (eq 12)",
    ),
    ParamRow(
        name="beta",
        unit="1/m",
        lower=1e-3,
        upper=1e6,
        description="Bouc decay rate along the intrinsic time, beta = D2/b2 (eq 13)",
    ),
    ParamRow(
        name="r_m",
        unit="m",
        lower=1e-5,
        upper=0.1,
        description="muscle lever: displacement per bending angle, u = r_m Phi",
    ),
    ParamRow(
        name="r",
        unit="m",
        lower=1e-5,
        upper=0.1,
        description="radius of the cable-node circle of a module",
    ),
    ParamRow(
        name="h_column",
        unit="m",
        lower=1e-5,
        upper=0.1,
        description="arc length h of a module's central column (h in eqs 1-2)",
    ),
]

PARAMETERS: tuple[ParamSpec, ...] = parameter_specs(_DECLARED, SEED_002)

GEOMETRY_UNITS: GeometryUnits = {"azimuth_rad": "rad"}

OUTPUTS: tuple[OutputSpec, ...] = (
    OutputSpec("force", "N", "muscle force w = A0 u + z (Bouc, eq 12)"),
    OutputSpec("displacement", "m", "muscle displacement u = r_m Phi, positive when it shortens"),
    OutputSpec("cable_length_1", "m", "length of cable 1 of one module (node at psi = 90 deg)"),
    OutputSpec("cable_length_2", "m", "length of cable 2 of one module (node at psi = -30 deg)"),
    OutputSpec("cable_length_3", "m", "length of cable 3 of one module (node at psi = 210 deg)"),
)


@dataclass(frozen=True)
class OrigamiSetup:
    """Number of modules, bending-plane azimuth [rad] and cable model of the robot."""

    n_modules: int
    azimuth: float
    cable_model: str


class OrigamiMuscle:
    """The ``origami_muscle`` device (see the module docstring)."""

    name = "origami_muscle"
    version = VERSION
    seed = "002"
    description = (
        "Soft origami robot: cable-suspended Stewart modules on a bending column, "
        "SMA muscle with Bouc hysteresis (intrinsic time)"
    )
    parameters = PARAMETERS
    default_free = ("A0", "A", "beta")
    inputs = (InputSpec("bend", ("angle",), "bending angle Phi of the whole robot [rad]"),)
    outputs = OUTPUTS
    geometry_units = GEOMETRY_UNITS

    def setup(self, geometry: Mapping[str, Any], ambient_c: float) -> OrigamiSetup:
        """OrigamiSetup from ``geometry: {n_modules: 15, azimuth_rad: 0.0, cable_model: euler}``.

        Every key is optional (defaults: 15 modules, azimuth 0, the Euler convention of eq 1).
        The model is athermal; ``ambient_c`` is only checked to be finite.
        """
        allowed = {"n_modules", "azimuth_rad", "cable_model"}
        unknown = sorted(set(geometry) - allowed)
        if unknown:
            raise SetupError(
                f"geometry.{unknown[0]}: unknown key; expected one of: {', '.join(sorted(allowed))}"
            )
        if not math.isfinite(ambient_c):
            raise SetupError(f"ambient_c: must be finite, found {ambient_c!r}")
        n_modules = geometry.get("n_modules", MODULES)
        if isinstance(n_modules, bool) or not isinstance(n_modules, int) or n_modules < 1:
            raise SetupError(f"geometry.n_modules: expected an integer >= 1, found {n_modules!r}")
        azimuth = geometry.get("azimuth_rad", 0.0)
        if isinstance(azimuth, bool) or not isinstance(azimuth, int | float):
            raise SetupError(f"geometry.azimuth_rad: expected a number, found {azimuth!r}")
        if not math.isfinite(azimuth):
            raise SetupError(f"geometry.azimuth_rad: must be finite, found {azimuth!r}")
        model = geometry.get("cable_model", "euler")
        check_cable_model(model)
        return OrigamiSetup(n_modules, float(azimuth), model)

    def simulate(
        self, params: ParameterSet, inputs: Inputs, time: np.ndarray, *, setup: OrigamiSetup
    ) -> Simulation:
        """Outputs at ``time`` [s] for the bending angle ``inputs["bend"]`` [rad]."""
        check_inputs(self.name, self.inputs, inputs)
        protocol = inputs["bend"]
        # max_step = inf: nodes are only the start, the break points and the output times
        grid, index = integration_grid(np.asarray(time, dtype=float), protocol.time, math.inf)
        bend = protocol.value_at(grid)
        u = params["r_m"] * bend
        # prepend the virgin straight state, so a first non-zero angle is one monotone branch
        force = muscle_force(np.append(0.0, u), params["A0"], params["A"], beta=params["beta"])[1:]
        lengths = cable_lengths(
            bend[index] / setup.n_modules,
            setup.azimuth,
            params["h_column"],
            radius=params["r"],
            model=setup.cable_model,
        )
        outputs = {
            "force": force[index],
            "displacement": u[index],
            "cable_length_1": lengths[:, 0],
            "cable_length_2": lengths[:, 1],
            "cable_length_3": lengths[:, 2],
        }
        return Simulation(
            device=self.name,
            time=grid[index],
            outputs=outputs,
            units={o.name: o.unit for o in OUTPUTS},
            info={"nodes": grid.size, "cable_model": setup.cable_model},
        )

    def seed_experiment(self) -> Experiment:
        """Two bending cycles 0 -> 90 deg -> 0, 1 s per stroke (linear in time)."""
        quarter = math.pi / 2.0
        return Experiment(
            description="two bending cycles 0 -> 90 deg -> 0 (1 s per stroke), 15 modules, "
            "bending plane at azimuth 0",
            inputs={
                "bend": Protocol(
                    kind="angle",
                    time=np.arange(5.0),
                    values=np.array([0.0, quarter, 0.0, quarter, 0.0]),
                    interpolation="linear",
                )
            },
            geometry={"n_modules": MODULES, "azimuth_rad": 0.0, "cable_model": "euler"},
            ambient_c=23.0,
            t_end=4.0,
        )

    def headlines(self, simulation: Simulation) -> tuple[Headline, ...]:
        """Stroke, and the peak forces of the first and the last loading of a cyclic run."""
        force, u = simulation["force"], simulation["displacement"]
        first = int(np.argmax(u))  # the first sample at the largest displacement
        last = u.size - 1 - int(np.argmax(u[::-1]))  # the last one
        note = "seed 002 Results; SEED_NOTES B 2.3 (r_m DERIVED, A CAL: definitional)"
        return (
            Headline(
                name="stroke at peak bending",
                value=float(u.max()),
                unit="m",
                paper=PAPER_STROKE,
                source=note,
            ),
            Headline(
                name="first-loading peak force",
                value=float(force[first]),
                unit="N",
                paper=PAPER_FORCE,
                source=note,
            ),
            Headline(
                name="last-cycle peak force (9.81 N stabilised, SEED_NOTES B 2.3)",
                value=float(force[last]),
                unit="N",
                paper=PAPER_FORCE,
                source=note,
            ),
        )
