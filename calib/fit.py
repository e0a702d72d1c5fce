"""fit(problem) -> FitOutcome: lmfit with honest statistics; a fit always ends with a result.

Methods: ``least_squares`` (trust-region reflective, finite-difference Jacobian); a global
``differential_evolution`` start polished by least squares; and ``emcee`` (lmfit's wrapper),
which samples the posterior around the least-squares optimum.

Every trial point respects the parameters' bounds and orderings (calib.parameter_map). A trial
point where the model refuses to run (a validity error, a solver failure, a non-finite output)
is a failed evaluation: its residual is a large finite constant, PENALTY_FACTOR times the
residual scale at the start, so the optimiser sees a much worse point and steps back; how many
evaluations failed, and the first message, go into ``method_info``. The starting point itself
must evaluate: a model error there is bad input (CalibError, exit 2) named as such.

The status is ``converged``, ``failed`` (the optimiser did not converge, or the fitted model
reproduces nothing: R^2 <= 0 on every channel) or ``not_identified`` (no free parameter moved
from its start, or the Jacobian at the optimum is rank-deficient; the message names the
parameters).
"""

from __future__ import annotations

import contextlib
import io
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import lmfit
import numpy as np
from emcee.autocorr import integrated_time
from lmfit.confidence import f_compare
from scipy.stats import f as f_distribution

from calib.assemble import assemble_result, failed_result
from calib.errors import CalibError
from calib.identification import identification
from calib.parameter_map import ParameterMap
from calib.problem import Problem
from calib.profile_derived import LEVEL, profile_interval
from calib.result import FitResult
from models.errors import ParameterError, ProtocolError, SetupError, SimulationError
from models.parameters import ParameterSet

METHODS = ("least_squares", "differential_evolution", "emcee")
Progress = Callable[[int], None]
# errors a model raises at a point it cannot simulate: a failed evaluation, not an abort
MODEL_ERRORS = (SimulationError, ParameterError, ProtocolError, SetupError)
PENALTY_FACTOR = 1e3  # a failed evaluation costs (1e3)^2 times the start's mean square residual
# emcee's guideline: a chain is long enough for stable intervals at 50 autocorrelation times
EMCEE_MIN_TAU_MULTIPLE = 50.0

#: Most steps per walker kept in fit.json for the trace and corner plots (the chain thinned).
EMCEE_TRACE_STEPS = 200


@dataclass(frozen=True, kw_only=True)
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
            raise CalibError(
                f"--method {self.method}: unknown; expected one of {', '.join(METHODS)}"
            )
        if self.max_nfev is not None and self.max_nfev < 1:
            raise CalibError(f"--max-nfev {self.max_nfev}: expected a positive number")
        if self.method != "emcee":
            return  # the sampler's options apply only to the sampler
        for option, value, least in (("--emcee-steps", self.emcee_steps, 1),
                                     ("--emcee-walkers", self.emcee_walkers, 2),
                                     ("--emcee-burn", self.emcee_burn, 0),
                                     ("--workers", self.workers, 1)):  # fmt: skip
            if value < least:
                raise CalibError(f"{option} {value}: expected at least {least}")
        if self.emcee_burn >= self.emcee_steps:
            raise CalibError(
                f"--emcee-burn {self.emcee_burn}: the burn-in must be shorter than "
                f"--emcee-steps ({self.emcee_steps})"
            )


DEFAULT_OPTIONS = FitOptions()


@dataclass(frozen=True)
class FitOutcome:
    """The result, the fitted shared parameters and the fitted per-session nuisance values."""

    result: FitResult
    params: ParameterSet
    per_session: list[dict[str, float]] = field(default_factory=list)


class _Residual:
    """Weighted residuals at lmfit parameters; a model error gives the penalty (picklable)."""

    def __init__(self, problem: Problem, pmap: ParameterMap, penalty: float) -> None:
        self.problem, self.pmap, self.penalty = problem, pmap, penalty
        self.size = problem.ndata
        self.failed = 0
        self.first_error: str | None = None

    def __call__(self, params: lmfit.Parameters) -> np.ndarray:
        shared, per_session = self.pmap.unpack(params)
        try:
            r = self.problem.residual(shared, per_session)
            if np.all(np.isfinite(r)):
                return r
            error = "the model gave a non-finite value"
        except MODEL_ERRORS as exc:
            error = str(exc)
        self.failed += 1
        if self.first_error is None:
            self.first_error = f"{error} (at {_point(shared)})"
        return np.full(self.size, self.penalty)


