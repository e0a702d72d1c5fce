"""Starting values from the data: transformation temperatures by the tangent method (ASTM E3097).

For each experiment that records a temperature (a measured channel, or a temperature input as in
the isobaric test) together with a deformation (strain or displacement), the tangent method gives
As, Af, Ms, Mf at the stress the sample carried while it transformed. That stress comes from the
device: its simulated ``stress`` output at the current parameters, or its ``stress`` input, taken
as the median over the samples inside the transformation ramp. The zero-stress values follow from
the Clausius-Clapeyron lines: fitted through the experiments when they span two or more stress
levels (which also gives CA and CM), else shifted with the current CA and CM.

Only free parameters that the user did not set (origin not a file or the command line) take a
start from the data; a value outside its bounds or against the As < Af, Mf < Ms order is left
out with a note. Pure numerics: no files are read here.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from calib.errors import TangentError
from calib.problem import ExperimentData, Problem
from calib.tangent_method import (
    RAMP_WINDOW,
    StressFree,
    Tangents,
    clausius_clapeyron,
    largest_cycle,
    tangent_temperatures,
)
from models.errors import SimulationError
from models.material import ORDERINGS, STRESS_SLOPES
from models.parameters import ParameterSet

TEMPERATURES = tuple(t for _, pair in STRESS_SLOPES for t in pair)  # As, Af, Ms, Mf
COEFFICIENTS = tuple(slope for slope, _ in STRESS_SLOPES)  # CA, CM
DEFORMATION_CHANNELS = ("strain", "displacement")
DISTINCT_STRESS_SPREAD = (
    0.2  # stress levels 20 % apart (of the largest) make a C-C line worth fitting
)
# the orderings among the transformation temperatures (As < Af, Mf < Ms) a data start must keep
TEMPERATURE_ORDERINGS = tuple(pair for pair in ORDERINGS if set(pair) <= set(TEMPERATURES))
USER_ORIGINS = ("file", "command line")  # values the user gave: a data start never replaces them


@dataclass(frozen=True)
class Loop:
    """One experiment's temperature [degC] and deformation loop, with the stress it carried [Pa]."""

    session: str
    tangents: Tangents
    stress: float


@dataclass(frozen=True)
class DataStart:
    """Initial values estimated from the data, and one line per decision (used, skipped, why)."""

    values: dict[str, float]
    notes: tuple[str, ...]
    source: str


def _series(experiment: ExperimentData, channel: str) -> tuple[np.ndarray, np.ndarray] | None:
    for target in experiment.targets:
        if target.channel == channel:
            return target.time, target.values
    return None


