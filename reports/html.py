"""Self-contained HTML pages: the validation report of one fit, and the index of a batch.

Python turns a ReportDocument (reports.document) into rows of already formatted strings; the
jinja2 templates in ``reports/templates`` only lay them out (autoescaped). Figures are inlined as
SVG, and the pages reference no external CSS, script, font or image, so a report can be mailed or
archived alone. Rendering returns the page as a string; the caller writes it.
"""

from __future__ import annotations

import base64
import dataclasses
import functools
import math
import statistics
from collections.abc import Sequence
from typing import Any

import jinja2
from markupsafe import Markup

from reports.document import (
    Agreement,
    ChannelCheck,
    ChannelRow,
    CleanedChannel,
    Detail,
    DetailValue,
    FitStatistics,
    IndexEntry,
    Intervals,
    ParameterRow,
    ReportDocument,
    Sensitivity,
    SessionBlock,
    Verdict,
    VideoView,
)
from reports.figures import (
    figure_across_sessions,
    figure_corner,
    figure_correlation,
    figure_hysteresis,
    figure_profiles,
    figure_session,
    figure_to_svg,
    figure_traces,
)
from reports.units import display_unit, pretty_unit

MISSING = "—"

#: Off-diagonal correlations at or above this magnitude are highlighted: such pairs are hard to
#: tell apart from the data (lmfit's report flags 0.1 and up; we only mark the worrying ones).
STRONG_CORRELATION = 0.9


def format_value(x: float | int | None, digits: int = 4) -> str:
    """Format a number for a table: ``digits`` significant digits, "—" for None.

    Integers are written in full; NaN is "nan" and infinities "∞" / "-∞" (unbounded limits).
    """
    if x is None:
        return MISSING
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, int):
        return str(x)
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "∞" if x > 0 else "-∞"
    return f"{x:.{digits}g}"


def format_interval(interval: tuple[float, float] | None) -> str:
    """Format a (low, high) interval as ``[low, high]``, "—" for None."""
    if interval is None:
        return MISSING
    return f"[{format_value(interval[0])}, {format_value(interval[1])}]"


def format_detail(value: DetailValue) -> str:
    """A listed value: numbers formatted, a list as ``[a, b]``, None as "—", text as it is."""
    if value is None:
        return MISSING
    if isinstance(value, tuple):
        return "[" + ", ".join(format_detail(v) for v in value) + "]"
    if isinstance(value, int | float):
        return format_value(value)
    return value


@functools.cache
def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.PackageLoader("reports", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )


def _origin_text(origin: str, detail: str) -> str:
    """Where a value came from, e.g. "data start: tangent method (s1, s2)" or "default"."""
    return origin if origin == "default" or not detail else f"{origin}: {detail}"


def _parameter_row(p: ParameterRow) -> dict[str, str | bool]:
    return {
        "name": p.name,
        "description": p.description or MISSING,
        "value": format_value(p.value),
        "stderr": format_value(p.stderr),
        "ci95": format_interval(p.ci95),
        "interval_method": p.interval_method,
        "unit": pretty_unit(p.unit),
        "initial": format_value(p.initial),
        "min": format_value(p.min),
        "max": format_value(p.max),
        "bounds": f"[{format_value(p.min)}, {format_value(p.max)}]",
        "vary": "free" if p.free else "fixed",
        "free": p.free,
        "reference": format_value(p.reference),
        "source": p.source or MISSING,
        "initial_origin": _origin_text(p.initial_origin, p.initial_source),
        "origin": _origin_text(p.origin, p.initial_source if p.origin != "default" else ""),
    }


def _banner(verdict: Verdict) -> dict[str, str]:
    """The verdict at the top of the report: its kind (a CSS class), title and message."""
    if verdict.status == "failed":
        return {
            "kind": "failed",
            "title": "FIT FAILED: the values below are not a valid calibration",
            "message": verdict.message,
        }
    if verdict.status == "not_identified":
        return {
            "kind": "failed",
            "title": "NOT IDENTIFIED: the data do not determine the "
            "free parameters; the values below are not a calibration",
            "message": verdict.message,
        }
    sampler = verdict.sampler
    if sampler is not None:
        parts = [
            f"emcee, {sampler.walkers} walkers",
            f"acceptance fraction {sampler.acceptance_fraction:.2f}",
            f"{sampler.kept_steps} kept steps per walker",
        ]
        if sampler.steps_per_autocorrelation is not None:
            parts.append(f"{sampler.steps_per_autocorrelation:.1f} autocorrelation times")
        parts.append(
            "long enough (emcee asks for 50 autocorrelation times)"
            if sampler.long_enough
            else "chain length not shown to be enough (emcee asks for 50 autocorrelation times)"
        )
        return {
            "kind": "converged" if sampler.long_enough else "warning",
            "title": "Posterior sampled"
            if sampler.long_enough
            else "Posterior sampled, chain too short",
            "message": "; ".join(parts) + "; values are posterior medians",
        }
    return {"kind": "converged", "title": "Fit converged", "message": verdict.message}


