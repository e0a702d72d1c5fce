"""Isobaric strain-temperature curves (ASTM E3097) as a joint calibration problem.

Each curve (temperature [degC] and strain [1] in recorded order, at one stress [Pa]) becomes an
experiment of the ``isobaric`` device; the starting values come from the data (tangent method
and Clausius-Clapeyron), and each curve gets its own strain offset, since exports zero the
strain at one end of the loop.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from calib.problem import ExperimentData, Nuisance, Problem, Target
from calib.tangent_method import clausius_clapeyron, tangent_temperatures
from ingest.noise import estimate_noise_sigma
from models.devices.isobaric import Isobaric
from models.parameters import ParameterSet
from models.protocol import Protocol

FREE = ("As", "Af", "Ms", "Mf", "CA", "CM", "eps_L")
STRAIN_OFFSET = Nuisance("offset.strain", "1", -0.05, 0.05)


@dataclass(frozen=True)
class Curve:
    """One isobaric loop: its name, temperature [degC], strain [1] and stress [Pa]."""

    name: str
    temperature: np.ndarray
    strain: np.ndarray
    stress: float


def curve_experiment(curve: Curve, device: Isobaric) -> ExperimentData:
    """The curve as an experiment; samples are numbered (the files carry no time column)."""
    index = np.arange(curve.temperature.size, dtype=float)
    inputs = {
        "temperature": Protocol("temperature", "degC", index, curve.temperature, "linear"),
        "stress": Protocol.steps("stress", "Pa", [[0.0, curve.stress]]),
    }
    sigma = np.full(index.size, estimate_noise_sigma(curve.strain))
    target = Target("strain", "1", index, curve.strain, sigma, "estimated from the data")
    meta = {"stress_pa": curve.stress, "samples": int(index.size)}
    return ExperimentData(curve.name, device.setup({}, 23.0), inputs, (target,), meta, {}, 23.0)


def joint_problem(curves: Sequence[Curve], free: tuple[str, ...] = FREE) -> Problem:
    """All curves in one problem, starting from the tangent temperatures of the data."""
    device = Isobaric()
    start = clausius_clapeyron(
        np.array([c.stress for c in curves]),
        [tangent_temperatures(c.temperature, c.strain) for c in curves],
    )
    values = {k: getattr(start, k) for k in ("As", "Af", "Ms", "Mf", "CA", "CM")}
    params = ParameterSet.from_specs(device.parameters, free).with_values(values)
    experiments = tuple(curve_experiment(c, device) for c in curves)
    return Problem(device, experiments, params, (STRAIN_OFFSET,))
