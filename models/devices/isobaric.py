"""``isobaric``: the ASTM E3097 thermal-cycling test, strain against temperature at imposed stress.

Inputs: the specimen temperature history (``temperature``, usually a measured channel read with
linear interpolation) and the applied stress (``stress``, constant or stepped). Outputs: strain
and martensite fraction. The specimen starts fully martensitic and detwinned, so the first
temperature must lie below the stress-shifted As. Strain (1-D, from the austenite length)::

    eps = sigma / E(xi) + eps_L xi_S + alpha (T - T_0),   E(xi) = Ea + xi (Em - Ea)

with xi_S = xi for the Liang-Rogers and Tanaka kinetics and the detwinned part for Brinson's,
T_0 the first temperature. The kinetics are algebraic in (T, sigma) plus the turning-point
memory, so the path is evaluated exactly at every output time and every break point of the
inputs (where a linear input turns or a stepped one jumps); nothing is time-stepped.
The kinetics is picked in the setup by name from ``KINETICS``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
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
from models.constitutive import brinson, liang_rogers, tanaka
from models.errors import ParameterError, ProtocolError, SetupError
from models.grid import integration_grid
from models.parameter_sets.flexinol import FLEXINOL_WIRE
from models.parameters import ParameterSet, ParamSpec
from models.protocol import Protocol
from models.setup_keys import only_keys

VERSION = "1"
START_THRESHOLD = 1e-15  # a branch must move xi by more than this to count as transforming

_DECLARED = [
    # name, unit, lower, upper, description, (default, source)
    ("As", "degC", -50.0, 250.0, "austenite start temperature at zero stress", FLEXINOL_WIRE["As"]),
    ("Af", "degC", -50.0, 250.0, "austenite finish temperature at zero stress", FLEXINOL_WIRE["Af"]),
    ("Ms", "degC", -50.0, 250.0, "martensite start temperature at zero stress", FLEXINOL_WIRE["Ms"]),
    ("Mf", "degC", -50.0, 250.0, "martensite finish temperature at zero stress", FLEXINOL_WIRE["Mf"]),
    ("CA", "Pa/degC", 1e5, 1e8, "stress influence on the austenite temperatures", FLEXINOL_WIRE["CA"]),
    ("CM", "Pa/degC", 1e5, 1e8, "stress influence on the martensite temperatures", FLEXINOL_WIRE["CM"]),
    ("Ea", "Pa", 1e9, 2e11, "Young's modulus of austenite", FLEXINOL_WIRE["Ea"]),
    ("Em", "Pa", 1e9, 2e11, "Young's modulus of martensite", FLEXINOL_WIRE["Em"]),
    ("eps_L", "1", 0.0, 0.1, "maximum recoverable (transformation) strain", FLEXINOL_WIRE["eps_L"]),
    ("alpha", "1/degC", -1e-4, 1e-4, "thermal expansion coefficient",
     (0.0, "ASSUMED 0: no thermal strain unless fitted to the loop's linear parts")),
    ("sigma_s_cr", "Pa", 0.0, 1e9, "detwinning start stress (Brinson kinetics only)",
     brinson.BRINSON_1993["sigma_s_cr"]),
    ("sigma_f_cr", "Pa", 0.0, 1e9, "detwinning finish stress (Brinson kinetics only)",
     brinson.BRINSON_1993["sigma_f_cr"]),
]  # fmt: skip

PARAMETERS: tuple[ParamSpec, ...] = tuple(
    ParamSpec(name, unit, default, lo, hi, text, source)
    for name, unit, lo, hi, text, (default, source) in _DECLARED
)

OUTPUTS: tuple[OutputSpec, ...] = (
    OutputSpec("strain", "1", "axial strain of the specimen from its austenite length"),
    OutputSpec("martensite_fraction", "1", "martensite volume fraction (all variants)"),
)

# positions in the constants array of the compiled loops (Brinson's first 8 are brinson's)
(AS, AF, MS, MF, CA, CM, SIGMA_S, SIGMA_F) = range(8)


@njit(cache=True)
def _run_single(heating_shape, cooling_shape, temperature, stress, c, xi_out):
    """One martensite fraction with turning-point memory (liang_rogers / tanaka shapes)."""
    xi, xi_h, xi_a = 1.0, 1.0, 1.0
    for k in range(temperature.size):
        x_a = temperature[k] - stress[k] / c[CA]
        x_m = temperature[k] - stress[k] / c[CM]
        heated = xi_h * heating_shape(x_a, c[AS], c[AF])
        cooled = xi_a + (1.0 - xi_a) * cooling_shape(x_m, c[MS], c[MF])
        if heated < xi - START_THRESHOLD:
            xi = heated
            f_c = cooling_shape(x_m, c[MS], c[MF])  # re-anchor the cooling branch through xi
            xi_a = xi if f_c >= 1.0 else (xi - f_c) / (1.0 - f_c)
        elif cooled > xi + START_THRESHOLD:
            xi = cooled
            f_h = heating_shape(x_a, c[AS], c[AF])  # re-anchor the heating branch through xi
            xi_h = xi if f_h <= 0.0 else xi / f_h
        xi_out[k] = xi


@njit(cache=True)
def _run_brinson(temperature, stress, c, xi_out, xi_s_out):
    """Brinson's split fractions, fully detwinned at the start."""
    state = np.array([1.0, 0.0, 1.0, 1.0, 0.0])
    for k in range(temperature.size):
        brinson.update(temperature[k], stress[k], state, c)
        xi_out[k] = state[brinson.XI_S] + state[brinson.XI_T]
        xi_s_out[k] = state[brinson.XI_S]