def _posterior_figures(verdict: Verdict) -> list[Markup]:
    """The emcee chains and the corner plot, when the result kept the chain."""
    sampler = verdict.sampler
    if sampler is None or not sampler.trace:
        return []
    figures = [figure_traces(sampler.trace, sampler.trace_thin), figure_corner(sampler.trace)]
    return [Markup(figure_to_svg(f)) for f in figures if f is not None]


def _profiles(document: ReportDocument) -> dict[str, Any] | None:
    """The profile figure of a --profile-ci fit and its caption's method and threshold."""
    profiles = document.profiles
    if profiles is None:
        return None
    figure = figure_profiles(profiles)
    if figure is None:
        return None
    return {
        "svg": Markup(figure_to_svg(figure)),
        "method": profiles.method,
        "level": format_value(100 * profiles.level),
        "threshold": format_value(profiles.threshold, 4),
        "names": ", ".join(c.name for c in profiles.curves),
    }


def autocorrelation_rows(verdict: Verdict) -> list[tuple[str, str, str]]:
    """(parameter, autocorrelation time [steps], kept steps per autocorrelation time) of an
    emcee fit; emcee asks for at least 50 of the latter."""
    sampler = verdict.sampler
    if sampler is None:
        return []
    return [
        (
            name,
            MISSING if tau is None else format_value(tau, 3),
            MISSING if not tau else format_value(sampler.kept_steps / tau, 3),
        )
        for name, tau in sampler.autocorrelation
    ]


def interval_caption(intervals: Intervals) -> str:
    """What the value and interval columns mean for the method that produced them."""
    if intervals == "posterior":
        return (
            "posterior median, standard error from the 16-84 % percentiles and the 2.5-97.5 % "
            "percentile interval of the emcee chain"
        )
    if intervals == "profile":
        return (
            "least-squares estimate with its standard error and the 95 % profile-likelihood "
            "interval (estimate ± 1.96 standard errors where no profile was found)"
        )
    return "least-squares estimate with its standard error and 95 % interval (estimate ± 1.96 standard errors)"


#: How each mark of the verdict block reads (its CSS class is the mark itself).
MARK_TEXT = {"pass": "✓ pass", "look": "⚠ look at this", "warn": "✗ warning", "none": "—"}


def _check_row(c: ChannelCheck) -> dict[str, Any]:
    unit = MISSING if c.unit is None else display_unit(c.unit)[0]
    return {
        "session": c.session,
        "anchor": f"{'fit' if c.role == 'fit' else 'validation'}-{c.session}",
        "role": "fit" if c.role == "fit" else "held out",
        "channel": c.channel,
        "unit": unit,
        "rmse": MISSING if c.rmse is None else _scaled(c.rmse, c.unit),
        "sigma": MISSING if c.sigma is None else _scaled(c.sigma, c.unit),
        "nrmse": MISSING if c.nrmse is None else format_value(100.0 * c.nrmse, 3),
        "redchi": MISSING if c.redchi is None else format_value(c.redchi, 3),
        "mark": c.mark,
        "mark_text": MARK_TEXT[c.mark],
        "reasons": "; ".join(c.reasons),
    }


def _headline(agreement: Agreement) -> dict[str, str]:
    """The verdict's first line: all within the limits, which channels to look at, or which
    held-out sessions the calibration does not predict (its kind is a CSS class)."""
    checks = agreement.checks
    judged = [c for c in checks if c.mark != "none"]
    warned = [c for c in checks if c.mark == "warn"]
    looked = [c for c in checks if c.mark == "look"]
    names = lambda cs: ", ".join(f"{c.session} {c.channel}" for c in cs)  # noqa: E731
    if not judged:
        return {"kind": "warning", "text": "No channel could be judged: no metrics were stored."}
    if warned:
        return {
            "kind": "failed",
            "text": "Held-out data not predicted within the noise: " + names(warned),
        }
    if looked:
        return {"kind": "warning", "text": "Look at: " + names(looked)}
    fit = len({c.session for c in judged if c.role == "fit"})
    held = len({c.session for c in judged if c.role == "validation"})
    sessions = f"{fit} fitted" + (f" and {held} held-out" if held else "")
    return {
        "kind": "converged",
        "text": f"The model reproduces the measurements: all {len(judged)} channels of "
        f"{sessions} session{'s' if fit + held != 1 else ''} within the limits below",
    }


