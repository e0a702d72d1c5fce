"""FitResult -> reports.document.ReportDocument: what the report of a fit shows.

The values stay numbers in their stored units; reports formats them and converts units for
display. The method details and a session's metadata are listed as (dotted key, value) rows:
numbers stay numbers, None stays None in the method details, and anything else is its text.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Literal

import numpy as np

from calib.report_sessions import SessionExtras
from calib.result import (
    ChannelMetrics,
    ChannelSeries,
    FitResult,
    NoiseSetting,
    ParameterEstimate,
)
from calib.result_records import CleaningSummary, MethodInfo
from ingest.cleaning import ChannelReport
from reports import document as doc

#: NRMSE (RMSE over the measured range) above which a channel is worth a look: a misfit of 5 % of
#: the range is visible by eye in the overlay, whatever the noise.
NRMSE_LIMIT = 0.05

#: Reduced chi-square (mean squared residual in units of the noise that weighted the fit) above
#: which the residuals exceed the noise: 2 is an RMS residual of 1.4 sigma, more than an error of
#: a few tens of percent in the estimated noise explains; a model that fits gives about 1.
REDCHI_LIMIT = 2.0

THRESHOLDS = (
    doc.Threshold(
        metric="NRMSE",
        limit=NRMSE_LIMIT,
        unit="1",
        reason="RMSE over the measured range; 5 % of the range is a misfit visible by eye",
    ),
    doc.Threshold(
        metric="reduced χ²",
        limit=REDCHI_LIMIT,
        unit="1",
        reason="mean squared residual in units of the noise σ; a model that fits gives about 1, "
        "2 is an RMS residual of 1.4 σ, beyond what an error in the estimated noise explains",
    ),
)


def channel_redchi(series: ChannelSeries) -> float | None:
    """Mean of ((simulated - measured) / sigma)^2 over the samples with a finite, positive sigma
    (None when there is none): 1 when the residuals are the noise that weighted the fit."""
    residual = np.asarray(series.simulated, float) - np.asarray(series.measured, float)
    sigma = np.asarray(series.sigma, float)
    if sigma.shape != residual.shape:
        return None
    ok = np.isfinite(residual) & np.isfinite(sigma) & (sigma > 0)
    if not ok.any():
        return None
    return float(np.mean((residual[ok] / sigma[ok]) ** 2))


def channel_check(
    *,
    session: str,
    role: Literal["fit", "validation"],
    channel: str,
    metrics: ChannelMetrics | None,
    series: ChannelSeries | None,
    noise: NoiseSetting | None,
) -> doc.ChannelCheck:
    """One channel against NRMSE_LIMIT and REDCHI_LIMIT: "pass", "look" (a fitted session
    beyond a limit), "warn" (a held-out one: the calibration does not predict it) or "none"."""
    redchi = None if series is None else channel_redchi(series)
    nrmse = None if metrics is None else metrics.nrmse
    reasons = []
    if nrmse is not None and math.isfinite(nrmse) and nrmse > NRMSE_LIMIT:
        reasons.append(f"NRMSE {100 * nrmse:.3g} % > {100 * NRMSE_LIMIT:g} %")
    if nrmse is not None and not math.isfinite(nrmse):
        reasons.append("NRMSE is not finite")
    if redchi is not None and redchi > REDCHI_LIMIT:
        reasons.append(
            f"reduced χ² {redchi:.3g} > {REDCHI_LIMIT:g}: residuals {math.sqrt(redchi):.2g} σ RMS"
        )
    if nrmse is None and redchi is None:
        mark = "none"
    elif not reasons:
        mark = "pass"
    else:
        mark = "warn" if role == "validation" else "look"
    unit = series.unit if series is not None else None if noise is None else noise.unit
    return doc.ChannelCheck(
        session=session,
        role=role,
        channel=channel,
        unit=unit,
        rmse=None if metrics is None else metrics.rmse,
        sigma=None if noise is None else noise.sigma,
        nrmse=nrmse,
        redchi=redchi,
        n=0 if metrics is None else metrics.n,
        mark=mark,
        reasons=tuple(reasons),
    )


def agreement(result: FitResult) -> doc.Agreement:
    """Every fitted, then every held-out, session's channels against THRESHOLDS."""
    checks = []
    roles: list[tuple[str, Literal["fit", "validation"], Mapping[str, ChannelMetrics]]] = [
        (s, "fit", result.metrics.get(s, {})) for s in fitted_sessions(result)
    ] + [(s, "validation", m) for s, m in result.validation.items()]
    for session, role, metrics in roles:
        series = result.series.get(session, {})
        noise = result.noise.get(session, {})
        for channel in dict.fromkeys([*metrics, *series]):
            checks.append(
                channel_check(
                    session=session,
                    role=role,
                    channel=channel,
                    metrics=metrics.get(channel),
                    series=series.get(channel),
                    noise=noise.get(channel),
                )
            )
    return doc.Agreement(tuple(checks), THRESHOLDS)