def _point(values: dict[str, float]) -> str:
    return ", ".join(f"{k}={v:.6g}" for k, v in values.items())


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


def start_residual(problem: Problem, pmap: ParameterMap) -> np.ndarray:
    """Residuals at the starting values; CalibError (bad input) when the model refuses them."""
    shared, per_session = pmap.unpack(pmap.lmfit_parameters())
    try:
        r = problem.residual(shared, per_session)
    except MODEL_ERRORS as error:
        raise CalibError(
            f"the model '{problem.device.name}' cannot be evaluated at the starting values "
            f"({_origins(problem.params)}): {error}"
        ) from None
    if not np.all(np.isfinite(r)):
        raise CalibError(
            f"the model '{problem.device.name}' gives non-finite values at the starting values "
            f"({_origins(problem.params)})"
        )
    return r


def _origins(params: ParameterSet) -> str:
    """Where the free parameters' starting values came from, e.g. 'As=70.5 (data start)'."""
    return (
        ", ".join(f"{p.name}={p.value:.6g} ({p.origin})" for p in params.entries if p.vary)
        or "no free shared parameter"
    )


def fit(
    problem: Problem,
    *,
    options: FitOptions | None = None,
    progress: Progress | None = None,
    validation: Problem | None = None,
) -> FitOutcome:
    """Fit the problem's free parameters (and nuisances); predict ``validation`` without refitting."""
    options = options or DEFAULT_OPTIONS
    pmap = ParameterMap.for_problem(problem)
    if not pmap.reported():
        raise CalibError("no free parameters: give at least one with --free or --per-session")
    started = time.perf_counter()
    r0 = start_residual(problem, pmap)
    penalty = PENALTY_FACTOR * max(float(np.sqrt(np.mean(r0**2))), 1.0)
    residual = _Residual(problem, pmap, penalty)
    counter = _Counter(progress)
    minimizer = lmfit.Minimizer(residual, pmap.lmfit_parameters(), iter_cb=counter)
    out, info = _minimise(minimizer, options)
    identified = identification(out, pmap)
    if options.method == "emcee" and out.success and identified.ok:
        # the sampler's worker processes get a minimizer without the progress callback
        sampler = minimizer if options.workers == 1 else lmfit.Minimizer(residual, out.params)
        info |= _sample(sampler, out=out, pmap=pmap, options=options)
    elif options.profile_ci and out.success and identified.ok and out.errorbars:
        info |= _profile(problem, minimizer=minimizer, out=out, pmap=pmap, penalty=penalty)
    if residual.failed:
        info["failed_evaluations"] = {"count": residual.failed, "first": residual.first_error}
    shared, per_session = pmap.unpack(out.params)
    fitted = problem.params.with_values(
        {n: shared[n] for n in problem.params.free},
        source=f"fitted ({options.method})",
        origin="fitted",
    )
    if not (out.success and not getattr(out, "aborted", False)):
        status, message = "failed", f"did not converge: {out.message}"
    elif not identified.ok:
        status, message = "not_identified", identified.message
    else:
        status, message = "converged", str(out.message)
    try:
        result = assemble_result(
            problem,
            out=out,
            pmap=pmap,
            fitted=fitted,
            per_session=per_session,
            status=status,
            message=message,
            wall=time.perf_counter() - started,
            method=options.method,
            nfev=counter.nfev,
            info=info,
            validation=validation,
            identified=identified,
        )
    except MODEL_ERRORS as error:  # the optimum itself cannot be simulated again
        message = f"the model failed at the fitted values: {error}"
        result = failed_result(
            problem,
            message=message,
            wall=time.perf_counter() - started,
            method=options.method,
            nfev=counter.nfev,
            info=info,
        )
    return FitOutcome(result, fitted, per_session)


def _minimise(minimizer: lmfit.Minimizer, options: FitOptions) -> tuple[Any, dict[str, Any]]:
    """Least squares, after a differential-evolution start when asked."""
    info: dict[str, Any] = {}
    params = None
    if options.method == "differential_evolution":
        varying = [p for p in minimizer.params.values() if p.vary]
        unbounded = [p.name for p in varying if not (math.isfinite(p.min) and math.isfinite(p.max))]
        if unbounded:
            raise CalibError(
                f"--method differential_evolution needs finite bounds; parameter "
                f"'{unbounded[0]}' has none (give min and max in the parameter file)"
            )
        start = minimizer.minimize(
            method="differential_evolution",
            seed=options.seed,
            polish=False,
            max_nfev=options.max_nfev,
        )
        info["global_start"] = {
            "method": "differential_evolution",
            "nfev": int(start.nfev),
            "seed": options.seed,
            "chisqr": _finite(start.chisqr),
        }
        params = start.params
    out = minimizer.minimize(
        method="least_squares", params=params, max_nfev=options.max_nfev, x_scale="jac"
    )
    if options.method == "emcee":
        info["optimum"] = {name: float(out.params[name].value) for name in out.var_names}
    return out, info


