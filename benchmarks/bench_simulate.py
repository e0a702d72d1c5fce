"""Benchmark: simulated 30 s cycles per second for sma_wire and bipennate_rotary, each against
scipy's LSODA with a Python right-hand side, measured in the same run.

- sma_wire: the library stepper (models.elements.wire, numba) on a 30 s cycle (0.65 A from 1 s
  to 9 s, then cooling, bias spring); and on 30 s of constant-current heating under a dead
  weight, the scenario its smooth rate form (models.elements.wire_rate_form) can integrate
  under LSODA (rtol 1e-6). Both heating runs are scored against LSODA at rtol 1e-11.
- bipennate_rotary: the compiled stepper against its LSODA reference
  (models.devices.bipennate.reference, rtol 1e-6) on the paper's 30 s run (4 A for 10 s, then
  cooling; tests/support/bipennate_run.py times it); the stepper is scored against the
  reference at rtol 1e-9.
Outputs every 10 ms. One core; the figure is the median over repeated batches.

    python benchmarks/bench_simulate.py [--quick]

The last line printed is one JSON object (benchmark contract in DESIGN.md).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections.abc import Callable

import _support  # noqa: F401  (this checkout and tests/ on sys.path: see _support.py)
import numpy as np
from support.bipennate_run import benchmark_run

from models.devices.sma_wire import PARAMETERS, SmaWire
from models.elements.wire import STANDARD_GRAVITY, WireGeometry, WireMaterial
from models.elements.wire_rate_form import solve_heating
from models.parameters import ParameterSet
from models.protocol import Protocol

DIAMETER, LENGTH, LOAD_N, CURRENT = 2.54e-4, 0.10, 3.0, 0.6
TIME = np.arange(0.0, 30.0 + 0.005, 0.01)


def rate(function: Callable[[], object], seconds: float) -> float:
    """Runs per second: median over repeated batches filling about ``seconds``."""
    function()  # warm up (numba compile or cache load)
    start = time.perf_counter()
    function()
    per_batch = max(1, int(0.2 / max(time.perf_counter() - start, 1e-9)))
    rates = []
    deadline = time.perf_counter() + seconds
    while time.perf_counter() < deadline or len(rates) < 3:
        start = time.perf_counter()
        for _ in range(per_batch):
            function()
        rates.append(per_batch / (time.perf_counter() - start))
    return statistics.median(rates)


def relative_error(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> float:
    """Largest |a - b| over all outputs, each relative to the range of b."""
    return max(float(np.max(np.abs(a[k] - b[k])) / np.ptp(b[k])) for k in b if np.ptp(b[k]) > 0)


def sma_wire_figures(seconds: float) -> dict[str, float]:
    device = SmaWire()
    params = ParameterSet.from_specs(device.parameters)
    material = WireMaterial(**{p.name: p.default for p in PARAMETERS})
    geometry = WireGeometry(DIAMETER, LENGTH)
    stress = LOAD_N / geometry.area
    heating_setup = device.setup(
        {"wire": {"diameter_m": DIAMETER, "length_m": LENGTH},
         "load": {"kind": "dead_weight", "mass_kg": LOAD_N / STANDARD_GRAVITY}},
        23.0,
    )  # fmt: skip
    heating = {"drive": Protocol.steps("current", [[0.0, CURRENT]])}
    seed = device.seed_experiment()
    cycle_setup = device.setup(seed.geometry, seed.ambient_c)

    def stepper_heating() -> np.ndarray:
        return device.simulate(params, heating, TIME, setup=heating_setup)["temperature"]

    def lsoda_heating() -> np.ndarray:
        return solve_heating(
            material,
            geometry,
            stress,
            ambient_c=23.0,
            drive_kind="current",
            drive=CURRENT,
            time=TIME,
            method="LSODA",
            rtol=1e-6,
        )[0]

    def stepper_cycle() -> object:
        return device.simulate(params, seed.inputs, TIME, setup=cycle_setup)

    reference = solve_heating(
        material,
        geometry,
        stress,
        ambient_c=23.0,
        drive_kind="current",
        drive=CURRENT,
        time=TIME,
        method="LSODA",
        rtol=1e-11,
    )[0]
    span = float(np.ptp(reference))
    stepper_rate, lsoda_rate = rate(stepper_heating, seconds), rate(lsoda_heating, seconds)
    return {
        "sma_wire_cycles_per_s": round(rate(stepper_cycle, seconds), 1),
        "sma_wire_heating_runs_per_s": round(stepper_rate, 1),
        "sma_wire_lsoda_heating_runs_per_s": round(lsoda_rate, 1),
        "sma_wire_ratio_to_lsoda": round(stepper_rate / lsoda_rate, 2),
        "sma_wire_relative_error": float(np.max(np.abs(stepper_heating() - reference)) / span),
        "sma_wire_lsoda_relative_error": float(np.max(np.abs(lsoda_heating() - reference)) / span),
    }


def bipennate_figures(seconds: float) -> dict[str, float]:
    def fast() -> object:
        return benchmark_run("fast")[0]

    def lsoda() -> object:
        return benchmark_run("reference", rtol=1e-6)[0]

    tight = benchmark_run("reference", rtol=1e-9)[0].outputs
    fast_rate, lsoda_rate = rate(fast, seconds), rate(lsoda, seconds / 2)
    return {
        "bipennate_cycles_per_s": round(fast_rate, 2),
        "bipennate_lsoda_cycles_per_s": round(lsoda_rate, 3),
        "bipennate_ratio_to_lsoda": round(fast_rate / lsoda_rate, 1),
        "bipennate_relative_error": relative_error(benchmark_run("fast")[0].outputs, tight),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="about 20 s in all")
    seconds = 1.5 if parser.parse_args().quick else 8.0
    figures = sma_wire_figures(seconds) | bipennate_figures(seconds)
    units = {k: ("1/s" if k.endswith("per_s") else "1") for k in figures}
    print(
        f"sma_wire: {figures['sma_wire_cycles_per_s']:.0f} cycles/s; heating "
        f"{figures['sma_wire_heating_runs_per_s']:.0f}/s vs LSODA "
        f"{figures['sma_wire_lsoda_heating_runs_per_s']:.0f}/s (x{figures['sma_wire_ratio_to_lsoda']}); "
        f"bipennate_rotary: {figures['bipennate_cycles_per_s']:.1f} cycles/s vs LSODA "
        f"{figures['bipennate_lsoda_cycles_per_s']:.2f}/s (x{figures['bipennate_ratio_to_lsoda']})"
    )
    print(json.dumps({"benchmark": "simulate", "figures": figures, "units": units}))


if __name__ == "__main__":
    main()
