"""``isobaric``: the ASTM E3097 thermal-cycling test, strain against temperature at imposed stress.

Inputs: the specimen temperature history (``temperature``, usually a measured channel read with
linear interpolation) and the applied stress (``stress``, constant or stepped). Outputs: strain
and martensite fraction. Strain (1-D, from the stress-free austenite length at T_0)::

    eps = sigma / E(xi) + H(sigma) xi_S + alpha (T - T_0),   E(xi) = Ea + xi (Em - Ea)

with xi_S = xi for the Liang-Rogers and Tanaka kinetics and the detwinned part for Brinson's,
T_0 the first temperature. The transformation strain H is chosen in the setup
(``geometry.transformation_strain``)::

    constant (default):  H = eps_L
    saturating:          H(sigma) = sign(sigma) H_sat (1 - exp(-k_H |sigma|))

the saturating form is Lagoudas' current transformation strain (Lagoudas et al. 2012, with
H_min = 0 and no critical stress): at low stress few martensite variants are oriented, at high
stress H approaches H_sat. It is algebraic in the current stress, so a stress change while
martensite is present reorients it at once (Lagoudas' incremental form would keep the strain
of the martensite as it formed); at constant stress, the isobaric test, the two are the same.

Initial state: the specimen reaches the first sample along a major branch, in the direction of
the test's first temperature move (the first change larger than ``START_MOVE_FRACTION`` of the
record's temperature range; a record that never moves counts as heating). Heating first: it was
heated from fully (detwinned) martensite, so xi_0 = f_H(T_0 - sigma_0/CA): 1 at or below the
stress-shifted As, 0 at or above the shifted Af (ASTM E3097 from cold). Cooling first: it was
cooled from austenite, xi_0 = f_C(T_0 - sigma_0/CM): 0 at or above the shifted Ms, 1 at or below
the shifted Mf (a test that heats above Af first and starts its record hot). Between the shifted
Ms and As, where both phases are stable, the direction alone decides. No start temperature is
rejected, the start depends continuously on the parameters (least squares may move As past
T_0), and the turning-point memory starts on the branch the specimen arrived on.

Strain zero (``geometry.strain_zero``): ``none`` (default) gives the strain above; ``hottest``
subtracts the model's strain at the hottest point of the temperature input, the convention of
exports that zero the strain at the hot end of the loop (ingest.tare.tare_at_extreme), so such
a curve can be predicted without fitting an offset to it.

The kinetics are algebraic in (T, sigma) plus the turning-point memory, so the path is evaluated
exactly at every output time and every break point of the inputs (where a linear input turns or
a stepped one jumps); nothing is time-stepped. The kinetics is picked in the setup by name from
``KINETICS``; the compiled loops take it as an integer code and call the shape functions of
models.constitutive directly (no compiled function is passed as an argument, which kept one
on-disk cache entry per caller type and broke numba's cache).

References
----------
.. [1] D. C. Lagoudas, D. J. Hartl, Y. Chemisky, L. Machado, P. Popov, Int. J. Plasticity 32-33
   (2012) 155-183 (the saturating transformation strain H_cur).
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
from models.constitutive import brinson
from models.constitutive.liang_rogers import check_temperatures
from models.constitutive.liang_rogers import cooling_shape as cosine_cooling
from models.constitutive.liang_rogers import heating_shape as cosine_heating
from models.constitutive.tanaka import cooling_shape as exponential_cooling
from models.constitutive.tanaka import heating_shape as exponential_heating
from models.errors import ParameterError, SetupError
from models.grid import integration_grid
from models.material import ParamRow, parameter_specs, shared, shared_rows
from models.parameter_sets.flexinol import FLEXINOL_WIRE
from models.parameters import ParameterSet, ParamSpec
from models.protocol import Protocol
from models.setup_keys import GeometryUnits, only_keys

VERSION = "2"
START_THRESHOLD = 1e-15  # a branch must move xi by more than this to count as transforming
# the first temperature move larger than 5 % of the record's range sets the start's direction;
# smaller ones are sensor noise (a thermocouple's +-0.3 K on a 100 K cycle)
START_MOVE_FRACTION = 0.05

_DECLARED = [
    *shared_rows("As", "Af", "Ms", "Mf", "CA", "CM", "Ea", "Em"),
    shared(
        "eps_L", "maximum recoverable (transformation) strain (transformation_strain: constant)"
    ),
    ParamRow(
        name="H_sat",
        unit="1",
        lower=0.0,
        upper=0.1,
        description="saturated transformation strain at high stress "
        "(transformation_strain: saturating)",
    ),
    ParamRow(
        name="k_H",
        unit="1/Pa",
        lower=1e-9,
        upper=1e-6,
        description="rate at which the transformation strain saturates "
        "with stress (transformation_strain: saturating)",
    ),
    ParamRow(
        name="alpha",
        unit="1/degC",
        lower=-1e-4,
        upper=1e-4,
        description="thermal expansion coefficient",
    ),
    ParamRow(
        name="sigma_s_cr",
        unit="Pa",
        lower=0.0,
        upper=1e9,
        description="detwinning start stress (Brinson kinetics only)",
    ),
    ParamRow(
        name="sigma_f_cr",
        unit="Pa",
        lower=0.0,
        upper=1e9,
        description="detwinning finish stress (Brinson kinetics only)",
    ),
]
_DEFAULTS = {
    **FLEXINOL_WIRE,
    "H_sat": (FLEXINOL_WIRE["eps_L"][0], "ASSUMED equal to the default eps_L (Flexinol "
              "recoverable strain); fit it from curves at several stresses"),
    "k_H": (2e-8, "ASSUMED: 0.02 /MPa, H at 100 MPa is 86 % of H_sat (no literature value); fit it "
            "from curves at several stresses (Lagoudas et al. 2012 form)"),
    "alpha": (0.0, "ASSUMED 0: no thermal strain unless fitted to the loop's linear parts"),
    "sigma_s_cr": brinson.BRINSON_1993["sigma_s_cr"],
    "sigma_f_cr": brinson.BRINSON_1993["sigma_f_cr"],
}  # fmt: skip

PARAMETERS: tuple[ParamSpec, ...] = parameter_specs(_DECLARED, _DEFAULTS)

OUTPUTS: tuple[OutputSpec, ...] = (
    OutputSpec("strain", "1", "axial strain of the specimen from its austenite length"),
    OutputSpec("martensite_fraction", "1", "martensite volume fraction (all variants)"),
)

# positions in the constants array of the compiled loops (Brinson's first 8 are brinson's)
(AS, AF, MS, MF, CA, CM, SIGMA_S, SIGMA_F) = range(8)
# kinetics codes of the single-fraction loop: the shape functions it calls
COSINE, EXPONENTIAL = 0, 1
TRANSFORMATION_STRAINS = ("constant", "saturating")
STRAIN_ZEROS = ("none", "hottest")


@njit(cache=True)
def _heating_shape(law: int, x: float, As: float, Af: float) -> float:
    """f_H of the law: Liang-Rogers' cosine or Tanaka's exponential."""
    if law == EXPONENTIAL:
        return exponential_heating(x, As, Af)
    return cosine_heating(x, As, Af)


@njit(cache=True)
def _cooling_shape(law: int, x: float, Ms: float, Mf: float) -> float:
    """f_C of the law: Liang-Rogers' cosine or Tanaka's exponential."""
    if law == EXPONENTIAL:
        return exponential_cooling(x, Ms, Mf)
    return cosine_cooling(x, Ms, Mf)


@njit(cache=True)
def _run_single(law, temperature, stress, c, start, xi_out):
    """One martensite fraction with turning-point memory (``law``: COSINE or EXPONENTIAL).

    ``start`` is where the specimen came from: 1.0, fully martensitic (heated to the first
    sample), or 0.0, austenite (cooled to it); the first sample puts it on that branch.
    """
    xi, xi_h, xi_a = start, start, start
    for k in range(temperature.size):
        x_a = temperature[k] - stress[k] / c[CA]
        x_m = temperature[k] - stress[k] / c[CM]
        heated = xi_h * _heating_shape(law, x_a, c[AS], c[AF])
        cooled = xi_a + (1.0 - xi_a) * _cooling_shape(law, x_m, c[MS], c[MF])
        if heated < xi - START_THRESHOLD:
            xi = heated
            f_c = _cooling_shape(law, x_m, c[MS], c[MF])  # re-anchor the cooling branch
            xi_a = xi if f_c >= 1.0 else (xi - f_c) / (1.0 - f_c)
        elif cooled > xi + START_THRESHOLD:
            xi = cooled
            f_h = _heating_shape(law, x_a, c[AS], c[AF])  # re-anchor the heating branch
            xi_h = xi if f_h <= 0.0 else xi / f_h
        xi_out[k] = xi


@njit(cache=True)
def _run_brinson(temperature, stress, c, start, xi_out, xi_s_out):
    """Brinson's split fractions, from fully detwinned martensite (start 1) or austenite (0)."""
    state = np.array([start, 0.0, start, start, 0.0])
    for k in range(temperature.size):
        brinson.update(temperature[k], stress[k], state, c)
        xi_out[k] = state[brinson.XI_S] + state[brinson.XI_T]
        xi_s_out[k] = state[brinson.XI_S]