def agreement_warnings(checks: tuple[doc.ChannelCheck, ...]) -> tuple[str, ...]:
    """A warning per held-out channel the calibration does not predict within the limits."""
    return tuple(
        f"held-out session {c.session}, {c.channel}: {'; '.join(c.reasons)}: the calibration "
        "does not predict this session within its noise"
        for c in checks
        if c.mark == "warn"
    )


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _detail_value(value: object) -> doc.DetailValue:
    """A method-details value: a number, None, a list (numbers kept, the rest as text), text."""
    if value is None or _is_number(value):
        return value  # type: ignore[return-value]
    if isinstance(value, list | tuple):
        return tuple(v if isinstance(v, int | float) else str(v) for v in value)
    return str(value)


def method_details(info: Mapping[str, Any], prefix: str = "") -> tuple[doc.Detail, ...]:
    """Nested method information as (dotted key, value) rows, in its order."""
    rows: list[doc.Detail] = []
    for key, value in info.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            rows += method_details(value, f"{name}.")
        else:
            rows.append(doc.Detail(name, _detail_value(value)))
    return tuple(rows)


def session_metadata(meta: Mapping[str, Any], prefix: str = "") -> tuple[doc.Detail, ...]:
    """A session's metadata rows: nested mappings (the geometry) as dotted keys, numbers stay
    numbers, anything else is its text."""
    rows: list[doc.Detail] = []
    for key, value in meta.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            rows += session_metadata(value, f"{name}.")
        else:
            rows.append(doc.Detail(name, value if _is_number(value) else str(value)))
    return tuple(rows)


def sampler_diagnostics(
    record: MethodInfo, units: Mapping[str, str] | None = None
) -> doc.SamplerDiagnostics | None:
    emcee = record.emcee
    if emcee is None:
        return None
    return doc.SamplerDiagnostics(
        walkers=emcee.walkers,
        acceptance_fraction=emcee.acceptance_fraction,
        kept_steps=emcee.kept_steps,
        steps_per_autocorrelation=emcee.steps_per_autocorrelation,
        long_enough=emcee.long_enough,
        autocorrelation=tuple((emcee.autocorrelation_steps or {}).items()),
        trace=tuple(
            (name, (units or {}).get(name, ""), np.asarray(walks, dtype=float))
            for name, walks in (emcee.trace or {}).items()
        ),
        trace_thin=emcee.trace_thin,
    )


def intervals_of(record: MethodInfo) -> doc.Intervals:
    """Which intervals the parameter table holds: the sampler's, profiles, or ±1.96 stderr."""
    if record.emcee is not None:
        return "posterior"
    if record.profile is not None and record.profile.intervals:
        return "profile"
    return "standard_error"


#: The method-info key under which the pipeline records when, where and from where a fit ran.
RUN_KEY = "run"

#: How each kind of 95 % interval is named under it in the parameter table.
POSTERIOR_INTERVAL = "posterior 2.5–97.5 % (emcee)"
PROFILE_INTERVAL = "profile likelihood"
STDERR_INTERVAL = "estimate ± 1.96 standard errors"


def interval_method(record: MethodInfo, p: ParameterEstimate) -> str:
    """What produced ``p``'s 95 % interval ("" for none): the sampler's percentiles, its
    profile, or the standard error (a parameter whose profile was not found)."""
    if p.ci95 is None:
        return ""
    emcee = record.emcee
    if emcee is not None and p.name in emcee.posterior:
        return POSTERIOR_INTERVAL
    profile = record.profile
    if profile is not None and p.name in profile.intervals:
        return PROFILE_INTERVAL
    return STDERR_INTERVAL