def _liang_rogers(temperature: np.ndarray, stress: np.ndarray, c: np.ndarray) -> tuple:
    xi = np.empty(temperature.size)
    _run_single(liang_rogers.heating_shape, liang_rogers.cooling_shape, temperature, stress, c, xi)
    return xi, xi


def _tanaka(temperature: np.ndarray, stress: np.ndarray, c: np.ndarray) -> tuple:
    xi = np.empty(temperature.size)
    _run_single(tanaka.heating_shape, tanaka.cooling_shape, temperature, stress, c, xi)
    return xi, xi


def _brinson(temperature: np.ndarray, stress: np.ndarray, c: np.ndarray) -> tuple:
    xi, xi_s = np.empty(temperature.size), np.empty(temperature.size)
    _run_brinson(temperature, stress, c, xi, xi_s)
    return xi, xi_s


# name -> (temperature, stress, constants) -> (xi, xi_S): the explicit choice of kinetics
KINETICS: dict[str, Callable[[np.ndarray, np.ndarray, np.ndarray], tuple]] = {
    "liang_rogers": _liang_rogers,
    "tanaka": _tanaka,
    "brinson": _brinson,
}


@dataclass(frozen=True)
class IsobaricSetup:
    """The kinetics name (a key of ``KINETICS``)."""

    kinetics: str


def start_temperature_limit(params: Mapping[str, float], stress: float) -> float:
    """As + sigma/CA [degC]: the test must start below it (fully martensitic, detwinned)."""
    return params["As"] + stress / params["CA"]


