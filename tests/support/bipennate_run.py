"""The timed bipennate_rotary run of ``benchmarks/bench_simulate.py``: the paper's 30 s run on
the compiled stepper or on its LSODA reference (``models.devices.bipennate.reference``)."""

from __future__ import annotations

import time as clock

import numpy as np

from models.base import Simulation
from models.devices.bipennate.reference import simulate_reference
from models.devices.bipennate.rotary import BipennateRotary
from models.parameters import ParameterSet
from models.protocol import Protocol

BENCHMARK_PROTOCOL = [[0.0, 4.0], [10.0, 0.0]]  # A per spring: the paper's pulse, then cooling
BENCHMARK_T_END = 30.0  # s


def benchmark_run(path: str, rtol: float = 1e-6, dt: float = 0.01) -> tuple[Simulation, float]:
    """One 30 s paper-mode simulation (4 A for 10 s, 20 s cooling, outputs every ``dt``).

    ``path`` is ``"fast"`` (the compiled stepper at its default step) or ``"reference"``
    (LSODA at ``rtol``). Returns the simulation and its wall time [s]; call it once first so
    that numba's compilation (or cache load) is not timed.
    """
    device = BipennateRotary()
    experiment = device.seed_experiment()
    setup = device.setup(experiment.geometry, experiment.ambient_c)
    params = ParameterSet.from_specs(device.parameters)
    inputs = {"current": Protocol.steps("current", BENCHMARK_PROTOCOL)}
    time = np.arange(0.0, BENCHMARK_T_END + 0.5 * dt, dt)
    if path not in ("fast", "reference"):
        raise ValueError(f"benchmark path: expected 'fast' or 'reference', found {path!r}")
    start = clock.perf_counter()
    if path == "fast":
        simulation = device.simulate(params, inputs, time, setup=setup)
    else:
        simulation = simulate_reference(params, inputs, time, setup=setup, rtol=rtol)
    return simulation, clock.perf_counter() - start