def _liang_rogers(
    temperature: np.ndarray, stress: np.ndarray, c: np.ndarray, start: float = 1.0
) -> tuple:
    xi = np.empty(temperature.size)
    _run_single(COSINE, temperature, stress, c, start, xi)
    return xi, xi


def _tanaka(
    temperature: np.ndarray, stress: np.ndarray, c: np.ndarray, start: float = 1.0
) -> tuple:
    xi = np.empty(temperature.size)
    _run_single(EXPONENTIAL, temperature, stress, c, start, xi)
    return xi, xi


def _brinson(
    temperature: np.ndarray, stress: np.ndarray, c: np.ndarray, start: float = 1.0
) -> tuple:
    xi, xi_s = np.empty(temperature.size), np.empty(temperature.size)
    _run_brinson(temperature, stress, c, start, xi, xi_s)
    return xi, xi_s


# name -> (temperature, stress, constants, start) -> (xi, xi_S): the explicit choice of kinetics
KINETICS: dict[str, Callable[..., tuple]] = {
    "liang_rogers": _liang_rogers,
    "tanaka": _tanaka,
    "brinson": _brinson,
}


@dataclass(frozen=True)
class IsobaricSetup:
    """The kinetics (a key of ``KINETICS``), the transformation-strain law and the strain zero."""

    kinetics: str
    transformation_strain: str = "constant"
    strain_zero: str = "none"