def _agreement(agreement: Agreement) -> dict[str, Any]:
    return {
        "headline": _headline(agreement),
        "fit": [_check_row(c) for c in agreement.checks if c.role == "fit"],
        "validation": [_check_row(c) for c in agreement.checks if c.role == "validation"],
        "thresholds": [
            {
                "metric": t.metric,
                "limit": f"{format_value(100 * t.limit)} %"
                if t.metric == "NRMSE"
                else format_value(t.limit),
                "reason": t.reason,
            }
            for t in agreement.thresholds
        ],
    }


def _statistics(s: FitStatistics) -> list[tuple[str, str, str]]:
    return [
        ("chi-square", format_value(s.chisqr), "1"),
        ("reduced chi-square", format_value(s.redchi), "1"),
        ("AIC", format_value(s.aic), "1"),
        ("BIC", format_value(s.bic), "1"),
        ("data points (ndata)", format_value(s.ndata), ""),
        ("free parameters (nvarys)", format_value(s.nvarys), ""),
        ("model evaluations (nfev)", format_value(s.nfev), ""),
        ("wall time", format_value(s.wall_s), "s"),
    ]


def _details(details: Sequence[Detail]) -> list[tuple[str, str]]:
    return [(d.key, format_detail(d.value)) for d in details]


def _scaled(x: float, unit: str | None) -> str:
    return format_value(x * display_unit(unit)[1] if unit is not None else x)


def _channel_row(row: ChannelRow) -> dict[str, str]:
    unit, metric, noise = row.unit, row.metrics, row.noise
    return {
        "channel": row.channel,
        "unit": MISSING if unit is None else display_unit(unit)[0],
        "rmse": MISSING if metric is None else _scaled(metric.rmse, unit),
        "nrmse": MISSING if metric is None else format_value(100.0 * metric.nrmse, 3),
        "r2": MISSING if metric is None else format_value(metric.r2),
        "n": MISSING if metric is None else format_value(metric.n),
        "sigma": MISSING if noise is None else _scaled(noise.sigma, noise.unit),
        "sigma_unit": MISSING if noise is None else display_unit(noise.unit)[0],
        "noise_method": MISSING if noise is None else noise.method,
    }


def _session_block(session: SessionBlock) -> dict[str, Any]:
    """Everything one session shows: metadata, a metrics row and a figure per channel."""
    figures = []
    if session.series:
        fig = figure_session(session.series, session.inputs, f"{session.name}: inputs and fit")
        figures.append({"kind": "session", "svg": Markup(figure_to_svg(fig))})
    hysteresis = figure_hysteresis(session.series, f"{session.name}: against temperature")
    if hysteresis is not None:
        figures.append({"kind": "hysteresis", "svg": Markup(figure_to_svg(hysteresis))})
    return {
        "name": session.name,
        "metadata": _details(session.metadata),
        "channels": [_channel_row(c) for c in session.channels],
        "figures": figures,
        "inputs_note": session.inputs_note,
        "has_inputs": bool(session.inputs),
        "flag_counts": {
            s.channel: (None if s.flagged_time is None else int(s.flagged_time.size))
            for s in session.series
        },
        "cleaning": [_cleaning_row(c) for c in session.cleaning],
        "videos": [_video(v) for v in session.videos],
    }


def _video(view: VideoView) -> dict[str, Any]:
    """A video sensor: its counts line and its overlay frames as data URIs (the page stays
    self-contained), each with its frame index, time and tracked angle."""
    frames = [
        {
            "src": f"data:{f.mime};base64,{base64.b64encode(f.image).decode('ascii')}",
            "width": f.width,
            "height": f.height,
            "caption": f"frame {f.index} · t = {format_value(f.time, 4)} s · angle "
            f"{MISSING if not math.isfinite(f.angle) else f'{math.degrees(f.angle):.2f}'} deg",
        }
        for f in view.frames
    ]
    return {
        "sensor": view.sensor,
        "file": view.file.replace("\\", "/").rsplit("/", 1)[-1],
        "path": view.file,
        "counts": view.counts,
        "fraction": MISSING
        if view.fraction_tracked is None
        else format_value(100 * view.fraction_tracked, 3),
        "frames": frames,
        "note": view.note,
    }


