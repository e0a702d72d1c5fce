"""Self-contained HTML pages: the validation report of one fit, and the index of a batch.

Python turns a FitResult into rows of already formatted strings; the jinja2 templates in
``reports/templates`` only lay them out (autoescaped). Figures are inlined as SVG, and the pages
reference no external CSS, script, font or image, so a report can be mailed or archived alone.
"""

from __future__ import annotations

import functools
import math
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import jinja2
from markupsafe import Markup

from calib.result import ChannelMetrics, FitResult, ParameterEstimate
from reports.figures import (
    display_unit,
    figure_channel,
    figure_correlation,
    figure_to_svg,
    pretty_unit,
)

MISSING = "—"

#: Off-diagonal correlations at or above this magnitude are highlighted: such pairs are hard to
#: tell apart from the data (lmfit's report flags 0.1 and up; we only mark the worrying ones).
STRONG_CORRELATION = 0.9


@dataclass(frozen=True)
class FittedValue:
    """A fitted parameter as the index lists it: name, unit, value and standard error."""

    name: str
    unit: str
    value: float
    stderr: float | None


@dataclass(frozen=True)
class IndexEntry:
    """One row of a batch index: a session's fit and the relative link to its report."""

    session: str
    model: str
    status: str
    report_href: str  # empty when there is no report (a session that could not be fitted)
    redchi: float | None
    summary: str
    skipped: bool = False  # unchanged since an earlier batch run, whose fit is shown
    fitted: tuple[FittedValue, ...] = ()  # the free parameters, for the table across sessions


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


def _parameter_row(p: ParameterEstimate) -> dict[str, str | bool]:
    return {
        "name": p.name,
        "description": p.description or MISSING,
        "value": format_value(p.value),
        "stderr": format_value(p.stderr),
        "ci95": format_interval(p.ci95),
        "unit": pretty_unit(p.unit),
        "initial": format_value(p.initial),
        "min": format_value(p.min),
        "max": format_value(p.max),
        "vary": "free" if p.vary else "fixed",
        "free": p.vary,
        "reference": format_value(p.reference),
        "source": p.source or MISSING,
        "initial_origin": _origin_text(p.initial_origin, p.initial_source),
        "origin": _origin_text(p.origin, p.initial_source if p.origin != "default" else ""),
    }


def _banner(result: FitResult) -> dict[str, str]:
    """The verdict at the top of the report: its kind (a CSS class), title and message."""
    if result.status == "failed":
        return {"kind": "failed", "title": "FIT FAILED: the values below are not a valid "
                "calibration", "message": result.message}  # fmt: skip
    if result.status == "not_identified":
        return {"kind": "failed", "title": "NOT IDENTIFIED: the data do not determine the "
                "free parameters; the values below are not a calibration",
                "message": result.message}  # fmt: skip
    emcee = result.method_info.get("emcee")
    if emcee:
        ratio, long_enough = emcee.get("steps_per_autocorrelation"), emcee.get("long_enough")
        kept = emcee["steps"] - emcee["burn"] if {"steps", "burn"} <= set(emcee) else None
        parts = [f"emcee, {emcee.get('walkers', '?')} walkers"]
        if "acceptance_fraction" in emcee:
            parts.append(f"acceptance fraction {emcee['acceptance_fraction']:.2f}")
        if kept is not None:
            parts.append(f"{kept} kept steps per walker")
        if ratio is not None:
            parts.append(f"{ratio:.1f} autocorrelation times")
        parts.append(
            "long enough (emcee asks for 50 autocorrelation times)"
            if long_enough
            else "chain length not shown to be enough (emcee asks for 50 autocorrelation times)"
        )
        return {
            "kind": "converged" if long_enough else "warning",
            "title": "Posterior sampled" if long_enough else "Posterior sampled, chain too short",
            "message": "; ".join(parts) + "; values are posterior medians",
        }
    return {"kind": "converged", "title": "Fit converged", "message": result.message}


def interval_caption(result: FitResult) -> str:
    """What the value and interval columns mean for the method that produced them."""
    if "emcee" in result.method_info:
        return ("posterior median, standard error from the 16-84 % percentiles and the 2.5-97.5 % "
                "percentile interval of the emcee chain")  # fmt: skip
    if result.method_info.get("profile_ci95"):
        return ("least-squares estimate with its standard error and the 95 % profile-likelihood "
                "interval (estimate ± 1.96 standard errors where no profile was found)")  # fmt: skip
    return "least-squares estimate with its standard error and 95 % interval (estimate ± 1.96 standard errors)"