def parameter_row(p: ParameterEstimate, method: str = "") -> doc.ParameterRow:
    return doc.ParameterRow(
        interval_method=method,
        name=p.name,
        description=p.description,
        value=p.value,
        stderr=p.stderr,
        ci95=p.ci95,
        unit=p.unit,
        initial=p.initial,
        initial_origin=p.initial_origin,
        initial_source=p.initial_source,
        min=p.min,
        max=p.max,
        free=p.vary,
        reference=p.reference,
        source=p.source,
        origin=p.origin,
    )


def _series(s: ChannelSeries, flagged: tuple[np.ndarray, np.ndarray] | None) -> doc.ChannelSeries:
    return doc.ChannelSeries(
        flagged_time=None if flagged is None else flagged[0],
        flagged_values=None if flagged is None else flagged[1],
        channel=s.channel,
        unit=s.unit,
        time=s.time,
        measured=s.measured,
        simulated=s.simulated,
        sigma=s.sigma,
        clean=s.clean,
    )


def _metrics(m: ChannelMetrics | None) -> doc.ChannelMetrics | None:
    return None if m is None else doc.ChannelMetrics(rmse=m.rmse, nrmse=m.nrmse, r2=m.r2, n=m.n)


def _noise(n: NoiseSetting | None) -> doc.NoiseSetting | None:
    return None if n is None else doc.NoiseSetting(n.sigma, n.unit, n.method)


def _cleaned(r: ChannelReport) -> doc.CleanedChannel:
    return doc.CleanedChannel(
        channel=r.channel,
        unit=r.unit,
        model=r.model,
        states=r.states,
        measurement_sigma=r.measurement_sigma,
        measurement_sigma_method=r.measurement_sigma_method,
        densities=tuple(r.densities.items()),
        density_method=r.density_method,
        samples=r.samples,
        outliers=r.outliers,
        missing=r.missing,
        level_changes=r.level_changes,
        path=r.path,
    )


def session_block(
    result: FitResult,
    *,
    session: str,
    metrics: Mapping[str, ChannelMetrics],
    cleaning: CleaningSummary,
    extras: SessionExtras | None = None,
) -> doc.SessionBlock:
    """One session: its metadata, a row per channel with metrics, noise or a series (their
    union, in that order), a figure per stored series, and the cleaning stage's rows."""
    series = result.series.get(session, {})
    noise = result.noise.get(session, {})
    rows = []
    for channel in dict.fromkeys([*metrics, *series, *noise]):
        # ChannelMetrics carries no unit: take it from the stored series, else the noise setting
        stored = series.get(channel)
        setting = noise.get(channel)
        unit = stored.unit if stored is not None else None if setting is None else setting.unit
        rows.append(
            doc.ChannelRow(
                channel=channel,
                unit=unit,
                metrics=_metrics(metrics.get(channel)),
                noise=_noise(setting),
            )
        )
    cleaned = (cleaning.sessions or {}).get(session)
    extras = extras or SessionExtras(note="inputs not read for this report")
    return doc.SessionBlock(
        name=session,
        metadata=session_metadata(result.sessions.get(session, {})),
        channels=tuple(rows),
        series=tuple(_series(s, extras.flagged.get(s.channel)) for s in series.values()),
        cleaning=() if cleaned is None else tuple(_cleaned(r) for r in cleaned.channels.values()),
        inputs=extras.inputs,
        inputs_note=extras.note,
        videos=extras.videos,
    )


def fitted_sessions(result: FitResult) -> list[str]:
    """Sessions with fit metrics first, then any other session the result describes that was
    not held out for validation."""
    known = [*result.metrics, *result.sessions, *result.series, *result.noise]
    return [s for s in dict.fromkeys(known) if s in result.metrics or s not in result.validation]


