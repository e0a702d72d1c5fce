"""Turn an lmfit result into a FitResult: estimates, correlations, warnings, series, metrics."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from calib.identifiability import (
    bound_warnings,
    correlation_matrix,
    correlation_warnings,
    redchi_warning,
)
from calib.identification import Identification
from calib.metrics import channel_metrics
from calib.parameter_map import ParameterMap
from calib.problem import Problem
from calib.result import ChannelSeries, FitResult, Metrics, NoiseSetting, ParameterEstimate
from models.parameters import ParameterSet

Z95 = 1.959963984540054  # two-sided 95 % quantile of the normal distribution


def _estimate(
    name: str,
    *,
    unit: str,
    value: float,
    stderr: float | None,
    lower: float,
    upper: float,
    vary: bool,
    initial: float,
    reference: float,
    source: str,
    description: str,
    origin: str,
    initial_origin: str,
    initial_source: str,
    ci: tuple[float, float] | None = None,
) -> ParameterEstimate:
    if ci is None and stderr is not None:
        ci = (value - Z95 * stderr, value + Z95 * stderr)
    return ParameterEstimate(
        name=name,
        unit=unit,
        value=value,
        stderr=stderr,
        ci95=ci,
        min=lower,
        max=upper,
        vary=vary,
        initial=initial,
        reference=reference,
        source=source,
        description=description,
        origin=origin,
        initial_origin=initial_origin,
        initial_source=initial_source,
    )


def _estimates(
    problem: Problem,
    *,
    fitted: ParameterSet,
    per_session: list[dict[str, float]],
    stderr: dict[str, float],
    intervals: dict[str, tuple[float, float]],
    medians: dict[str, float],
) -> dict[str, ParameterEstimate]:
    """One row per parameter; ``medians`` (a sampler's posterior) replace the optimum's values."""
    rows: dict[str, ParameterEstimate] = {}
    for p in fitted.entries:
        initial = problem.params.parameter(p.name)
        rows[p.name] = _estimate(
            p.name,
            unit=p.unit,
            value=medians.get(p.name, p.value),
            stderr=stderr.get(p.name) if p.vary else None,
            lower=p.lower,
            upper=p.upper,
            vary=p.vary,
            initial=initial.value,
            reference=p.spec.default,
            source=p.spec.source,
            description=p.spec.description,
            origin=p.origin,
            initial_origin=initial.origin,
            initial_source=initial.source,
            ci=intervals.get(p.name),
        )
    starts = problem.initial_nuisances()
    for i, e in enumerate(problem.experiments):
        for n in problem.session_nuisances()[i]:
            name = f"{n.name}[{e.session}]"
            start = starts[i][n.name]
            value = per_session[i][n.name] if per_session else start
            origin = "fitted" if per_session else "default"
            rows[name] = _estimate(
                name,
                unit=n.unit,
                value=medians.get(name, value),
                stderr=stderr.get(name),
                lower=n.lower,
                upper=n.upper,
                vary=True,
                initial=start,
                reference=start,
                source="session manifest (per-session parameter)",
                description=f"per-session {n.name} of {e.session}",
                origin=origin,
                initial_origin="default",
                initial_source="the session's manifest (offsets start at zero)",
                ci=intervals.get(name),
            )
    return rows


def series_and_metrics(
    problem: Problem, params: ParameterSet, per_session: list[dict[str, float]] | None
) -> tuple[dict[str, dict[str, ChannelSeries]], Metrics, dict[str, dict[str, NoiseSetting]]]:
    """Measured vs predicted per experiment and channel, their metrics and the noise used."""
    series, metrics, noise = {}, {}, {}
    for e, preds in zip(problem.experiments, problem.predictions(params, per_session), strict=True):
        series[e.session] = {
            t.channel: ChannelSeries(
                channel=t.channel,
                unit=t.unit,
                time=t.time,
                measured=t.values,
                simulated=p,
                sigma=t.sigma,
                clean=t.clean,
            )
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


def _uncertainty(
    out: Any, pmap: ParameterMap
) -> tuple[dict[str, float], dict[str, dict[str, float]]]:
    """Standard errors and correlations of the reported parameters (empty without a covariance)."""
    if not out.errorbars or out.covar is None:
        return {}, {}
    names = [r.name for r in pmap.reported()]
    x = {n: float(out.params[n].value) for n in out.var_names}
    cov = pmap.covariance(out.var_names, out.covar, x)
    stderr = {n: float(math.sqrt(c)) for n, c in zip(names, np.diag(cov), strict=True) if c >= 0}
    return stderr, correlation_matrix(names, cov)


def _intervals(
    info: dict[str, Any],
) -> tuple[dict[str, tuple[float, float]], dict[str, float], dict[str, float]]:
    """Intervals, standard errors and values that replace the optimum's where a method gave them
    (profile intervals; a sampler's posterior interval, sigma and median)."""
    intervals = {k: (v[0], v[1]) for k, v in info.get("profile_ci95", {}).items()}
    sigmas, medians = {}, {}
    for name, post in info.get("emcee", {}).get("posterior", {}).items():
        intervals[name] = (post["ci95"][0], post["ci95"][1])
        sigmas[name] = post["sigma68"]
        medians[name] = post["median"]
    return intervals, sigmas, medians


# below this R^2 on every channel the model explains none of the measured variation (a flat
# prediction at the mean gives 0 up to rounding, which may be either side of 0)
NOTHING_EXPLAINED_R2 = 1e-3


def _nothing_reproduced(metrics: Metrics) -> bool:
    """True when every fitted channel has R^2 below NOTHING_EXPLAINED_R2."""
    r2 = [m.r2 for channels in metrics.values() for m in channels.values()]
    finite = [r for r in r2 if math.isfinite(r)]
    return bool(finite) and all(r < NOTHING_EXPLAINED_R2 for r in finite)


def sampler_warnings(info: dict[str, Any]) -> list[str]:
    """The sampler's own diagnostics as warnings: chain length against autocorrelation."""
    emcee = info.get("emcee")
    if not emcee:
        return []
    ratio = emcee.get("steps_per_autocorrelation")
    if emcee.get("long_enough"):
        return []
    kept = emcee["steps"] - emcee["burn"]
    told = "unknown" if ratio is None else f"{ratio:.1f}"
    return [
        f"emcee: the chain kept {kept} steps per walker, {told} autocorrelation times (emcee "
        "asks for at least 50): the posterior intervals are not converged; run more "
        "--emcee-steps"
    ]


def assemble_result(
    problem: Problem,
    *,
    out: Any,
    pmap: ParameterMap,
    fitted: ParameterSet,
    per_session: list[dict[str, float]],
    status: str,
    message: str,
    wall: float,
    method: str,
    nfev: int,
    info: dict[str, Any],
    validation: Problem | None,
    identified: Identification,
) -> FitResult:
    """The FitResult of a completed minimisation (converged, failed or not identified)."""
    stderr, correlation = _uncertainty(out, pmap) if identified.ok else ({}, {})
    intervals, sigmas, medians = _intervals(info)
    stderr |= sigmas
    estimates = _estimates(
        problem,
        fitted=fitted,
        per_session=per_session,
        stderr=stderr,
        intervals=intervals,
        medians=medians,
    )
    warnings = []
    if not identified.ok:
        warnings.append(identified.message)
    elif not out.errorbars:
        warnings.append(
            "standard errors could not be estimated (singular or ill-conditioned Jacobian): "
            "some free parameters do not change the simulated channels"
        )
    if "failed_evaluations" in info:
        failed = info["failed_evaluations"]
        warnings.append(
            f"the model could not be evaluated at {failed['count']} trial point(s), which the "
            f"optimiser stepped back from; the first: {failed['first']}"
        )
    free = [e for e in estimates.values() if e.vary]
    warnings += bound_warnings([(e.name, e.value, e.min, e.max, e.unit) for e in free])
    warnings += correlation_warnings(correlation, stderr, {e.name: e.value for e in free})
    warnings += redchi_warning(float(out.redchi))
    warnings += sampler_warnings(info)
    series, metrics, noise = series_and_metrics(problem, fitted, per_session)
    if status == "converged" and _nothing_reproduced(metrics):
        status = "failed"
        message = (
            f"the fitted model reproduces none of the measured variation (R^2 < "
            f"{NOTHING_EXPLAINED_R2:g} on every channel): check the model, the free parameters "
            "and the starting values"
        )
    sessions = {e.session: dict(e.meta) | {"role": "fit"} for e in problem.experiments}
    validation_metrics = {}
    if validation is not None:
        v_series, validation_metrics, v_noise = series_and_metrics(validation, fitted, None)
        series |= v_series
        noise |= v_noise
        sessions |= {
            e.session: dict(e.meta) | {"role": "validation"} for e in validation.experiments
        }
    info = info | {"identification": identified.to_dict()}
    return FitResult(
        status=status,
        message=message,
        model=problem.device.name,
        model_version=problem.device.version,
        method=method,
        parameters=estimates,
        correlation=correlation,
        metrics=metrics,
        validation=validation_metrics,
        chisqr=float(out.chisqr),
        redchi=float(out.redchi),
        aic=float(out.aic),
        bic=float(out.bic),
        ndata=int(out.ndata),
        nvarys=int(out.nvarys),
        nfev=nfev,
        wall_s=wall,
        warnings=tuple(warnings),
        inputs=(),
        versions={},
        command="",
        noise=noise,
        series=series,
        sessions=sessions,
        method_info=info,
    )


def failed_result(
    problem: Problem,
    *,
    message: str,
    wall: float,
    method: str,
    nfev: int,
    info: dict[str, Any] | None = None,
) -> FitResult:
    """The FitResult of a fit that stopped on a model error: the starting values, no statistics."""
    nan = float("nan")
    return FitResult(
        status="failed",
        message=message,
        model=problem.device.name,
        model_version=problem.device.version,
        method=method,
        parameters=_estimates(
            problem, fitted=problem.params, per_session=[], stderr={}, intervals={}, medians={}
        ),
        correlation={},
        metrics={},
        validation={},
        chisqr=nan,
        redchi=nan,
        aic=nan,
        bic=nan,
        ndata=problem.ndata,
        nvarys=len(problem.params.free),
        nfev=nfev,
        wall_s=wall,
        warnings=(),
        inputs=(),
        versions={},
        command="",
        sessions={e.session: dict(e.meta) | {"role": "fit"} for e in problem.experiments},
        method_info=dict(info or {}),
    )
