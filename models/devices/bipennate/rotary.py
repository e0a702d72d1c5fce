"""``bipennate_rotary``: 16 Joule-heated SMA springs pulling a cam follower (seed 001).

Two tests of the paper (SEED_NOTES B 1.1), picked by the manifest's ``geometry.test``:

- ``blocked``: the follower is held at its installed position; outputs: the follower force
  N_s F cos alpha_p, the spring temperature and martensite fraction;
- ``free``: the follower turns the cam against a constant force F_pre (friction); outputs:
  the cam angle theta + beta (eq 20), the follower displacement, temperature and fraction;
- ``paper``: both, plus the paper's torque construction Gamma = F_blocked(t) l(theta_free(t));
  temperature and martensite fraction are then the blocked test's (the free test's, and theta
  and beta, are in ``Simulation.info``).

The input ``current`` is the current through each spring [A]. With the current on the kinetics
follow the heating branch, with it off the cooling branch (the Elahinia-Ahmadian ratchet).
Integration: ``models.devices.bipennate.stepper``; a second implementation under LSODA is
``models.devices.bipennate.reference``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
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
from models.devices.bipennate import stepper as stepper
from models.devices.bipennate.setup import (
    GEOMETRY_UNITS,
    BipennateSetup,
    SpringModel,
    follower_force,
    parse_setup,
    spring_model,
)
from models.elements.cam_follower import lever_arm
from models.errors import SimulationError
from models.grid import integration_grid
from models.material import ParamRow, parameter_specs, shared, shared_rows
from models.parameter_sets.seed001 import SEED001, SEED001_GEOMETRY
from models.parameters import ParameterSet, ParamSpec
from models.protocol import Protocol

VERSION = "1"
DEFAULT_MAX_STEP = 0.01  # s; halving it moves F(10 s) by ~1e-8 relative (check 001-12: < 5e-4)
HEADLINE_TIME = 10.0  # s, the end of the paper's 4 A pulse
SEED = "seed 001 (SEED_NOTES B 1.4)"

_DECLARED = [
    *shared_rows("As", "Af", "Ms", "Mf"),
    shared("CA", "tensile stress influence on A_s, A_f (shear: CA/sqrt 3)"),
    shared("CM", "tensile stress influence on M_s, M_f (shear: CM/sqrt 3)"),
    *shared_rows("Ga", "Gm"),
    ParamRow(
        name="gamma_L",
        unit="1",
        lower=1e-4,
        upper=0.2,
        description="maximum recoverable shear strain (sqrt 3 eps_L)",
    ),
    shared("Theta", "tensile thermoelastic coefficient (eq 10: Theta/sqrt 3)"),
    shared("h", "effective heat transfer coefficient"),
    *shared_rows("c_p", "rho", "rho_eA", "rho_eM", "dH"),
    ParamRow(name="nu", unit="1", lower=0.0, upper=0.5, description="Poisson's ratio"),
    ParamRow(
        name="wire_diameter", unit="m", lower=5e-5, upper=5e-3, description="spring wire diameter d"
    ),
    ParamRow(
        name="coil_diameter",
        unit="m",
        lower=2e-4,
        upper=5e-2,
        description="mean coil diameter D_0 of the memorised coil",
    ),
    ParamRow(
        name="pitch_angle",
        unit="rad",
        lower=0.0,
        upper=0.5,
        description="pitch angle alpha_0 of the memorised coil",
    ),
    ParamRow(
        name="n_coils", unit="1", lower=1.0, upper=100.0, description="number of active coils n"
    ),
]

PARAMETERS: tuple[ParamSpec, ...] = parameter_specs(_DECLARED, SEED001)

OUTPUTS: tuple[OutputSpec, ...] = (
    OutputSpec("force", "N", "blocked test: follower force N_s F cos alpha_p"),
    OutputSpec("angle", "rad", "free test: cam angle theta + beta of the follower (eq 20)"),
    OutputSpec(
        "torque", "N*m", "paper test: F_blocked(t) l(theta_free(t)), seed 001's construction"
    ),
    OutputSpec("temperature", "degC", "spring temperature (the blocked test's in paper mode)"),
    OutputSpec(
        "martensite_fraction", "1", "martensite fraction (the blocked test's in paper mode)"
    ),
    OutputSpec(
        "displacement", "m", "free test: follower displacement x_f, positive as springs contract"
    ),
)
UNITS = {o.name: o.unit for o in OUTPUTS}


def assemble(
    name: str,
    setup: BipennateSetup,
    model: SpringModel,
    *,
    time: np.ndarray,
    blocked: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
    free: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
    info: Mapping[str, Any],
) -> Simulation:
    """Simulation from the sampled states: ``blocked`` = (T, xi, tau), ``free`` = (T, xi, sin alpha).

    Shared by the stepper and the LSODA reference, so both report the same channels.
    """
    outputs: dict[str, np.ndarray] = {}
    extra = dict(info, test=setup.test)
    if blocked is not None:
        T, xi, tau = blocked
        outputs.update(
            force=follower_force(tau, model, setup), temperature=T, martensite_fraction=xi
        )
    if free is not None:
        T, xi, s = free
        cam = setup.cam
        x_f, theta, angle = stepper.free_kinematics(
            np.ascontiguousarray(s), model.constants, cam.a, cam.b, cam.r
        )
        if np.max(x_f) > cam.a - cam.b:
            raise SimulationError(
                f"geometry.cam: follower stroke {np.max(x_f) * 1e3:.2f} mm exceeds a - b = "
                f"{(cam.a - cam.b) * 1e3:.2f} mm (the cam would pass 90 deg)"
            )
        outputs.update(angle=angle, displacement=x_f)
        extra.update(theta_rad=theta, beta_rad=angle - theta)
        if blocked is None:
            outputs.update(temperature=T, martensite_fraction=xi)
        else:
            extra.update(free_temperature_c=T, free_martensite_fraction=xi)
            lever = np.array([lever_arm(t, cam.a, cam.b) for t in theta])
            outputs["torque"] = outputs["force"] * lever  # eq 19 with F = F_blocked
    return Simulation(
        device=name, time=time, outputs=outputs, units={k: UNITS[k] for k in outputs}, info=extra
    )


class BipennateRotary:
    """The ``bipennate_rotary`` device (see the module docstring)."""

    name = "bipennate_rotary"
    version = VERSION
    seed = "001"
    description = (
        "bipennate rotary actuator: 16 SMA springs (large deformation, Elahinia-Ahmadian "
        "kinetics) on a cam follower; blocked-force, free-rotation and paper-torque tests"
    )
    parameters = PARAMETERS
    default_free = ("As", "Af", "CA", "h", "Ga", "Gm")  # DESIGN.md; see SEED_NOTES B 1.6
    inputs = (InputSpec("current", ("current",), "current through each spring [A]"),)
    outputs = OUTPUTS
    geometry_units = GEOMETRY_UNITS

    def setup(self, geometry: Mapping[str, Any], ambient_c: float) -> BipennateSetup:
        """BipennateSetup from the manifest's geometry (models.devices.bipennate.setup)."""
        return parse_setup(geometry, ambient_c)

    def simulate(
        self,
        params: ParameterSet,
        inputs: Inputs,
        time: np.ndarray,
        *,
        setup: BipennateSetup,
        max_step: float = DEFAULT_MAX_STEP,
    ) -> Simulation:
        """Outputs at ``time`` [s]; the springs start installed, at ambient, martensite."""
        check_inputs(self.name, self.inputs, inputs)
        protocol = inputs["current"]
        model = spring_model(params, setup)
        grid, index = integration_grid(np.asarray(time, dtype=float), protocol.time, max_step)
        current = protocol.value_at(0.5 * (grid[:-1] + grid[1:]))
        states = {}
        tests = {"blocked": (stepper.BLOCKED,), "free": (stepper.FREE,)}
        for code in tests.get(setup.test, (stepper.BLOCKED, stepper.FREE)):
            T, xi, tau, s = stepper.run(
                code,
                grid,
                current,
                constants=model.constants,
                thermal=model.thermal,
                tau_th=model.tau_th,
                latent=model.latent,
            )
            if not np.all(np.isfinite(T)):
                raise SimulationError(
                    "bipennate_rotary: temperature became non-finite; check h and c_p"
                )
            states[code] = (T[index], xi[index], (tau if code == stepper.BLOCKED else s)[index])
        return assemble(
            self.name,
            setup,
            model,
            time=grid[index],
            blocked=states.get(stepper.BLOCKED),
            free=states.get(stepper.FREE),
            info={"steps": grid.size - 1, "max_step_s": max_step},
        )

    def seed_experiment(self) -> Experiment:
        """4 A per spring for 10 s, blocked and free tests and the paper's torque."""
        return Experiment(
            description="seed 001 rig, 16 springs (4 x 4), 4 A per spring for 10 s: "
            "blocked force, free rotation against 5 N, torque F_blocked l(theta_free)",
            inputs={"current": Protocol.steps("current", [[0.0, 4.0], [HEADLINE_TIME, 0.0]])},
            geometry=dict(SEED001_GEOMETRY),
            ambient_c=25.0,  # T_inf, SEED_NOTES B 1.2 (ASSUMED)
            t_end=HEADLINE_TIME,
        )

    def headlines(self, simulation: Simulation) -> tuple[Headline, ...]:
        """The paper's numbers at 10 s (SEED_NOTES B 1.4), for the outputs the run has."""
        t, out, info = simulation.time, simulation.outputs, simulation.info

        def at(values: np.ndarray) -> float:
            return float(np.interp(HEADLINE_TIME, t, values))

        rows = []
        if "force" in out:
            rows.append(
                Headline(
                    name="blocked force at 10 s",
                    value=at(out["force"]),
                    unit="N",
                    paper=136.0,
                    source=SEED,
                )
            )
        if "angle" in out:
            rows += [
                Headline(
                    name="theta + beta at 10 s (paper: 62 analytical, 64 measured)",
                    value=math.degrees(at(out["angle"])),
                    unit="deg",
                    paper=62.0,
                    source=SEED,
                ),
                Headline(
                    name="theta at 10 s",
                    value=math.degrees(at(info["theta_rad"])),
                    unit="deg",
                    paper=61.0,
                    source=SEED,
                ),
                Headline(
                    name="beta max",
                    value=math.degrees(float(np.max(info["beta_rad"]))),
                    unit="deg",
                    paper=4.0,
                    source=SEED,
                ),
            ]
        if "torque" in out:
            rows.append(
                Headline(
                    name="torque at 10 s",
                    value=at(out["torque"]),
                    unit="N*m",
                    paper=2.1,
                    source=SEED,
                )
            )
        if "force" in out:
            rows.append(
                Headline(
                    name="blocked spring temperature at 10 s",
                    value=at(out["temperature"]),
                    unit="degC",
                    paper=None,
                    source="not reported by seed 001; SEED_NOTES B 1.3 reconstruction: 167.1",
                )
            )
        return tuple(rows)