def _statistics(result: FitResult) -> list[tuple[str, str, str]]:
    return [
        ("chi-square", format_value(result.chisqr), "1"),
        ("reduced chi-square", format_value(result.redchi), "1"),
        ("AIC", format_value(result.aic), "1"),
        ("BIC", format_value(result.bic), "1"),
        ("data points (ndata)", format_value(result.ndata), "1"),
        ("free parameters (nvarys)", format_value(result.nvarys), "1"),
        ("model evaluations (nfev)", format_value(result.nfev), "1"),
        ("wall time", format_value(result.wall_s), "s"),
    ]


def _flatten(info: Mapping[str, Any], prefix: str = "") -> list[tuple[str, str]]:
    """Nested method information as (dotted key, formatted value) rows."""
    rows: list[tuple[str, str]] = []
    for key, value in info.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            rows += _flatten(value, f"{name}.")
        elif isinstance(value, list | tuple):
            rows.append(
                (
                    name,
                    "["
                    + ", ".join(
                        format_value(v) if isinstance(v, int | float) else str(v) for v in value
                    )
                    + "]",
                )
            )
        elif isinstance(value, int | float) and not isinstance(value, bool):
            rows.append((name, format_value(value)))
        else:
            rows.append((name, MISSING if value is None else str(value)))
    return rows


def _channel_unit(result: FitResult, session: str, channel: str) -> str | None:
    # ChannelMetrics carries no unit: take it from the stored series, else the noise setting.
    series = result.series.get(session, {}).get(channel)
    if series is not None:
        return series.unit
    noise = result.noise.get(session, {}).get(channel)
    return None if noise is None else noise.unit


def _scaled(x: float, unit: str | None) -> str:
    return format_value(x * display_unit(unit)[1] if unit is not None else x)


def _channel_row(
    result: FitResult, session: str, channel: str, metric: ChannelMetrics | None
) -> dict[str, str]:
    unit = _channel_unit(result, session, channel)
    noise = result.noise.get(session, {}).get(channel)
    return {
        "channel": channel,
        "unit": MISSING if unit is None else display_unit(unit)[0],
        "rmse": MISSING if metric is None else _scaled(metric.rmse, unit),
        "nrmse": MISSING if metric is None else format_value(100.0 * metric.nrmse, 3),
        "r2": MISSING if metric is None else format_value(metric.r2),
        "n": MISSING if metric is None else format_value(metric.n),
        "sigma": MISSING if noise is None else _scaled(noise.sigma, noise.unit),
        "sigma_unit": MISSING if noise is None else display_unit(noise.unit)[0],
        "noise_method": MISSING if noise is None else noise.method,
    }


def _metadata(meta: Mapping[str, Any]) -> list[tuple[str, str]]:
    rows = []
    for key, value in meta.items():
        number = isinstance(value, int | float) and not isinstance(value, bool)
        rows.append((str(key), format_value(value) if number else str(value)))
    return rows


def _session_block(
    result: FitResult, session: str, metrics: Mapping[str, ChannelMetrics]
) -> dict[str, Any]:
    """Everything one session shows: metadata, a metrics row and a figure per channel."""
    series = result.series.get(session, {})
    noise = result.noise.get(session, {})
    channels = list(dict.fromkeys([*metrics, *series, *noise]))
    figures = []
    for channel in series:
        figure = figure_channel(series[channel], f"{session}: {channel.replace('_', ' ')}")
        figures.append({"channel": channel, "svg": Markup(figure_to_svg(figure))})
    return {
        "name": session,
        "metadata": _metadata(result.sessions.get(session, {})),
        "channels": [_channel_row(result, session, c, metrics.get(c)) for c in channels],
        "figures": figures,
        "cleaning": _cleaning_rows(result, session),
    }


def _cleaning_rows(result: FitResult, session: str) -> list[dict[str, str]]:
    """One row per channel the Kalman stage cleaned: model, noise settings, flag counts."""
    channels = result.cleaning.get("sessions", {}).get(session, {}).get("channels", {})
    rows = []
    for channel, r in channels.items():
        unit, factor = display_unit(r["unit"])
        densities = ", ".join(f"{k} {format_value(v)}" for k, v in r["densities"].items())
        rows.append({
            "channel": channel, "model": f"{r['model']} ({', '.join(r['states'])})",
            "sigma": format_value(factor * r["measurement_sigma"]), "unit": pretty_unit(unit),
            "sigma_method": r["measurement_sigma_method"],
            "densities": densities, "density_method": r["density_method"],
            "outliers": format_value(r["outliers"]), "missing": format_value(r["missing"]),
            "level_changes": format_value(r["level_changes"]),
            "samples": format_value(r["samples"]), "path": r["path"],
        })  # fmt: skip
    return rows