def _temperature_and_deformation(
    experiment: ExperimentData,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """(time [s], temperature [degC], deformation, its channel) on the deformation's samples."""
    deformation = next(
        ((c, s) for c in DEFORMATION_CHANNELS if (s := _series(experiment, c)) is not None), None
    )
    if deformation is None:
        raise TangentError("no strain or displacement channel")
    channel, (time, values) = deformation
    measured = _series(experiment, "temperature")
    if measured is not None:
        temperature = np.interp(time, measured[0], measured[1])
    elif "temperature" in experiment.inputs:
        temperature = experiment.inputs["temperature"].value_at(time)
    else:
        raise TangentError("no temperature channel or temperature input")
    keep = np.isfinite(temperature) & np.isfinite(values)
    return time[keep], temperature[keep], values[keep], channel


def _oriented(temperature: np.ndarray, deformation: np.ndarray) -> np.ndarray:
    """The deformation with the sign that is high on the martensite (cold) side."""
    if np.corrcoef(temperature, deformation)[0, 1] > 0:
        return -deformation
    return deformation


def _stress_during_ramp(
    problem: Problem,
    experiment: ExperimentData,
    *,
    params: ParameterSet,
    time: np.ndarray,
    signal: np.ndarray,
) -> float:
    """Median stress [Pa] over the samples where 30-70 % of the deformation has changed."""
    span = np.ptp(signal)
    fraction = (signal - np.min(signal)) / span if span > 0 else np.zeros_like(signal)
    ramp = (fraction > RAMP_WINDOW[0]) & (fraction < RAMP_WINDOW[1])
    if not ramp.any():
        ramp = np.ones(time.size, dtype=bool)
    if "stress" in experiment.inputs:
        return float(np.median(experiment.inputs["stress"].value_at(time[ramp])))
    if "stress" not in {o.name for o in problem.device.outputs}:
        raise TangentError(f"the device '{problem.device.name}' has no stress output or input")
    sim = problem.device.simulate(params, experiment.inputs, time, setup=experiment.setup)
    return float(np.median(sim["stress"][ramp]))


def experiment_loop(problem: Problem, experiment: ExperimentData, params: ParameterSet) -> Loop:
    """The tangent temperatures of one experiment and its stress; TangentError says why not."""
    time, temperature, deformation, _ = _temperature_and_deformation(experiment)
    cycle = largest_cycle(temperature, deformation)
    time, temperature, deformation = time[cycle], temperature[cycle], deformation[cycle]
    signal = _oriented(temperature, deformation)
    tangents = tangent_temperatures(temperature, signal)
    try:
        stress = _stress_during_ramp(problem, experiment, params=params, time=time, signal=signal)
    except SimulationError as exc:
        raise TangentError(f"the stress could not be simulated ({exc})") from exc
    return Loop(experiment.session, tangents, stress)


def _stress_free(loops: Sequence[Loop], params: ParameterSet) -> tuple[StressFree, str]:
    stresses = np.array([loop.stress for loop in loops])
    spread = np.ptp(stresses) / max(np.max(np.abs(stresses)), 1.0)
    if len(loops) >= 2 and spread >= DISTINCT_STRESS_SPREAD:
        try:
            return clausius_clapeyron(stresses, [loop.tangents for loop in loops]), "fitted"
        except TangentError:
            pass
    slopes = {slope: params.get(slope, np.inf) for slope, _ in STRESS_SLOPES}

    def mean(name: str, C: float) -> float:
        return float(np.mean([getattr(loop.tangents, name) - loop.stress / C for loop in loops]))

    temperatures = {t: mean(t, slopes[slope]) for slope, pair in STRESS_SLOPES for t in pair}
    return StressFree(**temperatures, **slopes), "current"


def tangent_start(problem: Problem) -> DataStart:
    """Starting values for the free As, Af, Ms, Mf (and CA, CM from several stress levels)."""
    params = problem.params
    notes: list[str] = []
    loops: list[Loop] = []
    for experiment in problem.experiments:
        try:
            loop = experiment_loop(problem, experiment, params)
        except TangentError as exc:
            notes.append(f"{experiment.session}: no tangent start ({exc})")
            continue
        t = loop.tangents
        notes.append(
            f"{experiment.session}: tangent As {t.As:.1f}, Af {t.Af:.1f}, Ms {t.Ms:.1f}, "
            f"Mf {t.Mf:.1f} degC at {loop.stress / 1e6:.0f} MPa"
        )
        loops.append(loop)
    sessions = ", ".join(loop.session for loop in loops)
    source = f"tangent method ({sessions})"
    if not loops:
        return DataStart({}, tuple(notes), source)
    stress_free, coefficients = _stress_free(loops, params)
    names = TEMPERATURES + (COEFFICIENTS if coefficients == "fitted" else ())
    values: dict[str, float] = {}
    for name in names:
        if name not in params:
            continue
        entry = params.parameter(name)
        value = float(getattr(stress_free, name))
        if not entry.vary or entry.origin in USER_ORIGINS:
            continue
        if not entry.lower <= value <= entry.upper:
            notes.append(
                f"{name}: the data give {value:.4g} {entry.unit}, outside [{entry.lower:.4g}, "
                f"{entry.upper:.4g}]; the start stays {entry.value:.4g}"
            )
            continue
        values[name] = value
    for lo, hi in TEMPERATURE_ORDERINGS:
        a, b = values.get(lo, params.get(lo)), values.get(hi, params.get(hi))
        if a is not None and b is not None and not a < b:
            notes.append(f"{lo}, {hi}: the data give {lo} >= {hi}; both starts are left out")
            values.pop(lo, None)
            values.pop(hi, None)
    return DataStart(values, tuple(notes), source)