def _cleaning_row(c: CleanedChannel) -> dict[str, str]:
    """One channel the Kalman stage cleaned: model, noise settings, flag counts."""
    unit, factor = display_unit(c.unit)
    densities = ", ".join(f"{k} {format_value(v)}" for k, v in c.densities)
    return {
        "channel": c.channel,
        "model": f"{c.model} ({', '.join(c.states)})",
        "sigma": format_value(factor * c.measurement_sigma),
        "unit": pretty_unit(unit),
        "sigma_method": c.measurement_sigma_method,
        "densities": densities,
        "density_method": c.density_method,
        "outliers": format_value(c.outliers),
        "missing": format_value(c.missing),
        "level_changes": format_value(c.level_changes),
        "samples": format_value(c.samples),
        "path": c.path,
    }


def informative_runs(sensitivity: Sensitivity) -> tuple[Sensitivity, str]:
    """``sensitivity`` without the refits that gave every free parameter its fitted value
    exactly (older results kept such process-noise refits), and a note naming them."""
    same = [
        k
        for k, label in enumerate(sensitivity.runs)
        if sensitivity.rows and all(p.refits[k] == p.value for p in sensitivity.rows)
    ]
    if not same:
        return sensitivity, ""
    keep = [k for k in range(len(sensitivity.runs)) if k not in same]
    rows = tuple(
        dataclasses.replace(p, refits=tuple(p.refits[k] for k in keep)) for p in sensitivity.rows
    )
    names = ", ".join(sensitivity.runs[k] for k in same)
    note = f"{names}: the same values as the main fit, to the last digit (not shown)"
    return Sensitivity(tuple(sensitivity.runs[k] for k in keep), rows if keep else ()), note


def _sensitivity(sensitivity: Sensitivity) -> list[dict[str, Any]]:
    """Fitted values with the cleaning off, and with its process noise halved and doubled."""
    rows = []
    for p in sensitivity.rows:
        cells = []
        for value in p.refits:
            shift = (
                "" if value is None or not p.stderr else f" ({(value - p.value) / p.stderr:+.2f} σ)"
            )
            cells.append(format_value(value) + shift)
        rows.append(
            {
                "name": p.name,
                "unit": pretty_unit(p.unit),
                "value": format_value(p.value),
                "runs": cells,
            }
        )
    return rows


def _correlation(document: ReportDocument) -> dict[str, Any]:
    correlation = document.correlation
    names = list(correlation)
    rows = []
    for a in names:
        cells = []
        for b in names:
            r = correlation[a].get(b)
            strong = r is not None and a != b and abs(r) >= STRONG_CORRELATION
            cells.append((MISSING if r is None else f"{r:.3f}", strong))
        rows.append((a, cells))
    figure = figure_correlation(correlation)
    svg = None if figure is None else Markup(figure_to_svg(figure))
    return {"names": names, "rows": rows, "svg": svg, "strong": STRONG_CORRELATION}


def render_report(document: ReportDocument) -> str:
    """Render the validation report of one fit as one self-contained HTML page.

    Parameters
    ----------
    document : what the report shows; a failed fit is rendered too, under a red banner.

    Returns
    -------
    str
        The HTML document, with every figure inlined as SVG.
    """
    template = _environment().get_template("report.html")
    provenance = document.provenance
    fitted = ", ".join(s.name for s in document.sessions)
    held = ", ".join(s.name for s in document.validation)
    shown, same_note = informative_runs(document.sensitivity)
    return template.render(
        title=(fitted or document.model) + (f" · held out: {held}" if held else ""),
        agreement=_agreement(document.agreement),
        index_href=document.index_href,
        banner=_banner(document.verdict),
        interval_caption=interval_caption(document.intervals),
        status=document.verdict.status,
        model=document.model,
        model_version=document.model_version,
        method=document.method,
        warnings=list(document.warnings),
        parameters=[_parameter_row(p) for p in document.parameters],
        statistics=_statistics(document.statistics),
        method_details=_details(document.method_details),
        autocorrelation=autocorrelation_rows(document.verdict),
        posterior_figures=_posterior_figures(document.verdict),
        profiles=_profiles(document),
        sensitivity=_sensitivity(shown),
        sensitivity_runs=list(shown.runs),
        sensitivity_same=same_note,
        cleaning_enabled=document.cleaning_enabled,
        sessions=[_session_block(s) for s in document.sessions],
        validation=[_session_block(s) for s in document.validation],
        correlation=_correlation(document),
        inputs=[(i.path, i.sha256) for i in provenance.inputs],
        versions=sorted(provenance.versions),
        command=provenance.command,
        run=list(provenance.run),
    )