def transformation_strain(params: Mapping[str, float], stress: np.ndarray, law: str) -> np.ndarray:
    """H [1] at ``stress`` [Pa]: eps_L (``constant``) or sign(s) H_sat (1 - exp(-k_H |s|))."""
    stress = np.asarray(stress, dtype=float)
    if law == "constant":
        return np.full(stress.shape, params["eps_L"])
    return np.sign(stress) * params["H_sat"] * -np.expm1(-params["k_H"] * np.abs(stress))


def heats_first(temperature: np.ndarray) -> bool:
    """Whether the record's first temperature move (over START_MOVE_FRACTION of its range) rises.

    A record that never moves that far counts as heating (ASTM E3097 from cold).
    """
    moved = np.abs(temperature - temperature[0]) > START_MOVE_FRACTION * np.ptp(temperature)
    if not np.any(moved):
        return True
    return bool(temperature[int(np.argmax(moved))] > temperature[0])


def _choice(
    geometry: Mapping[str, Any], key: str, allowed: tuple[str, ...], *, default: str
) -> str:
    value = geometry.get(key, default)
    if value not in allowed:
        raise SetupError(f"geometry.{key}: expected one of {', '.join(allowed)}, found {value!r}")
    return value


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
    geometry_units: GeometryUnits = {}  # no number of the geometry can be a per-session parameter

    def setup(self, geometry: Mapping[str, Any], ambient_c: float) -> IsobaricSetup:
        """IsobaricSetup from ``geometry: {kinetics: liang_rogers | tanaka | brinson,
        transformation_strain: constant | saturating, strain_zero: none | hottest}``."""
        only_keys(geometry, {"kinetics", "transformation_strain", "strain_zero"}, "geometry")
        return IsobaricSetup(
            _choice(geometry, "kinetics", tuple(KINETICS), default="liang_rogers"),
            _choice(geometry, "transformation_strain", TRANSFORMATION_STRAINS, default="constant"),
            _choice(geometry, "strain_zero", STRAIN_ZEROS, default="none"),
        )

    def simulate(
        self, params: ParameterSet, inputs: Inputs, time: np.ndarray, *, setup: IsobaricSetup
    ) -> Simulation:
        """Strain and martensite fraction at ``time`` [s] along the imposed path."""
        check_inputs(self.name, self.inputs, inputs)
        _check_parameters(params)
        t_in, s_in = inputs["temperature"], inputs["stress"]
        time = np.asarray(time, dtype=float)
        breaks = np.concatenate([t_in.time, s_in.time])
        grid, index = integration_grid(time, breaks, math.inf)
        # the record's own path from the grid's start, whatever times are asked for
        path = np.concatenate([t_in.value_at([grid[0]]), t_in.values[t_in.time > grid[0]]])
        start = 1.0 if heats_first(path) else 0.0
        hot = None
        if setup.strain_zero == "hottest":  # the hottest break point joins the grid
            t_hot = max(float(t_in.time[int(np.argmax(t_in.values))]), float(grid[0]))
            wanted = np.union1d(time, [t_hot])
            grid, positions = integration_grid(wanted, breaks, math.inf)
            index = positions[np.searchsorted(wanted, time)]
            hot = positions[np.searchsorted(wanted, t_hot)]
        temperature, stress = t_in.value_at(grid), s_in.value_at(grid)
        c = np.array(
            [params[n] for n in ("As", "Af", "Ms", "Mf", "CA", "CM", "sigma_s_cr", "sigma_f_cr")]
        )
        xi, xi_s = KINETICS[setup.kinetics](temperature, stress, c, start)
        modulus = params["Ea"] + xi * (params["Em"] - params["Ea"])
        h = transformation_strain(params, stress, setup.transformation_strain)
        strain = stress / modulus + h * xi_s
        strain = strain + params["alpha"] * (temperature - temperature[0])
        if hot is not None:
            strain = strain - strain[hot]
        return Simulation(
            device=self.name,
            time=grid[index],
            outputs={"strain": strain[index], "martensite_fraction": xi[index]},
            units={o.name: o.unit for o in OUTPUTS},
            info={
                "kinetics": setup.kinetics,
                "points": grid.size,
                "start": "martensite" if start == 1.0 else "austenite",
            },
        )

    def seed_experiment(self) -> Experiment:
        """One thermal cycle 20 -> 120 -> 20 degC at 1 K/s under 100 MPa (Flexinol defaults)."""
        return Experiment(
            description="isobaric thermal cycle, 20 -> 120 -> 20 degC at 1 K/s, 100 MPa",
            inputs={
                "temperature": Protocol(
                    kind="temperature",
                    time=np.array([0.0, 100.0, 200.0]),
                    values=np.array([20.0, 120.0, 20.0]),
                    interpolation="linear",
                ),
                "stress": Protocol.steps("stress", [[0.0, 100e6]]),
            },
            geometry={"kinetics": "liang_rogers"},
            ambient_c=20.0,
            t_end=200.0,
        )

    def headlines(self, simulation: Simulation) -> tuple[Headline, ...]:
        """Recovered strain and lowest martensite fraction of the cycle (no paper numbers)."""
        note = f"isobaric cycle with {simulation.info.get('kinetics', 'liang_rogers')} kinetics"
        return (
            Headline(
                name="recovered strain",
                value=float(np.ptp(simulation["strain"])),
                unit="1",
                paper=None,
                source=note,
            ),
            Headline(
                name="lowest martensite fraction",
                value=float(np.min(simulation["martensite_fraction"])),
                unit="1",
                paper=None,
                source=note,
            ),
        )


def _check_parameters(params: ParameterSet) -> None:
    """ParameterError unless As < Af, Mf < Ms and sigma_s^cr < sigma_f^cr."""
    check_temperatures(params["As"], params["Af"], params["Ms"], params["Mf"])
    if not params["sigma_s_cr"] < params["sigma_f_cr"]:
        raise ParameterError(
            f"parameters 'sigma_s_cr' ({params['sigma_s_cr']!r}) and 'sigma_f_cr' "
            f"({params['sigma_f_cr']!r}): sigma_s_cr must be below sigma_f_cr"
        )
