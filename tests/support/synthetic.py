"""Synthetic sma_wire sessions: the device's simulation plus white noise, with known truth.

For tests, benchmarks and planning experiments (does a protocol separate the parameters?).
"""

from __future__ import annotations

import numpy as np

from calib.problem import ExperimentData, Problem, Target
from models.devices.sma_wire import SmaWire
from models.parameters import ParameterSet
from models.protocol import Protocol

DEVICE = SmaWire()
TRUTH = {"As": 70.5, "Af": 81.0, "CA": 9.2e6, "h": 96.0, "Ms": 50.0, "Mf": 41.0, "CM": 8.0e6}
NOISE = {"force": 0.02, "temperature": 0.3, "displacement": 5e-6}  # N, degC, m (1 sigma)
CYCLE = [[0.0, 0.0], [1.0, 0.7], [9.0, 0.0]]  # A: heat through the window, then cool
GENERATOR_STEP = 1e-3  # s, finer than the fitter's default step


def session(
    rng: np.random.Generator,
    name: str,
    load: dict,
    channels: tuple[str, ...],
    steps: list[list[float]] = CYCLE,
    duration: float = 30.0,
    ambient_c: float = 23.0,
    time_offset: float = 0.0,
    offsets: dict[str, float] | None = None,
) -> ExperimentData:
    """A session simulated with TRUTH, sampled at 20 Hz, with white noise and optional offsets.

    ``time_offset`` shifts the logger's clock (measured time = model time + offset); ``offsets``
    add a constant to a channel (a sensor's zero error).
    """
    geometry = {"wire": {"diameter_m": 2.54e-4, "length_m": 0.1}, "load": load}
    setup = DEVICE.setup(geometry, ambient_c)
    inputs = {"drive": Protocol.steps("current", steps)}
    truth = ParameterSet.from_specs(DEVICE.parameters).with_values(TRUTH)
    time = np.arange(0.0, duration, 0.05)
    sim = DEVICE.simulate(truth, inputs, time - time_offset, setup=setup, max_step=GENERATOR_STEP)
    offsets = offsets or {}
    targets = tuple(
        Target(
            channel=c,
            unit=sim.units[c],
            time=time,
            values=sim[c] + offsets.get(c, 0.0) + rng.normal(0.0, NOISE[c], time.size),
            sigma=np.full(time.size, NOISE[c]),
            sigma_method="known",
        )
        for c in channels
    )
    return ExperimentData(
        session=name,
        setup=setup,
        inputs=inputs,
        targets=targets,
        meta={},
        geometry=geometry,
        ambient_c=ambient_c,
    )


def problem(
    experiments: list[ExperimentData], free: tuple[str, ...], nuisances: tuple = ()
) -> Problem:
    """A Problem whose fixed parameters are at TRUTH and whose free ones start at the defaults."""
    params = ParameterSet.from_specs(DEVICE.parameters, free)
    params = params.with_values({k: v for k, v in TRUTH.items() if k not in free})
    return Problem(DEVICE, experiments=tuple(experiments), params=params, nuisances=nuisances)
