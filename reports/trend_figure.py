"""A fitted parameter across sessions: value and standard error against the fit's date, one
series per specimen (the service's trend page)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime, timedelta

from matplotlib.dates import AutoDateLocator, ConciseDateFormatter
from matplotlib.figure import Figure

from reports.figures import figure_to_svg
from reports.units import pretty_unit

MIN_SPAN = timedelta(
    hours=2
)  # the time axis spans at least this (matplotlib pads a lone date by years)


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
    when = [t for s in series for t in s.when]
    if when and max(when) - min(when) < MIN_SPAN:  # one fit, or a burst: show the day around it
        middle = min(when) + (max(when) - min(when)) / 2
        ax.set_xlim(middle - MIN_SPAN / 2, middle + MIN_SPAN / 2)
    locator = AutoDateLocator()
    ax.xaxis.set_major_locator(locator)
    ax.xaxis.set_major_formatter(ConciseDateFormatter(locator))
    if len(series) > 1 or (series and series[0].specimen):
        ax.legend(title="specimen", fontsize="small")
    return fig


def trend_svg(parameter: str, unit: str, series: Sequence[TrendSeries]) -> str:
    return figure_to_svg(figure_trend(parameter, unit, series))
