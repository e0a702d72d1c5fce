"""A fitted parameter across sessions: value and standard error against the fit's date, one
series per specimen (the service's trend page)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime

from matplotlib.figure import Figure

from reports.figures import figure_to_svg
from reports.units import pretty_unit


@dataclass(frozen=True)
class TrendSeries:
    """One specimen's fits: when (UTC), the value and its standard error (None: unknown)."""

    specimen: str
    when: Sequence[datetime]
    value: Sequence[float]
    stderr: Sequence[float | None]


def figure_trend(parameter: str, unit: str, series: Sequence[TrendSeries]) -> Figure:
    fig = Figure(figsize=(8.0, 3.6), layout="constrained")
    ax = fig.add_subplot()
    for s in series:
        errors = [0.0 if e is None else e for e in s.stderr]
        ax.errorbar(list(s.when), list(s.value), yerr=errors, marker="o", ms=4, capsize=3,
                    linestyle="-", linewidth=0.8, label=s.specimen or "(no specimen)")  # fmt: skip
    ax.set_xlabel("fit finished (UTC)")
    ax.set_ylabel(f"{parameter} [{pretty_unit(unit)}]")
    ax.set_title(f"{parameter} across sessions (error bars: 1 standard error)")
    ax.grid(True, alpha=0.3)
    if len(series) > 1 or (series and series[0].specimen):
        ax.legend(title="specimen", fontsize="small")
    fig.autofmt_xdate()
    return fig


def trend_svg(parameter: str, unit: str, series: Sequence[TrendSeries]) -> str:
    return figure_to_svg(figure_trend(parameter, unit, series))