def _finite(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def _sample(
    minimizer: lmfit.Minimizer, *, out: Any, pmap: ParameterMap, options: FitOptions
) -> dict[str, Any]:
    """Posterior by emcee around the optimum: medians, 68 % and 95 % intervals, autocorrelation."""
    nvarys = len(out.var_names)
    if options.emcee_walkers < 2 * nvarys:
        raise CalibError(
            f"--emcee-walkers {options.emcee_walkers}: emcee needs at least twice the number of "
            f"varied parameters ({2 * nvarys})"
        )
    with contextlib.redirect_stdout(io.StringIO()):  # lmfit prints emcee's short-chain error
        run = minimizer.emcee(
            params=out.params.copy(),
            steps=options.emcee_steps,
            nwalkers=options.emcee_walkers,
            burn=options.emcee_burn,
            seed=options.seed,
            is_weighted=True,
            workers=options.workers,
            progress=False,
        )
    chain = run.flatchain
    samples = pmap.reported_values({n: chain[n].to_numpy() for n in chain.columns})
    posterior = {}
    for name, values in samples.items():
        q = np.percentile(values, [2.5, 15.865, 50.0, 84.135, 97.5])
        posterior[name] = {
            "median": float(q[2]),
            "sigma68": float((q[3] - q[1]) / 2),
            "ci95": [float(q[0]), float(q[4])],
        }
    names = list(run.var_names)
    # tau per parameter on the kept chain (steps, walkers, parameters); quiet: an estimate
    # even when the chain is too short, which the check below then reports
    autocorr_log = logging.getLogger("emcee.autocorr")  # its warning becomes our check below
    level, autocorr_log.level = autocorr_log.level, logging.ERROR
    try:
        tau = integrated_time(np.asarray(run.chain), quiet=True) if run.chain.ndim == 3 else None
    finally:
        autocorr_log.setLevel(level)
    kept = options.emcee_steps - options.emcee_burn
    tau_max = None if tau is None else float(np.nanmax(tau))
    # the kept chain per walker, thinned to at most EMCEE_TRACE_STEPS steps: the report's trace
    # and corner plots (the full chain would grow fit.json by walkers x steps x parameters)
    steps = np.asarray(run.chain)
    thin = max(1, math.ceil(steps.shape[0] / EMCEE_TRACE_STEPS)) if steps.ndim == 3 else 1
    walks = (
        pmap.reported_values({n: steps[::thin, :, i] for i, n in enumerate(names)})
        if steps.ndim == 3
        else {}
    )
    long_enough = tau_max is not None and kept >= EMCEE_MIN_TAU_MULTIPLE * tau_max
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
            if tau is None
            else {n: _finite(a) for n, a in zip(names, np.atleast_1d(tau), strict=True)},
            "steps_per_autocorrelation": None if not tau_max else kept / tau_max,
            "long_enough": bool(long_enough),
            "posterior": posterior,
            "trace_thin": thin,
            "trace": {n: np.asarray(v, dtype=float).T.tolist() for n, v in walks.items()},
        }
    }


#: How the profile intervals are found, as the report's caption names it.
PROFILE_METHOD = (
    "F-test of the refit with the parameter held against the best fit (lmfit.conf_interval; "
    "calib.profile_derived for the upper end of an ordered pair)"
)


