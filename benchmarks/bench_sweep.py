"""Benchmark: a 1,000-point sweep of sma_wire (h x bias-spring rate, 25 x 40) on the local pool.

The reference run is the seed experiment (0.65 A from 1 s to 9 s, then cooling to 25 s,
outputs every 10 ms), as ``calib sweep sma_wire --vary h=40:160:25 --vary
geometry.load.stiffness_n_per_m=250:4000:40`` runs it. Timed: calib.sweep.run_points with 2
worker processes (the pool's start-up included), and a plain serial loop over the same points
in the same run; both after one warm-up point (the numba cache load), so the ratio is the
parallel speed-up. Target (issue 18): under 10 s on 2 cores.

    python benchmarks/bench_sweep.py [--workers N]

The last line printed is one JSON object (benchmark contract in DESIGN.md).
"""

from __future__ import annotations

import argparse
import json
import time

import _support  # noqa: F401  (this checkout and tests/ on sys.path: see _support.py)
import numpy as np

from calib.sweep import StudyCase, evaluate, run_points
from calib.sweep_spec import grid_points, resolve_variable
from models.parameters import ParameterSet
from models.registry import get_device

TARGET_S = 10.0  # s for 1,000 points on 2 cores (issue 18)


def sweep_case() -> tuple[StudyCase, list[dict[str, float]]]:
    device = get_device("sma_wire")
    seed = device.seed_experiment()
    names = ("h", "geometry.load.stiffness_n_per_m")
    case = StudyCase(
        model=device.name,
        params=ParameterSet.from_specs(device.parameters, device.default_free),
        geometry=seed.geometry,
        ambient_c=seed.ambient_c,
        inputs=seed.inputs,
        time=np.arange(0.0, seed.t_end + 0.005, 0.01),
        variables=tuple(
            resolve_variable(device, n, seed.geometry, seed.inputs, "--vary") for n in names
        ),
    )
    points = grid_points(case.variables, [np.linspace(40, 160, 25), np.linspace(250, 4000, 40)])
    return case, points


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    workers = parser.parse_args().workers
    case, points = sweep_case()
    evaluate(case, points[0])  # warm-up: numba cache load, inherited by the forked workers
    start = time.perf_counter()
    serial = [evaluate(case, p) for p in points]
    serial_s = time.perf_counter() - start
    start = time.perf_counter()
    results = run_points(case, points, workers=workers)
    pool_s = time.perf_counter() - start
    names = [o.name for o in case.outputs]
    same = all(
        np.allclose(r.values, [s[n] for n in names], equal_nan=True)
        for r, s in zip(results, serial, strict=True)
    )
    failed = sum(r.error is not None for r in results)
    print(
        f"sma_wire sweep, {len(points)} points: pool of {workers} {pool_s:.2f} s "
        f"({len(points) / pool_s:.0f} points/s), serial loop {serial_s:.2f} s; "
        f"speed-up {serial_s / pool_s:.2f}x; target < {TARGET_S:g} s; "
        f"pool = serial: {same}; failed points: {failed}"
    )
    figures = {
        "points": len(points),
        "workers": workers,
        "pool_s": pool_s,
        "points_per_s": len(points) / pool_s,
        "serial_s": serial_s,
        "speedup": serial_s / pool_s,
        "target_s": TARGET_S,
        "pool_equals_serial": same,
    }
    units = {"pool_s": "s", "points_per_s": "1/s", "serial_s": "s", "target_s": "s"}
    print(json.dumps({"benchmark": "sweep", "figures": figures, "units": units}))


if __name__ == "__main__":
    main()
