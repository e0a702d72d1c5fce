"""fit(problem) -> FitOutcome: lmfit with honest statistics and loud failure.

Methods: ``least_squares`` (trust-region reflective, finite-difference Jacobian); a global
``differential_evolution`` start polished by least squares; and ``emcee`` (lmfit's wrapper),
which samples the posterior around the least-squares optimum. Non-convergence and solver failure
are a ``status == "failed"`` result with its message, never a print; the caller decides the
exit code.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import lmfit
import numpy as np

from calib.assemble import assemble_result, failed_result
from calib.parameter_map import ParameterMap
from calib.problem import Problem
from calib.profile_derived import profile_interval
from models.errors import ParameterError, SimulationError
from models.parameters import ParameterSet

METHODS = ("least_squares", "differential_evolution", "emcee")
Progress = Callable[[int], None]


@dataclass(frozen=True)
class FitOptions:
    """How to fit: method, evaluation budget, seed, sampler size, profile intervals."""

    method: str = "least_squares"
    max_nfev: int | None = None
    seed: int = 0
    emcee_walkers: int = 32
    emcee_steps: int = 600
    emcee_burn: int = 200
    profile_ci: bool = False
    workers: int = 1  # emcee: processes evaluating walkers in parallel

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(
                f"fit method '{self.method}' is unknown; expected one of {', '.join(METHODS)}"
            )
        if self.emcee_burn >= self.emcee_steps:
            raise ValueError("emcee: burn-in must be shorter than the number of steps")


DEFAULT_OPTIONS = FitOptions()


@dataclass(frozen=True)
class FitOutcome:
    """The result, the fitted shared parameters and the fitted per-session nuisance values."""

    result: Any  # calib.result.FitResult
    params: ParameterSet
    per_session: list[dict[str, float]] = field(default_factory=list)


class _Residual:
    """Weighted residuals of the problem at lmfit parameters (picklable, for worker processes)."""

    def __init__(self, problem: Problem, pmap: ParameterMap) -> None:
        self.problem, self.pmap = problem, pmap

    def __call__(self, params: lmfit.Parameters) -> np.ndarray:
        shared, per_session = self.pmap.unpack(params)
        return self.problem.residual(shared, per_session)


class _Counter:
    def __init__(self, progress: Progress | None) -> None:
        self.progress, self.nfev = progress, 0

    def __call__(
        self, params: lmfit.Parameters, iteration: int, *args: object, **kws: object
    ) -> bool:
        self.nfev += 1
        if self.progress is not None:
            self.progress(self.nfev)
        return False


def fit(
    problem: Problem,
    options: FitOptions | None = None,
    progress: Progress | None = None,
    validation: Problem | None = None,
) -> FitOutcome:
    """Fit the problem's free parameters (and nuisances); predict ``validation`` without refitting."""
    options = options or DEFAULT_OPTIONS
    if not problem.params.free and not problem.nuisances:
        raise ValueError("no free parameters: give at least one with --free")
    started = time.perf_counter()
    pmap = ParameterMap(
        problem.params, problem.nuisances, [e.session for e in problem.experiments],
        problem.initial_nuisances(),
    )  # fmt: skip

    residual = _Residual(problem, pmap)
    counter = _Counter(progress)
    minimizer = lmfit.Minimizer(residual, pmap.lmfit_parameters(), iter_cb=counter)
    try:
        out, info = _minimise(minimizer, options)
        if options.method == "emcee" and out.success:
            # the sampler's worker processes get a minimizer without the progress callback
            sampler = minimizer if options.workers == 1 else lmfit.Minimizer(residual, out.params)
            info |= _sample(sampler, out, pmap, options)
        elif options.profile_ci and out.success and out.errorbars:
            info |= _profile(minimizer, out, pmap)
    except (SimulationError, ParameterError) as error:
        wall = time.perf_counter() - started
        message = f"the model failed during the fit: {error}"
        return FitOutcome(
            failed_result(problem, message, wall, options.method, counter.nfev), problem.params
        )
    shared, per_session = pmap.unpack(out.params)
    fitted = problem.params.with_values(shared, source="fitted")
    success = bool(out.success) and not getattr(out, "aborted", False)
    message = str(out.message) if success else f"did not converge: {out.message}"
    result = assemble_result(
        problem, out, pmap, fitted, per_session, success, message,
        time.perf_counter() - started, options.method, counter.nfev, info, validation,
    )  # fmt: skip
    return FitOutcome(result, fitted, per_session)


