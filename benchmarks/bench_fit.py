"""Benchmark: sma_wire fits — one session with 5 free parameters, a joint fit of three sessions,
and an emcee run — wall time and model evaluations, with the recovery error of each.

Sessions are synthetic (the device simulated at a 1 ms step plus white noise, from
calib.synthetic), so the truth is known. Baseline measured in the same run: the same
one-session fit with lmfit's default x_scale (no Jacobian scaling) — the ratio shows what the
scaling buys.

    python benchmarks/bench_fit.py [--quick] [--workers N]

The last line printed is one JSON object (benchmark contract in DESIGN.md).
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import lmfit
import numpy as np

from calib.fit import FitOptions, fit
from calib.isobaric_curves import Curve, joint_problem
from calib.parameter_map import ParameterMap
from calib.problem import Problem
from calib.result import FitResult
from calib.synthetic import TRUTH, problem, session

BIAS = {"kind": "bias_spring", "stiffness_n_per_m": 1000.0, "preload_n": 3.0}
CHANNELS = ("displacement", "temperature")
T = TypeVar("T")
FIVE = ("As", "Af", "CA", "h", "Ms")


def max_z(result: FitResult, names: tuple[str, ...]) -> float:
    """Largest |fit - truth| / stderr over ``names``."""
    return max(
        abs(result.parameters[n].value - TRUTH[n]) / result.parameters[n].stderr for n in names
    )


def timed(function: Callable[[], T]) -> tuple[T, float]:
    start = time.perf_counter()
    value = function()
    return value, time.perf_counter() - start


def unscaled_fit(p: Problem) -> tuple[int, float, float]:
    """The same least-squares fit with lmfit's default x_scale=1.0: (nfev, wall, max |z|)."""
    pmap = ParameterMap(
        p.params, p.nuisances, [e.session for e in p.experiments], p.initial_nuisances()
    )

    def residual(params: lmfit.Parameters) -> np.ndarray:
        shared, per_session = pmap.unpack(params)
        return p.residual(shared, per_session)

    out, wall = timed(
        lambda: lmfit.minimize(residual, pmap.lmfit_parameters(), method="least_squares")
    )
    shared, _ = pmap.unpack(out.params)
    z = max(abs(shared[n] - TRUTH[n]) / out.params[n].stderr for n in p.params.free)
    return int(out.nfev), wall, float(z)


FLEXINOL = (
    Path(__file__).resolve().parents[2]
    / "shared/data/external/maestrolab_calibrating/data/NiTi_flexinol"
)
FLEXINOL_MPA = (50, 100, 150, 172, 200)


def flexinol_figures() -> dict[str, float]:
    """Real data: the five Flexinol isobaric curves fitted jointly with `isobaric` (SOURCES.md 1.5)."""
    curves = []
    for mpa in FLEXINOL_MPA:
        data = np.loadtxt(FLEXINOL / f"filtered_data_{mpa}MPa.txt", skiprows=1)
        curves.append(Curve(f"{mpa}MPa", data[:, 0], data[:, 1], mpa * 1e6))
    result, wall = timed(lambda: fit(joint_problem(curves)).result)
    figures = {
        f"flexinol_{k}": round(result.parameters[k].value, 4) for k in ("As", "Af", "Ms", "Mf")
    }
    figures |= {
        f"flexinol_{k}_MPa_per_K": round(result.parameters[k].value / 1e6, 3) for k in ("CA", "CM")
    }
    figures["flexinol_eps_L"] = round(result.parameters["eps_L"].value, 5)
    figures |= {
        f"flexinol_nrmse_{s}": round(m["strain"].nrmse, 4) for s, m in result.metrics.items()
    }
    figures["flexinol_wall_s"] = round(wall, 2)
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a shorter emcee run (under a minute)")
    parser.add_argument("--workers", type=int, default=2, help="emcee worker processes")
    arguments = parser.parse_args()
    quick, workers = arguments.quick, arguments.workers
    rng = np.random.default_rng(20261213)
    one = problem([session(rng, "one", BIAS, CHANNELS)], FIVE)
    fit(one)  # warm up the compiled model
    single, single_wall = timed(lambda: fit(one).result)
    base_nfev, base_wall, base_z = unscaled_fit(one)

    loads = [{"kind": "dead_weight", "mass_kg": m} for m in (0.1, 0.3, 0.5)]
    three = problem([session(rng, f"m{i}", load, CHANNELS) for i, load in enumerate(loads)],
                    ("As", "Af", "CA", "Ms", "Mf", "CM"))  # fmt: skip
    joint, joint_wall = timed(lambda: fit(three).result)

    walkers, steps = (32, 500) if quick else (64, 1000)
    options = FitOptions(
        "emcee",
        seed=1,
        emcee_walkers=walkers,
        emcee_steps=steps,
        emcee_burn=steps // 4,
        workers=workers,
    )
    blocked = problem(
        [session(rng, "b", {"kind": "blocked", "preload_n": 2.0}, ("force", "temperature"))],
        ("CA", "h"),
    )
    sampled, emcee_wall = timed(lambda: fit(blocked, options).result)

    figures = {
        "single_fit_wall_s": round(single_wall, 3),
        "single_fit_nfev": single.nfev,
        "single_fit_max_z": round(max_z(single, FIVE), 2),
        "unscaled_baseline_wall_s": round(base_wall, 3),
        "unscaled_baseline_nfev": base_nfev,
        "unscaled_baseline_max_z": round(base_z, 2),
        "ratio_baseline_to_single_wall": round(base_wall / single_wall, 2),
        "joint_three_sessions_wall_s": round(joint_wall, 3),
        "joint_three_sessions_nfev": joint.nfev,
        "joint_max_z": round(max_z(joint, ("As", "Af", "CA", "Ms", "Mf", "CM")), 2),
        "emcee_evaluations": walkers * steps,
        "emcee_workers": workers,
        "emcee_wall_s": round(emcee_wall, 2),
        "emcee_evaluations_per_s": round(walkers * steps / emcee_wall, 1),
        "emcee_acceptance_fraction": round(sampled.method_info["emcee"]["acceptance_fraction"], 3),
    }
    if FLEXINOL.is_dir():  # the shared real data sit beside the checkout
        figures |= flexinol_figures()
    units = {
        k: ("1/s" if k.endswith("per_s") else "s" if k.endswith("_s") else "1") for k in figures
    }
    units |= {k: "degC" for k in figures if k.split("_")[-1] in ("As", "Af", "Ms", "Mf")}
    units |= {k: "MPa/K" for k in figures if k.endswith("MPa_per_K")}
    print(
        f"one session, 5 free: {single_wall:.3f} s, {single.nfev} evaluations (unscaled baseline "
        f"{base_wall:.3f} s, {base_nfev}); three sessions: {joint_wall:.3f} s, {joint.nfev}; "
        f"emcee {walkers * steps} evaluations in {emcee_wall:.1f} s"
    )
    print(json.dumps({"benchmark": "fit", "figures": figures, "units": units}))


if __name__ == "__main__":
    main()
