"""fit(problem) -> FitResult: lmfit least squares with honest statistics and loud failure.

Non-convergence and solver failure are a ``status == "failed"`` result with its message,
never a print; the caller decides the exit code.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import lmfit
import numpy as np

from calib.lmfit_bridge import to_lmfit, values_of
from calib.metrics import channel_metrics
from calib.problem import Problem
from calib.result import ChannelSeries, FitResult, Metrics, NoiseSetting, ParameterEstimate
from models.errors import ParameterError, SimulationError
from models.parameters import ParameterSet

Z95 = 1.959963984540054  # two-sided 95 % quantile of the normal distribution
CORRELATION_WARNING = 0.95  # |r| above this: the pair is practically not separable
BOUND_FRACTION = 1e-6  # a value this close to a bound (relative to the range) is "at the bound"
REDCHI_RANGE = (0.5, 2.0)  # reduced chi-square outside this: the noise model or the model is off

Progress = Callable[[int], None]


def fit(
    problem: Problem,
    method: str = "least_squares",
    max_nfev: int | None = None,
    progress: Progress | None = None,
) -> tuple[FitResult, ParameterSet]:
    """Fit the problem's free parameters; return the result and the fitted ParameterSet.

    ``progress(nfev)`` is called after every model evaluation (for a progress display).
    """
    if method != "least_squares":
        raise ValueError(f"fit method '{method}' is not available yet; use least_squares")
    if not problem.params.free:
        raise ValueError("no free parameters: give at least one with --free")
    started = time.perf_counter()

    def residual(p: lmfit.Parameters) -> np.ndarray:
        return problem.residual(values_of(p))

    def iteration(params: lmfit.Parameters, nfev: int, *args: object) -> bool:
        if progress is not None:
            progress(nfev)
        return False

    failure = None
    try:
        out = lmfit.minimize(
            residual,
            to_lmfit(problem.params),
            method="least_squares",
            max_nfev=max_nfev,
            iter_cb=iteration,
            x_scale="jac",
        )
    except (SimulationError, ParameterError) as error:
        failure = f"the model failed during the fit: {error}"
        out = None
    wall = time.perf_counter() - started
    if out is None:
        return _failed_result(problem, failure or "", wall), problem.params
    fitted = problem.params.with_values(values_of(out.params), source="fitted")
    success = bool(out.success) and not getattr(out, "aborted", False)
    message = str(out.message) if success else f"did not converge: {out.message}"
    result = _assemble(problem, out, fitted, success, message, wall)
    return result, fitted


def _estimates(
    problem: Problem, out: lmfit.minimizer.MinimizerResult | None, fitted: ParameterSet
) -> dict[str, ParameterEstimate]:
    estimates = {}
    for p in fitted.entries:
        initial = problem.params.parameter(p.name)
        stderr = None
        if out is not None and p.vary:
            s = out.params[p.name].stderr
            stderr = float(s) if s is not None and math.isfinite(s) else None
        ci = (p.value - Z95 * stderr, p.value + Z95 * stderr) if stderr is not None else None
        estimates[p.name] = ParameterEstimate(
            name=p.name,
            unit=p.unit,
            value=p.value,
            stderr=stderr,
            ci95=ci,
            min=p.lower,
            max=p.upper,
            vary=p.vary,
            initial=initial.value,
            reference=p.spec.default,
            source=p.spec.source,
            description=p.spec.description,
        )
    return estimates


def _warnings(
    problem: Problem,
    out: lmfit.minimizer.MinimizerResult,
    fitted: ParameterSet,
    correlation: dict[str, dict[str, float]],
) -> list[str]:
    warnings = []
    if not out.errorbars:
        warnings.append(
            "standard errors could not be estimated (singular or ill-conditioned Jacobian): "
            "some free parameters do not change the simulated channels"
        )
    for name in fitted.free:
        p = fitted.parameter(name)
        span = p.upper - p.lower
        if (
            math.isfinite(span)
            and min(p.value - p.lower, p.upper - p.value) <= BOUND_FRACTION * span
        ):
            warnings.append(
                f"parameter '{name}' = {p.value:.6g} {p.unit} is at a bound [{p.lower:.6g}, {p.upper:.6g}]"
            )
    names = list(correlation)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            r = correlation[a][b]
            if abs(r) > CORRELATION_WARNING:
                warnings.append(
                    f"parameters '{a}' and '{b}' are correlated (r = {r:+.3f}): the data cannot "
                    "separate them well"
                )
    lo, hi = REDCHI_RANGE
    if math.isfinite(out.redchi) and not lo <= out.redchi <= hi:
        warnings.append(
            f"reduced chi-square is {out.redchi:.3g} (expected near 1): the noise estimate or the "
            "model does not match the data; standard errors are scaled by it"
        )
    return warnings


def _correlation(
    out: lmfit.minimizer.MinimizerResult, free: tuple[str, ...]
) -> dict[str, dict[str, float]]:
    if not out.errorbars:
        return {}
    table: dict[str, dict[str, float]] = {}
    for a in free:
        correl = out.params[a].correl or {}
        table[a] = {b: (1.0 if a == b else float(correl.get(b, float("nan")))) for b in free}
    return table


def _series_and_metrics(
    problem: Problem, params: ParameterSet
) -> tuple[dict[str, dict[str, ChannelSeries]], Metrics, dict[str, dict[str, NoiseSetting]]]:
    series, metrics, noise = {}, {}, {}
    for e, preds in zip(problem.experiments, problem.predictions(params), strict=True):
        series[e.session] = {
            t.channel: ChannelSeries(t.channel, t.unit, t.time, t.values, p, t.sigma)
            for t, p in zip(e.targets, preds, strict=True)
        }
        metrics[e.session] = {
            t.channel: channel_metrics(t.values, p) for t, p in zip(e.targets, preds, strict=True)
        }
        noise[e.session] = {
            t.channel: NoiseSetting(float(np.median(t.sigma)), t.unit, t.sigma_method)
            for t in e.targets
        }
    return series, metrics, noise


def _assemble(
    problem: Problem,
    out: lmfit.minimizer.MinimizerResult,
    fitted: ParameterSet,
    success: bool,
    message: str,
    wall: float,
) -> FitResult:
    correlation = _correlation(out, fitted.free)
    series, metrics, noise = _series_and_metrics(problem, fitted)
    return FitResult(
        status="converged" if success else "failed",
        message=message,
        model=problem.device.name,
        model_version=str(getattr(problem.device, "version", "")),
        method="least_squares",
        parameters=_estimates(problem, out, fitted),
        correlation=correlation,
        metrics=metrics,
        validation={},
        chisqr=float(out.chisqr),
        redchi=float(out.redchi),
        aic=float(out.aic),
        bic=float(out.bic),
        ndata=int(out.ndata),
        nvarys=int(out.nvarys),
        nfev=int(out.nfev),
        wall_s=wall,
        warnings=tuple(_warnings(problem, out, fitted, correlation)),
        inputs=(),
        versions={},
        command="",
        noise=noise,
        series=series,
        sessions={e.session: dict(e.meta) for e in problem.experiments},
    )


def _failed_result(problem: Problem, message: str, wall: float) -> FitResult:
    nan = float("nan")
    return FitResult(
        status="failed",
        message=message,
        model=problem.device.name,
        model_version=str(getattr(problem.device, "version", "")),
        method="least_squares",
        parameters=_estimates(problem, None, problem.params),
        correlation={},
        metrics={},
        validation={},
        chisqr=nan,
        redchi=nan,
        aic=nan,
        bic=nan,
        ndata=problem.ndata,
        nvarys=len(problem.params.free),
        nfev=0,
        wall_s=wall,
        warnings=(),
        inputs=(),
        versions={},
        command="",
        sessions={e.session: dict(e.meta) for e in problem.experiments},
    )
