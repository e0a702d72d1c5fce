"""FitResult -> reports.document.ReportDocument: what the report of a fit shows.

The values stay numbers in their stored units; reports formats them and converts units for
display. The method details and a session's metadata are listed as (dotted key, value) rows:
numbers stay numbers, None stays None in the method details, and anything else is its text.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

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


def session_metadata(meta: Mapping[str, Any]) -> tuple[doc.Detail, ...]:
    """A session's metadata rows: numbers stay numbers, anything else is its text."""
    return tuple(
        doc.Detail(str(key), value if _is_number(value) else str(value))
        for key, value in meta.items()
    )


def sampler_diagnostics(record: MethodInfo) -> doc.SamplerDiagnostics | None:
    emcee = record.emcee
    if emcee is None:
        return None
    return doc.SamplerDiagnostics(
        walkers=emcee.walkers,
        acceptance_fraction=emcee.acceptance_fraction,
        kept_steps=emcee.kept_steps,
        steps_per_autocorrelation=emcee.steps_per_autocorrelation,
        long_enough=emcee.long_enough,
    )


def intervals_of(record: MethodInfo) -> doc.Intervals:
    """Which intervals the parameter table holds: the sampler's, profiles, or ±1.96 stderr."""
    if record.emcee is not None:
        return "posterior"
    if record.profile is not None and record.profile.intervals:
        return "profile"
    return "standard_error"


def parameter_row(p: ParameterEstimate) -> doc.ParameterRow:
    return doc.ParameterRow(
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


def _series(s: ChannelSeries) -> doc.ChannelSeries:
    return doc.ChannelSeries(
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
    return doc.SessionBlock(
        name=session,
        metadata=session_metadata(result.sessions.get(session, {})),
        channels=tuple(rows),
        series=tuple(_series(s) for s in series.values()),
        cleaning=() if cleaned is None else tuple(_cleaned(r) for r in cleaned.channels.values()),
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


def report_document(result: FitResult) -> doc.ReportDocument:
    """What the report of ``result`` shows (a failed fit too)."""
    record = result.method_record
    cleaning = result.cleaning_record
    return doc.ReportDocument(
        model=result.model,
        model_version=result.model_version,
        method=result.method,
        verdict=doc.Verdict(result.status, result.message, sampler_diagnostics(record)),
        intervals=intervals_of(record),
        warnings=tuple(result.warnings),
        parameters=tuple(parameter_row(p) for p in result.parameters.values()),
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
        method_details=method_details(record.to_dict()),
        cleaning_enabled=cleaning.enabled,
        sensitivity=sensitivity(result, cleaning),
        sessions=tuple(
            session_block(result, session=s, metrics=result.metrics.get(s, {}), cleaning=cleaning)
            for s in fitted_sessions(result)
        ),
        validation=tuple(
            session_block(result, session=s, metrics=m, cleaning=cleaning)
            for s, m in result.validation.items()
        ),
        correlation=result.correlation,
        provenance=doc.Provenance(
            tuple(doc.InputFile(i.path, i.sha256) for i in result.inputs),
            tuple(result.versions.items()),
            result.command,
        ),
    )