def sensitivity(result: FitResult, cleaning: CleaningSummary) -> doc.Sensitivity:
    """The free parameters' values in each cleaning refit (none without refits)."""
    runs = cleaning.sensitivity or {}
    if not runs:
        return doc.Sensitivity()
    rows = tuple(
        doc.SensitivityRow(
            name=name,
            unit=p.unit,
            value=p.value,
            stderr=p.stderr,
            refits=tuple(values.get(name) for values in runs.values()),
        )
        for name, p in result.parameters.items()
        if p.vary
    )
    return doc.Sensitivity(tuple(runs), rows)


def profiles(result: FitResult, record: MethodInfo) -> doc.Profiles | None:
    """The profile curves of a --profile-ci fit (None: none kept), each with the parameter's
    estimate, standard error and profile interval."""
    profile = record.profile
    if profile is None or profile.curves is None or not profile.curves.curves:
        return None
    kept = profile.curves
    curves = []
    for name, curve in kept.curves.items():
        p = result.parameters.get(name)
        interval = profile.intervals.get(name)
        curves.append(
            doc.ProfileCurve(
                name=name,
                unit="" if p is None else p.unit,
                values=np.asarray(curve.values, dtype=float),
                delta_chisqr=np.asarray(curve.delta_chisqr, dtype=float),
                estimate=curve.values[int(np.argmin(curve.delta_chisqr))] if p is None else p.value,
                stderr=None if p is None else p.stderr,
                interval=None if interval is None else (float(interval[0]), float(interval[1])),
            )
        )
    return doc.Profiles(
        method=kept.method, level=kept.level, threshold=kept.threshold, curves=tuple(curves)
    )


#: Method-info keys the details table leaves out: the figures show them.
FIGURE_KEYS = ("profile_ci95_curves",)


def _listed_method_info(record: MethodInfo) -> dict[str, Any]:
    """The method information the details table lists: without the run (the provenance shows
    it), the emcee chain and the profile curves (the figures show them)."""
    info = {k: v for k, v in record.to_dict().items() if k != RUN_KEY and k not in FIGURE_KEYS}
    if "emcee" in info:
        info["emcee"] = {k: v for k, v in info["emcee"].items() if k != "trace"}
    return info


def report_document(
    result: FitResult,
    *,
    index_href: str | None = None,
    extras: Mapping[str, SessionExtras] | None = None,
) -> doc.ReportDocument:
    """What the report of ``result`` shows (a failed fit too); ``extras`` are the inputs and
    flagged samples read from the session folders (calib.report_sessions), by session."""
    extras = extras or {}
    record = result.method_record
    cleaning = result.cleaning_record
    checks = agreement(result)
    return doc.ReportDocument(
        model=result.model,
        model_version=result.model_version,
        method=result.method,
        verdict=doc.Verdict(
            result.status,
            result.message,
            sampler_diagnostics(record, {n: p.unit for n, p in result.parameters.items()}),
        ),
        intervals=intervals_of(record),
        warnings=tuple(result.warnings) + agreement_warnings(checks.checks),
        parameters=tuple(
            parameter_row(p, interval_method(record, p)) for p in result.parameters.values()
        ),
        statistics=doc.FitStatistics(
            chisqr=result.chisqr,
            redchi=result.redchi,
            aic=result.aic,
            bic=result.bic,
            ndata=result.ndata,
            nvarys=result.nvarys,
            nfev=result.nfev,
            wall_s=result.wall_s,
        ),
        method_details=method_details(_listed_method_info(record)),
        cleaning_enabled=cleaning.enabled,
        sensitivity=sensitivity(result, cleaning),
        sessions=tuple(
            session_block(
                result,
                session=s,
                metrics=result.metrics.get(s, {}),
                cleaning=cleaning,
                extras=extras.get(s),
            )
            for s in fitted_sessions(result)
        ),
        validation=tuple(
            session_block(result, session=s, metrics=m, cleaning=cleaning, extras=extras.get(s))
            for s, m in result.validation.items()
        ),
        correlation=result.correlation,
        provenance=doc.Provenance(
            tuple(doc.InputFile(i.path, i.sha256) for i in result.inputs),
            tuple(result.versions.items()),
            result.command,
            tuple((str(k), str(v)) for k, v in (record.extra.get(RUN_KEY) or {}).items()),
        ),
        agreement=checks,
        index_href=index_href,
        profiles=profiles(result, record),
    )