def _minimise(minimizer: lmfit.Minimizer, options: FitOptions) -> tuple[Any, dict[str, Any]]:
    """Least squares, after a differential-evolution start when asked."""
    info: dict[str, Any] = {}
    params = None
    if options.method == "differential_evolution":
        varying = [p for p in minimizer.params.values() if p.vary]
        unbounded = [p.name for p in varying if not (math.isfinite(p.min) and math.isfinite(p.max))]
        if unbounded:
            raise ParameterError(
                f"differential_evolution needs finite bounds; parameter '{unbounded[0]}' has none"
            )
        start = minimizer.minimize(method="differential_evolution", seed=options.seed, polish=False,
                                   max_nfev=options.max_nfev)  # fmt: skip
        info["global_start"] = {"method": "differential_evolution", "nfev": int(start.nfev),
                                "seed": options.seed, "chisqr": _finite(start.chisqr)}  # fmt: skip
        params = start.params
    out = minimizer.minimize(method="least_squares", params=params, max_nfev=options.max_nfev,
                             x_scale="jac")  # fmt: skip
    return out, info


def _finite(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _sample(
    minimizer: lmfit.Minimizer, out: Any, pmap: ParameterMap, options: FitOptions
) -> dict[str, Any]:
    """Posterior by emcee around the optimum: medians, 68 % and 95 % intervals, autocorrelation."""
    params = out.params.copy()
    run = minimizer.emcee(params=params, steps=options.emcee_steps, nwalkers=options.emcee_walkers,
                          burn=options.emcee_burn, seed=options.seed, is_weighted=True,
                          workers=options.workers,
                          progress=False)  # fmt: skip
    chain = run.flatchain
    posterior = {}
    for row in pmap.reported():
        samples = np.sum([chain[term].to_numpy() for term in row.lmfit_terms], axis=0)
        q = np.percentile(samples, [2.5, 15.865, 50.0, 84.135, 97.5])
        posterior[row.name] = {"median": float(q[2]), "sigma68": float((q[3] - q[1]) / 2),
                               "ci95": [float(q[0]), float(q[4])]}  # fmt: skip
    acor = getattr(run, "acor", None)
    names = list(run.var_names)
    return {
        "emcee": {
            "walkers": options.emcee_walkers,
            "steps": options.emcee_steps,
            "burn": options.emcee_burn,
            "seed": options.seed,
            "workers": options.workers,
            "samples_kept": int(chain.shape[0]),
            "acceptance_fraction": float(np.mean(run.acceptance_fraction)),
            "autocorrelation_steps": None
            if acor is None
            else {n: _finite(a) for n, a in zip(names, np.atleast_1d(acor), strict=True)},
            "posterior": posterior,
        }
    }


def _profile(minimizer: lmfit.Minimizer, out: Any, pmap: ParameterMap) -> dict[str, Any]:
    """95 % profile-likelihood intervals: lmfit.conf_interval for the directly varied parameters,
    calib.profile_derived for those fitted through a width (Af = As + width)."""
    reported = pmap.reported()
    direct = [r.name for r in reported if r.lmfit_terms == (r.name,)]
    try:
        ci = lmfit.conf_interval(minimizer, out, p_names=direct, sigmas=[0.95])
    except (ValueError, RuntimeError, lmfit.minimizer.MinimizerException) as error:
        return {"profile_ci95": {}, "profile_ci95_error": str(error)}
    intervals = {}
    for name, rows in ci.items():
        values = [v for _, v in rows]
        intervals[name] = [float(min(values)), float(max(values))]
    at_bound = []
    for r in reported:
        if r.lmfit_terms == (r.name,):
            continue
        spec = pmap.params.parameter(r.name)
        try:
            interval, stopped = profile_interval(
                minimizer, out, r.name, *r.lmfit_terms, (spec.lower, spec.upper)
            )
        except (ValueError, RuntimeError, SimulationError, ParameterError) as error:
            return {"profile_ci95": intervals, "profile_ci95_error": f"{r.name}: {error}"}
        intervals[r.name] = interval
        if stopped:
            at_bound.append(r.name)
    return {"profile_ci95": intervals} | ({"profile_ci95_at_bound": at_bound} if at_bound else {})