def _sensitivity(result: FitResult) -> list[dict[str, str]]:
    """Fitted values with the cleaning off, and with its process noise halved and doubled."""
    runs = result.cleaning.get("sensitivity", {})
    rows = []
    for name, p in result.parameters.items():
        if not p.vary or not runs:
            continue
        cells = []
        for values in runs.values():
            value = values.get(name)
            shift = (
                "" if value is None or not p.stderr else f" ({(value - p.value) / p.stderr:+.2f} σ)"
            )
            cells.append(format_value(value) + shift)
        rows.append(
            {
                "name": name,
                "unit": pretty_unit(p.unit),
                "value": format_value(p.value),
                "runs": cells,
            }
        )
    return rows


def _fitted_sessions(result: FitResult) -> list[str]:
    # Sessions with fit metrics first, then any other session the result describes that was
    # not held out for validation.
    known = [*result.metrics, *result.sessions, *result.series, *result.noise]
    return [s for s in dict.fromkeys(known) if s in result.metrics or s not in result.validation]


def _correlation(result: FitResult) -> dict[str, Any]:
    names = list(result.correlation)
    rows = []
    for a in names:
        cells = []
        for b in names:
            r = result.correlation[a].get(b)
            strong = r is not None and a != b and abs(r) >= STRONG_CORRELATION
            cells.append((MISSING if r is None else f"{r:.3f}", strong))
        rows.append((a, cells))
    figure = figure_correlation(result.correlation)
    svg = None if figure is None else Markup(figure_to_svg(figure))
    return {"names": names, "rows": rows, "svg": svg, "strong": STRONG_CORRELATION}


def render_report(result: FitResult) -> str:
    """Render the validation report of ``result`` as one self-contained HTML page.

    Parameters
    ----------
    result : the fit to report; a failed fit is rendered too, under a red banner.

    Returns
    -------
    str
        The HTML document, with every figure inlined as SVG.
    """
    template = _environment().get_template("report.html")
    return template.render(
        converged=result.converged,
        banner=_banner(result),
        interval_caption=interval_caption(result),
        status=result.status,
        message=result.message,
        model=result.model,
        model_version=result.model_version,
        method=result.method,
        warnings=list(result.warnings),
        parameters=[_parameter_row(p) for p in result.parameters.values()],
        statistics=_statistics(result),
        method_details=_flatten(result.method_info),
        sensitivity=_sensitivity(result),
        sensitivity_runs=list(result.cleaning.get("sensitivity", {})),
        cleaning_enabled=result.cleaning.get("enabled"),
        sessions=[
            _session_block(result, s, result.metrics.get(s, {})) for s in _fitted_sessions(result)
        ],
        validation=[_session_block(result, s, m) for s, m in result.validation.items()],
        correlation=_correlation(result),
        inputs=[(i.path, i.sha256) for i in result.inputs],
        versions=sorted(result.versions.items()),
        command=result.command,
    )


def render_index(entries: Sequence[IndexEntry]) -> str:
    """Render the index page of a batch: one row per session, linking to its report."""
    rows = [
        {
            "session": e.session,
            "model": e.model,
            "status": e.status,
            "failed": e.status != "converged",
            "skipped": e.skipped,
            "href": e.report_href,
            "redchi": format_value(e.redchi),
            "summary": e.summary,
        }
        for e in entries
    ]
    failed = sum(row["failed"] for row in rows)
    columns, table, spread = _parameter_table(entries)
    return (
        _environment()
        .get_template("index.html")
        .render(rows=rows, failed=failed, columns=columns, parameter_rows=table, spread=spread)
    )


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
        if len(x) >= 2 else ""
        for x in converged.values()
    ]  # fmt: skip
    headers = [f"{name} [{unit}]" for name, unit in keys]
    return headers, rows, spread if any(spread) else None


def format_interval_pm(value: float, stderr: float | None) -> str:
    """ "value ± stderr" (or the value alone without a standard error)."""
    return format_value(value) + ("" if stderr is None else f" ± {format_value(stderr, 2)}")
