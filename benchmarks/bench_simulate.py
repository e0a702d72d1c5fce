"""Benchmark: sma_wire simulations per second, against scipy LSODA with a Python right-hand side.

Scenario shared by both (the only one the smooth rate form can integrate): a 0.254 mm wire
under a 3 N dead weight heated at 0.6 A from t = 0 through the whole transformation, 15 s,
outputs at 100 Hz. The library stepper (models.elements.wire) runs at its default step; the
baseline is models.elements.wire_rate_form under solve_ivp(method="LSODA", rtol=1e-6). Both are
scored against LSODA at rtol 1e-11. Also timed: the seed experiment (bias spring, heating and
cooling with turning-point memory), which the baseline cannot run.

    python benchmarks/bench_simulate.py [--quick]

The last line printed is one JSON object (benchmark contract in DESIGN.md).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable

import numpy as np

from models.devices.sma_wire import PARAMETERS, SmaWire
from models.elements.wire import STANDARD_GRAVITY, WireGeometry, WireMaterial
from models.elements.wire_rate_form import solve_heating
from models.parameters import ParameterSet
from models.protocol import Protocol

DIAMETER, LENGTH, LOAD_N, CURRENT = 2.54e-4, 0.10, 3.0, 0.6
TIME = np.linspace(0.0, 15.0, 1501)


def rate(function: Callable[[], object], seconds: float) -> float:
    """Runs per second: median over repeated batches filling about ``seconds``."""
    function()  # warm up
    start = time.perf_counter()
    function()
    once = time.perf_counter() - start
    per_batch = max(1, int(0.2 / max(once, 1e-9)))
    rates = []
    deadline = time.perf_counter() + seconds
    while time.perf_counter() < deadline or len(rates) < 3:
        start = time.perf_counter()
        for _ in range(per_batch):
            function()
        rates.append(per_batch / (time.perf_counter() - start))
    return statistics.median(rates)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="about 10 s in all")
    seconds = 1.5 if parser.parse_args().quick else 8.0

    device = SmaWire()
    params = ParameterSet.from_specs(device.parameters)
    material = WireMaterial(**{p.name: p.default for p in PARAMETERS})
    geometry = WireGeometry(DIAMETER, LENGTH)
    stress = LOAD_N / geometry.area
    setup = device.setup(
        {"wire": {"diameter_m": DIAMETER, "length_m": LENGTH},
         "load": {"kind": "dead_weight", "mass_kg": LOAD_N / STANDARD_GRAVITY}},
        23.0,
    )  # fmt: skip
    protocol = Protocol.steps("current", "A", [[0.0, CURRENT]])

    def stepper() -> np.ndarray:
        return device.simulate(params, {"drive": protocol}, TIME, setup)["temperature"]

    def lsoda() -> np.ndarray:
        return solve_heating(
            material, geometry, stress, 23.0, "current", CURRENT, TIME, "LSODA", 1e-6
        )[0]

    reference = solve_heating(
        material, geometry, stress, 23.0, "current", CURRENT, TIME, "LSODA", 1e-11
    )[0]
    error_stepper = float(np.max(np.abs(stepper() - reference)))
    error_lsoda = float(np.max(np.abs(lsoda() - reference)))

    seed = device.seed_experiment()
    seed_setup = device.setup(seed.geometry, seed.ambient_c)
    seed_time = np.arange(0.0, seed.t_end, 0.01)

    def seed_run() -> object:
        return device.simulate(params, seed.inputs, seed_time, seed_setup)

    stepper_rate = rate(stepper, seconds)
    lsoda_rate = rate(lsoda, seconds)
    seed_rate = rate(seed_run, seconds)
    figures = {
        "sma_wire_heating_sims_per_s": round(stepper_rate, 2),
        "lsoda_python_rhs_sims_per_s": round(lsoda_rate, 2),
        "ratio_sma_wire_to_lsoda": round(stepper_rate / lsoda_rate, 3),
        "sma_wire_max_error_K": error_stepper,
        "lsoda_rtol_1e-6_max_error_K": error_lsoda,
        "sma_wire_seed_experiment_sims_per_s": round(seed_rate, 2),
    }
    units = {
        "sma_wire_heating_sims_per_s": "1/s",
        "lsoda_python_rhs_sims_per_s": "1/s",
        "ratio_sma_wire_to_lsoda": "1",
        "sma_wire_max_error_K": "K",
        "lsoda_rtol_1e-6_max_error_K": "K",
        "sma_wire_seed_experiment_sims_per_s": "1/s",
    }
    print(
        f"heating scenario, 15 s at 100 Hz: sma_wire {stepper_rate:.1f}/s (max error {error_stepper:.2g} K), "
        f"LSODA {lsoda_rate:.1f}/s (max error {error_lsoda:.2g} K), ratio {stepper_rate / lsoda_rate:.2f}"
    )
    print(f"seed experiment ({seed.t_end:.0f} s, bias spring, heat and cool): {seed_rate:.1f}/s")
    print(json.dumps({"benchmark": "simulate", "figures": figures, "units": units}))


if __name__ == "__main__":
    main()