def _index_verdict(e: IndexEntry) -> dict[str, Any]:
    """A session's verdict on the index: the worst mark over its channels, and per channel
    "name NRMSE % · χ²"."""
    order = ("warn", "look", "pass", "none")
    marks = [c.mark for c in e.channels]
    worst = min(marks, key=order.index) if marks else "none"
    return {
        "mark": worst,
        "mark_text": MARK_TEXT[worst],
        "channels": [
            f"{c.channel} {MISSING if c.nrmse is None else format_value(100 * c.nrmse, 2)} %"
            + ("" if c.redchi is None else f" · χ² {format_value(c.redchi, 3)}")
            for c in e.channels
        ],
    }


def render_index(entries: Sequence[IndexEntry]) -> str:
    """Render the index page of a batch: one row per session with its status, verdict per
    channel (NRMSE, reduced χ²) and link, the fitted parameters, and a figure of each across
    the sessions."""
    rows = [
        {
            "session": e.session,
            "label": e.label if e.label != e.session else "",
            "model": e.model,
            "status": e.status,
            "failed": e.status != "converged",
            "skipped": e.skipped,
            "href": e.report_href,
            "redchi": format_value(e.redchi),
            "summary": e.summary,
            "message": e.message if e.status != "converged" and e.message != e.summary else "",
            "verdict": _index_verdict(e),
        }
        for e in entries
    ]
    failed = sum(row["failed"] for row in rows)
    columns, table, spread = _parameter_table(entries)
    figure = _across_figure(entries)
    return (
        _environment()
        .get_template("index.html")
        .render(
            rows=rows,
            failed=failed,
            columns=columns,
            parameter_rows=table,
            spread=spread,
            figure=figure,
        )
    )


def _across_figure(entries: Sequence[IndexEntry]) -> Markup | None:
    """The figure of each free parameter across the sessions (None: fewer than two)."""
    keys = list(dict.fromkeys((v.name, v.unit) for e in entries for v in e.fitted))
    parameters = []
    for name, unit in keys:
        points = [
            (e.session, v.value, v.stderr, e.status == "converged")
            for e in entries
            for v in e.fitted
            if (v.name, v.unit) == (name, unit)
        ]
        parameters.append((name, unit, points))
    fig = figure_across_sessions(parameters)
    return None if fig is None else Markup(figure_to_svg(fig))


def _parameter_table(
    entries: Sequence[IndexEntry],
) -> tuple[list[str], list[tuple[str, list[str]]], list[str] | None]:
    """Headers "name [unit]", one row of "value ± stderr" per fitted session, and the spread
    (mean ± sample standard deviation over the converged sessions) when two or more have it."""
    keys = list(dict.fromkeys((v.name, v.unit) for e in entries for v in e.fitted))
    if not keys:
        return [], [], None
    rows, converged = [], {key: [] for key in keys}
    for e in entries:
        if not e.fitted:
            continue
        values = {(v.name, v.unit): v for v in e.fitted}
        cells = []
        for key in keys:
            v = values.get(key)
            cells.append("" if v is None else format_interval_pm(v.value, v.stderr))
            if v is not None and e.status == "converged":
                converged[key].append(v.value)
        rows.append((e.session, cells))
    spread = [
        f"{format_value(statistics.mean(x))} ± {format_value(statistics.stdev(x), 2)} ({len(x)})"
        if len(x) >= 2
        else ""
        for x in converged.values()
    ]
    headers = [f"{name} [{pretty_unit(unit)}]" for name, unit in keys]
    return headers, rows, spread if any(spread) else None


def format_interval_pm(value: float, stderr: float | None) -> str:
    """ "value ± stderr" (or the value alone without a standard error)."""
    return format_value(value) + ("" if stderr is None else f" ± {format_value(stderr, 2)}")
