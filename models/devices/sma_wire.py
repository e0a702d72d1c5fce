"""``sma_wire``: a Joule-heated NiTi wire against a dead weight, a bias spring, or blocked.

The building block of the seed 000 snake joints and of most bench wire rigs. Inputs: a current
or voltage protocol. Outputs: temperature, martensite fraction, stress, strain, contraction,
force, and the electrical quantity that is not imposed (voltage for a current drive).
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
from models.elements.wire import (
    STANDARD_GRAVITY,
    WireGeometry,
    WireLoad,
    WireMaterial,
    integrate_wire,
)
from models.errors import SetupError
from models.grid import integration_grid
from models.material import parameter_specs, shared_rows
from models.parameter_sets.flexinol import FLEXINOL_WIRE
from models.parameters import ParameterSet, ParamSpec
from models.protocol import Protocol
from models.setup_keys import GeometryUnits, keys_of, number, only_keys

VERSION = "1"
DEFAULT_MAX_STEP = (
    0.02  # s; halving it changes every output by < 1e-5 of its range (tests/unit/models)
)

GEOMETRY_UNITS: GeometryUnits = {
    "wire.diameter_m": "m",
    "wire.length_m": "m",
    "load.mass_kg": "kg",  # dead_weight
    "load.stiffness_n_per_m": "N/m",  # bias_spring
    "load.preload_n": "N",  # bias_spring, blocked
}

PARAMETERS: tuple[ParamSpec, ...] = parameter_specs(
    shared_rows("As", "Af", "Ms", "Mf", "CA", "CM", "Ea", "Em", "eps_L", "Theta", "h", "c_p",
                "rho", "rho_eA", "rho_eM", "dH"),
    FLEXINOL_WIRE,
)  # fmt: skip

OUTPUTS: tuple[OutputSpec, ...] = (
    OutputSpec("temperature", "degC", "wire temperature"),
    OutputSpec("martensite_fraction", "1", "martensite volume fraction"),
    OutputSpec("stress", "Pa", "axial stress in the wire"),
    OutputSpec("strain", "1", "axial strain from the austenite length"),
    OutputSpec(
        "displacement", "m", "contraction from the installed length, positive when shortening"
    ),
    OutputSpec("force", "N", "axial force in the wire"),
    OutputSpec("current", "A", "current through the wire"),
    OutputSpec("voltage", "V", "voltage across the wire"),
)


@dataclass(frozen=True)
class WireSetup:
    """Validated geometry, load and ambient temperature of one wire rig."""

    geometry: WireGeometry
    load: WireLoad
    ambient_c: float


def parse_load(load: Mapping[str, Any]) -> WireLoad:
    """WireLoad from ``{kind: dead_weight, mass_kg}``, ``{kind: bias_spring, stiffness_n_per_m,
    preload_n}`` or ``{kind: blocked, preload_n?}``."""
    where = "geometry.load"
    if not isinstance(load, Mapping):
        raise SetupError(f"{where}: expected a mapping with a 'kind'")
    kind = load.get("kind")
    if kind == "dead_weight":
        only_keys(load, {"kind", "mass_kg"}, where)
        return WireLoad("dead_weight", number(load, "mass_kg", where) * STANDARD_GRAVITY)
    if kind == "bias_spring":
        only_keys(load, {"kind", "stiffness_n_per_m", "preload_n"}, where)
        return WireLoad(
            "bias_spring",
            number(load, "preload_n", where),
            number(load, "stiffness_n_per_m", where),
        )
    if kind == "blocked":
        only_keys(load, {"kind", "preload_n"}, where)
        preload = number(load, "preload_n", where) if "preload_n" in load else 0.0
        return WireLoad("blocked", preload)
    raise SetupError(f"{where}.kind: expected dead_weight, bias_spring or blocked, found {kind!r}")


class SmaWire:
    """The ``sma_wire`` device (see the module docstring)."""

    name = "sma_wire"
    version = VERSION
    description = (
        "Joule-heated NiTi wire (Liang-Rogers kinetics) against a dead weight, bias spring or block"
    )
    seed = "000"
    parameters = PARAMETERS
    default_free = ("As", "Af", "CA", "h")
    inputs = (InputSpec("drive", ("current", "voltage"), "heating current [A] or voltage [V]"),)
    outputs = OUTPUTS
    geometry_units = GEOMETRY_UNITS

    def setup(self, geometry: Mapping[str, Any], ambient_c: float) -> WireSetup:
        """WireSetup from the manifest's ``geometry: {wire: {diameter_m, length_m}, load: {...}}``."""
        only_keys(geometry, {"wire", "load"}, "geometry")
        wire = geometry.get("wire")
        if not isinstance(wire, Mapping):
            raise SetupError("geometry.wire: expected {diameter_m, length_m}")
        only_keys(wire, set(keys_of(GEOMETRY_UNITS, "wire")), "geometry.wire")
        if "load" not in geometry:
            raise SetupError("geometry.load: required (dead_weight, bias_spring or blocked)")
        if not math.isfinite(ambient_c):
            raise SetupError(f"ambient_c: must be finite, found {ambient_c!r}")
        return WireSetup(
            WireGeometry(
                number(wire, "diameter_m", "geometry.wire"),
                number(wire, "length_m", "geometry.wire"),
            ),
            parse_load(geometry["load"]),
            float(ambient_c),
        )

    def simulate(
        self,
        params: ParameterSet,
        inputs: Inputs,
        time: np.ndarray,
        *,
        setup: WireSetup,
        max_step: float = DEFAULT_MAX_STEP,
    ) -> Simulation:
        """Outputs at ``time`` [s] for ``inputs["drive"]``; the wire starts at rest at min(0, t0)."""
        check_inputs(self.name, self.inputs, inputs)
        protocol = inputs["drive"]
        material = WireMaterial(**{spec.name: params[spec.name] for spec in PARAMETERS})
        grid, index = integration_grid(np.asarray(time, dtype=float), protocol.time, max_step)
        midpoints = 0.5 * (grid[:-1] + grid[1:])
        drive = protocol.value_at(midpoints)
        history = integrate_wire(
            material,
            setup.geometry,
            setup.load,
            ambient_c=setup.ambient_c,
            drive_kind=protocol.kind,
            time=grid,
            drive=drive,
        )
        # every node an output time (index is then 0..n-1): views instead of copies
        at = slice(None) if index.size == grid.size else index
        imposed = np.append(drive, drive[-1])[at]
        resistance = history.resistance[at]
        if protocol.kind == "current":
            current, voltage = imposed, imposed * resistance
        else:
            current, voltage = imposed / resistance, imposed
        outputs = {
            "temperature": history.temperature[at],
            "martensite_fraction": history.martensite_fraction[at],
            "stress": history.stress[at],
            "strain": history.strain[at],
            "displacement": history.displacement[at],
            "force": history.force[at],
            "current": current,
            "voltage": voltage,
        }
        return Simulation(
            device=self.name,
            time=grid[at],
            outputs=outputs,
            units={o.name: o.unit for o in OUTPUTS},
            info={"steps": grid.size - 1, "max_step_s": max_step},
        )

    def seed_experiment(self) -> Experiment:
        """0.254 mm Flexinol wire, 100 mm, bias spring 1000 N/m, 3 N preload: 0.65 A for 8 s."""
        return Experiment(
            description="Flexinol 0.010 in wire, 100 mm, bias spring 1000 N/m at 3 N preload; "
            "0.65 A from 1 s to 9 s, then cooling",
            inputs={"drive": Protocol.steps("current", [[0.0, 0.0], [1.0, 0.65], [9.0, 0.0]])},
            geometry={
                "wire": {"diameter_m": 2.54e-4, "length_m": 0.10},
                "load": {"kind": "bias_spring", "stiffness_n_per_m": 1000.0, "preload_n": 3.0},
            },
            ambient_c=23.0,
            t_end=25.0,
        )

    def headlines(self, simulation: Simulation) -> tuple[Headline, ...]:
        """Peak temperature, stroke and peak force of a run (no paper numbers: a bench rig)."""
        note = "sma_wire reference rig (Flexinol data sheet defaults)"
        rows = (  # name, output, extreme, unit
            ("peak temperature", "temperature", np.max, "degC"),
            ("stroke", "displacement", np.max, "m"),
            ("peak force", "force", np.max, "N"),
            ("lowest martensite fraction", "martensite_fraction", np.min, "1"),
        )
        return tuple(
            Headline(
                name=name,
                value=float(extreme(simulation[output])),
                unit=unit,
                paper=None,
                source=note,
            )
            for name, output, extreme, unit in rows
        )