class _ProfileCurves:
    """Every refit a profile search makes, as (value held, chi-square rise) per parameter."""

    def __init__(self, best: Any) -> None:
        self.best, self.points = best, {}

    def add(self, name: str, value: float, refit: Any) -> None:
        rise = float(refit.chisqr) - float(self.best.chisqr)
        if math.isfinite(rise) and math.isfinite(value):
            self.points.setdefault(name, []).append((float(value), rise))

    def prob(self, best: Any, new: Any) -> float:
        """lmfit's F-test (f_compare), recording the refit of the one parameter held."""
        held = [n for n in best.var_names if n not in new.var_names]
        if len(held) == 1:
            self.add(held[0], float(new.params[held[0]].value), new)
        return float(f_compare(best, new))

    def record(self, estimates: dict[str, float]) -> dict[str, Any]:
        """method_info's ``profile_ci95_curves``: each curve by value, the estimate at 0, and the
        chi-square rise the F-test's LEVEL point is (an interval end reaches it)."""
        nfree = int(self.best.nfree)
        threshold = float(self.best.chisqr) * float(f_distribution.ppf(LEVEL, 1, nfree)) / nfree
        curves = {}
        for name, points in self.points.items():
            table = dict(points) | {estimates[name]: 0.0}  # 0 at the estimate, by definition
            table = dict(sorted(table.items()))
            curves[name] = {"value": list(table), "delta_chisqr": list(table.values())}
        return {
            "method": PROFILE_METHOD,
            "level": LEVEL,
            "threshold_delta_chisqr": threshold,
            "curves": curves,
        }


def _profile(
    problem: Problem, *, minimizer: lmfit.Minimizer, out: Any, pmap: ParameterMap, penalty: float
) -> dict[str, Any]:
    """95 % profile-likelihood intervals: lmfit.conf_interval for the directly varied parameters,
    calib.profile_derived for the upper ends of ordered pairs (fitted through their position);
    the refits each search made are kept as the profile curves (``profile_ci95_curves``)."""
    reported = pmap.reported()
    direct = [r.name for r in reported if r.direct]
    profiles = _ProfileCurves(out)
    try:
        ci = lmfit.conf_interval(
            minimizer, out, p_names=direct, sigmas=[LEVEL], prob_func=profiles.prob
        )
    except (ValueError, RuntimeError, lmfit.minimizer.MinimizerException) as error:
        return {"profile_ci95": {}, "profile_ci95_error": str(error)}
    intervals = {}
    for name, rows in ci.items():
        values = [v for _, v in rows]
        intervals[name] = [float(min(values)), float(max(values))]
    shared, per_session = pmap.unpack(out.params)
    best = problem.params.with_values(shared)
    estimates = {name: float(out.params[name].value) for name in direct}
    stderr = reported_stderr(out, pmap)
    at_bound = []
    for r in reported:
        if r.direct:
            continue
        lo, hi = pmap.upper_ends[r.name].lo, r.name

        def refit(value: float, lo: str = lo, hi: str = hi) -> Any:
            start = best.with_overrides(
                {
                    hi: {"value": value, "vary": False},
                    lo: {"value": min(best[lo], value - 2 * pmap.upper_ends[hi].gap)},
                }
            )
            trial = ParameterMap.for_problem(problem, start, per_session)
            fixed = lmfit.Minimizer(_Residual(problem, trial, penalty), trial.lmfit_parameters())
            fitted = fixed.minimize(method="least_squares", x_scale="jac")
            profiles.add(hi, value, fitted)
            return fitted

        spec = problem.params.parameter(hi)
        # As must stay below the trial Af by the pair's gap
        low_end = max(spec.lower, problem.params.parameter(lo).lower + 3 * pmap.upper_ends[hi].gap)
        estimates[hi] = float(best[hi])
        try:
            interval, stopped = profile_interval(
                refit,
                best=out,
                centre=best[hi],
                sigma=stderr.get(hi),
                bounds=(low_end, spec.upper),
                name=hi,
            )
        except (ValueError, RuntimeError, *MODEL_ERRORS) as error:
            return {
                "profile_ci95": intervals,
                "profile_ci95_error": f"{hi}: {error}",
                "profile_ci95_curves": profiles.record(estimates),
            }
        intervals[hi] = interval
        if stopped:
            at_bound.append(hi)
    return (
        {"profile_ci95": intervals}
        | ({"profile_ci95_at_bound": at_bound} if at_bound else {})
        | {"profile_ci95_curves": profiles.record(estimates)}
    )


def reported_stderr(out: Any, pmap: ParameterMap) -> dict[str, float]:
    """Standard errors of the reported parameters from lmfit's covariance (J C J^T)."""
    if out.covar is None:
        return {}
    x = {n: float(out.params[n].value) for n in out.var_names}
    cov = pmap.covariance(out.var_names, out.covar, x)
    return {
        r.name: float(math.sqrt(c))
        for r, c in zip(pmap.reported(), np.diag(cov), strict=True)
        if c >= 0
    }
