"""Benchmark: how well ``calib plan``'s Fisher prediction matches an actual refit, over seeds.

Per seed: a synthetic blocked sma_wire session (force and temperature, preload 2 N, known
truth) is fitted (As, Af, CA, h free, a force offset per session); the plan predicts the
standard errors after a second session at preload 4 N; that session is generated with noise
and both are refitted. Printed per seed: refit / predicted standard error, as reported (each
scaled by its fit's reduced chi-square) and with the reduced chi-square taken out; the spread
of these ratios is what tests/integration/test_plan.py's tolerances rest on. Also the plan's
wall time.

    python benchmarks/bench_plan.py [--seeds 6]

The last line printed is one JSON object (benchmark contract in DESIGN.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import tempfile
import time
from pathlib import Path

import _support  # noqa: F401  (this checkout and tests/ on sys.path: see _support.py)
import numpy as np
from support import synthetic

from calib.fit import fit
from calib.plan import plan
from calib.plan_candidates import read_candidates
from calib.plan_model import calibrated_from
from calib.problem import ChannelOffset, Nuisance

FREE = ("As", "Af", "CA", "h")
CHANNELS = ("force", "temperature")
FORCE_OFFSET = (Nuisance(ChannelOffset("force"), -1.0, 1.0),)
CANDIDATE = "candidates:\n  - {name: preload-4N, like: s1, geometry: {load: {preload_n: 4.0}}}\n"


def _session(rng: np.random.Generator, name: str, preload: float):
    e = synthetic.session(rng, name, {"kind": "blocked", "preload_n": preload}, CHANNELS)
    return dataclasses.replace(e, meta={"geometry": e.geometry, "ambient_c": e.ambient_c})


def one_seed(seed: int, candidates: Path) -> dict[str, float]:
    rng = np.random.default_rng(seed)
    first = _session(rng, "s1", 2.0)
    result = fit(synthetic.problem([first], FREE, FORCE_OFFSET)).result
    calibrated = calibrated_from(result, synthetic.DEVICE, {"s1": first.inputs})
    start = time.perf_counter()
    after = plan(calibrated, read_candidates(candidates)).candidates[0].after
    wall = time.perf_counter() - start
    second = _session(rng, "preload-4N", 4.0)
    refit = fit(synthetic.problem([first, second], FREE, FORCE_OFFSET)).result
    reported = [refit.parameters[n].stderr / after[n] for n in FREE]
    scale = math.sqrt(result.redchi / refit.redchi)
    return {
        "max_reported_deviation": max(abs(r - 1) for r in reported),
        "max_unscaled_deviation": max(abs(r * scale - 1) for r in reported),
        "plan_wall_s": wall,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=6)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        candidates = Path(folder) / "candidates.yaml"
        candidates.write_text(CANDIDATE, encoding="utf-8")
        rows = {seed: one_seed(seed, candidates) for seed in range(1, args.seeds + 1)}
    for seed, row in rows.items():
        print(
            f"seed {seed}: |refit/predicted - 1| reported {row['max_reported_deviation']:.4f}, "
            f"without reduced chi-square {row['max_unscaled_deviation']:.4f}; "
            f"plan {row['plan_wall_s']:.2f} s"
        )
    summary = {
        "benchmark": "plan",
        "seeds": args.seeds,
        "max_reported_deviation": max(r["max_reported_deviation"] for r in rows.values()),
        "max_unscaled_deviation": max(r["max_unscaled_deviation"] for r in rows.values()),
        "plan_wall_s_max": max(r["plan_wall_s"] for r in rows.values()),
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