class Isobaric:
    """The ``isobaric`` device (see the module docstring)."""

    name = "isobaric"
    version = VERSION
    description = (
        "ASTM E3097 isobaric thermal cycling: strain against temperature at imposed stress"
    )
    seed = "none (ASTM E3097 material test)"
    parameters = PARAMETERS
    default_free = ("As", "Af", "Ms", "Mf", "eps_L")
    inputs = (
        InputSpec("temperature", ("temperature",), "specimen temperature history [degC]"),
        InputSpec("stress", ("stress",), "applied axial stress [Pa], constant or stepped"),
    )
    outputs = OUTPUTS

    def setup(self, geometry: Mapping[str, Any], ambient_c: float) -> IsobaricSetup:
        """IsobaricSetup from ``geometry: {kinetics: liang_rogers | tanaka | brinson}``."""
        only_keys(geometry, {"kinetics"}, "geometry")
        kinetics = geometry.get("kinetics", "liang_rogers")
        if kinetics not in KINETICS:
            raise SetupError(
                f"geometry.kinetics: expected one of {', '.join(KINETICS)}, found {kinetics!r}"
            )
        return IsobaricSetup(kinetics)

    def simulate(
        self, params: ParameterSet, inputs: Inputs, time: np.ndarray, setup: IsobaricSetup
    ) -> Simulation:
        """Strain and martensite fraction at ``time`` [s] along the imposed path."""
        check_inputs(self.name, self.inputs, inputs)
        _check_parameters(params)
        t_in, s_in = inputs["temperature"], inputs["stress"]
        breaks = np.concatenate([t_in.time, s_in.time])
        grid, index = integration_grid(np.asarray(time, dtype=float), breaks, math.inf)
        temperature, stress = t_in.value_at(grid), s_in.value_at(grid)
        limit = start_temperature_limit(params, float(stress[0]))
        if not temperature[0] < limit:
            raise ProtocolError(
                f"isobaric: input 'temperature' must start below As + sigma/CA = {limit:.6g} degC "
                f"(fully martensitic start), found {float(temperature[0])!r} degC"
            )
        c = np.array([params[n] for n in ("As", "Af", "Ms", "Mf", "CA", "CM",
                                          "sigma_s_cr", "sigma_f_cr")])  # fmt: skip
        xi, xi_s = KINETICS[setup.kinetics](temperature, stress, c)
        modulus = params["Ea"] + xi * (params["Em"] - params["Ea"])
        strain = stress / modulus + params["eps_L"] * xi_s
        strain = strain + params["alpha"] * (temperature - temperature[0])
        return Simulation(
            self.name,
            grid[index],
            {"strain": strain[index], "martensite_fraction": xi[index]},
            {o.name: o.unit for o in OUTPUTS},
            {"kinetics": setup.kinetics, "points": grid.size},
        )

    def seed_experiment(self) -> Experiment:
        """One thermal cycle 20 -> 120 -> 20 degC at 1 K/s under 100 MPa (Flexinol defaults)."""
        return Experiment(
            description="isobaric thermal cycle, 20 -> 120 -> 20 degC at 1 K/s, 100 MPa",
            inputs={
                "temperature": Protocol(
                    "temperature",
                    "degC",
                    np.array([0.0, 100.0, 200.0]),
                    np.array([20.0, 120.0, 20.0]),
                    "linear",
                ),
                "stress": Protocol.steps("stress", "Pa", [[0.0, 100e6]]),
            },  # fmt: skip
            geometry={"kinetics": "liang_rogers"},
            ambient_c=20.0,
            t_end=200.0,
        )

    def headlines(self, simulation: Simulation) -> tuple[Headline, ...]:
        """Recovered strain and lowest martensite fraction of the cycle (no paper numbers)."""
        note = f"isobaric cycle with {simulation.info.get('kinetics', 'liang_rogers')} kinetics"
        return (
            Headline("recovered strain", float(np.ptp(simulation["strain"])), "1", None, note),
            Headline(
                "lowest martensite fraction",
                float(np.min(simulation["martensite_fraction"])),
                "1",
                None,
                note,
            ),
        )


def _check_parameters(params: ParameterSet) -> None:
    """ParameterError unless As < Af, Mf < Ms and sigma_s^cr < sigma_f^cr."""
    liang_rogers.check_temperatures(params["As"], params["Af"], params["Ms"], params["Mf"])
    if not params["sigma_s_cr"] < params["sigma_f_cr"]:
        raise ParameterError(
            f"parameters 'sigma_s_cr' ({params['sigma_s_cr']!r}) and 'sigma_f_cr' "
            f"({params['sigma_f_cr']!r}): sigma_s_cr must be below sigma_f_cr"
        )
