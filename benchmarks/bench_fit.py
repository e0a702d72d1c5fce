"""Benchmark: sma_wire fits — one session with 5 free parameters, a joint fit of three sessions,
and an emcee run — wall time and model evaluations, with the recovery error of each; and, when
the shared real data sit beside the checkout, the isobaric fits of the Flexinol and NiTiHf
curves (the held-out Flexinol 172 MPa NRMSE, the NiTiHf NRMSE per curve).

Sessions are synthetic (the device simulated at a 1 ms step plus white noise, from
support.synthetic), so the truth is known. Baseline measured in the same run: the same
one-session fit with lmfit's default x_scale (no Jacobian scaling) — the ratio shows what the
scaling buys.

    python benchmarks/bench_fit.py [--quick] [--workers N]

The last line printed is one JSON object (benchmark contract in DESIGN.md).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import _support  # noqa: F401  (this checkout and tests/ on sys.path: see _support.py)
import lmfit
import numpy as np
from support.isobaric_curves import Curve, held_out_problem, joint_problem
from support.synthetic import TRUTH, problem, session

from calib.fit import FitOptions, fit, reported_stderr
from calib.parameter_map import ParameterMap
from calib.problem import Problem
from calib.result import FitResult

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
    pmap = ParameterMap.for_problem(p)

    def residual(params: lmfit.Parameters) -> np.ndarray:
        shared, per_session = pmap.unpack(params)
        return p.residual(shared, per_session)

    out, wall = timed(
        lambda: lmfit.minimize(residual, pmap.lmfit_parameters(), method="least_squares")
    )
    shared, _ = pmap.unpack(out.params)
    stderr = reported_stderr(out, pmap)
    z = max(abs(shared[n] - TRUTH[n]) / stderr[n] for n in p.params.free)
    return int(out.nfev), wall, float(z)


# the shared real data: beside the checkout, or where SMACAL_SHARED says (as for the tests)
SHARED_EXTERNAL = (
    Path(os.environ.get("SMACAL_SHARED", Path(__file__).resolve().parents[2] / "shared"))
    / "data/external"
)
FLEXINOL = SHARED_EXTERNAL / "maestrolab_calibrating/data/NiTi_flexinol"
FLEXINOL_MPA = (50, 100, 150, 172, 200)
FLEXINOL_HELD_OUT_MPA = 172
NITIHF = SHARED_EXTERNAL / "maestrolab_SMA-REACT/input/cal_sample_2"
NITIHF_MPA = (7, 50, 100, 200, 300, 400)
PREVIOUS_FREE = ("As", "Af", "Ms", "Mf", "CA", "CM", "eps_L")  # the model form before issue 11


def flexinol_curve(mpa: int, strain_zero: str) -> Curve:
    data = np.loadtxt(FLEXINOL / f"filtered_data_{mpa}MPa.txt", skiprows=1)
    return Curve(f"{mpa}MPa", data[:, 0], data[:, 1], mpa * 1e6, strain_zero)


def nitihf_curve(mpa: int) -> Curve:
    data = np.loadtxt(NITIHF / f"{mpa} MPa.txt")
    return Curve(f"{mpa}MPa", data[:, 0], data[:, 1] / 100.0, mpa * 1e6)  # strain in % -> 1


def flexinol_figures() -> dict[str, float]:
    """Real data: the five Flexinol isobaric curves fitted jointly with `isobaric` (SOURCES.md 1.5)
    in the model form before issue 11 (constant eps_L, a fitted offset per curve): the baseline."""
    curves = [flexinol_curve(mpa, "none") for mpa in FLEXINOL_MPA]
    problem = joint_problem(curves, PREVIOUS_FREE, transformation_strain="constant")
    result, wall = timed(lambda: fit(problem).result)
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


def held_out_figures() -> dict[str, float]:
    """Real data in support.isobaric_curves' model form: Flexinol fitted on 50-200 MPa predicts the
    held-out 172 MPa curve (aligned by the export's hot-end zero, nothing fitted to it); the six
    NiTiHf curves (SOURCES.md 1.6) fitted jointly, NRMSE per curve (7 MPa is not judged)."""
    fitted = [
        flexinol_curve(mpa, "hottest") for mpa in FLEXINOL_MPA if mpa != FLEXINOL_HELD_OUT_MPA
    ]
    problem = joint_problem(fitted)
    held_out = held_out_problem([flexinol_curve(FLEXINOL_HELD_OUT_MPA, "hottest")], problem)
    flexinol, flexinol_wall = timed(lambda: fit(problem, validation=held_out).result)
    nitihf, nitihf_wall = timed(
        lambda: fit(joint_problem([nitihf_curve(mpa) for mpa in NITIHF_MPA])).result
    )
    name = f"{FLEXINOL_HELD_OUT_MPA}MPa"
    figures = {
        f"flexinol_heldout_nrmse_{name}": round(flexinol.validation[name]["strain"].nrmse, 4),
        "flexinol_heldout_fit_wall_s": round(flexinol_wall, 2),
    }
    figures |= {f"nitihf_nrmse_{s}": round(m["strain"].nrmse, 4) for s, m in nitihf.metrics.items()}
    figures["nitihf_H_sat"] = round(nitihf.parameters["H_sat"].value, 5)
    figures["nitihf_fit_wall_s"] = round(nitihf_wall, 2)
    return figures


def real_data_line(figures: dict[str, float]) -> str:
    """The printed summary of the real-data figures."""
    name = f"flexinol_heldout_nrmse_{FLEXINOL_HELD_OUT_MPA}MPa"
    per_curve = ", ".join(
        f"{mpa} MPa {figures[f'nitihf_nrmse_{mpa}MPa']:.4f}" for mpa in NITIHF_MPA
    )
    return (
        f"real data: Flexinol held-out {FLEXINOL_HELD_OUT_MPA} MPa NRMSE {figures[name]:.4f} "
        f"(previous form, all five fitted: {figures['flexinol_nrmse_172MPa']:.4f}); "
        f"NiTiHf NRMSE {per_curve} (7 MPa not judged)"
    )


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
        method="emcee",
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
    sampled, emcee_wall = timed(lambda: fit(blocked, options=options).result)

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
    real = FLEXINOL.is_dir() and NITIHF.is_dir()  # the shared real data sit beside the checkout
    if real:
        figures |= flexinol_figures() | held_out_figures()
    else:
        print(f"real-data figures left out: {SHARED_EXTERNAL} not found (set SMACAL_SHARED)")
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
    if real:
        print(real_data_line(figures))
    print(json.dumps({"benchmark": "fit", "figures": figures, "units": units}))


if __name__ == "__main__":
    main()
