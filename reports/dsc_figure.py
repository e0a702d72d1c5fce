"""The figure of a DSC analysis: heat flow against temperature, one panel per scan.

Each panel shows the specific heat flow [W/g] of one heating or cooling scan against the
specimen temperature [degC], the fitted baseline over its windows, the tangents at the flanks'
inflection points and the transformation temperatures where they meet the baseline, and a tick
at every peak. Plain arrays and dicts in (reports imports no other project package).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from matplotlib.figure import Figure

from reports.figures import figure_bytes

HEATING_COLOR, COOLING_COLOR = "tab:red", "tab:blue"


@dataclass(frozen=True, kw_only=True)
class DscPanel:
    """One scan as drawn.

    ``baseline`` is ``(temperatures, heat flows)`` of the baseline line; ``tangents`` are
    ``((T0, q0), (T1, q1))`` segments; ``marks`` name a temperature and its heat flow on the
    baseline (``{"As": (55.1, -5.57)}``); ``peaks`` the peak temperatures. Heat flow in W/g.
    """

    title: str
    heating: bool
    temperature_c: np.ndarray
    heat_flow_w_per_g: np.ndarray
    baseline: tuple[np.ndarray, np.ndarray]
    tangents: Sequence[tuple[tuple[float, float], tuple[float, float]]] = ()
    marks: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    peaks: Sequence[float] = ()
    note: str = ""


def _draw(ax, panel: DscPanel) -> None:  # type: ignore[no-untyped-def]
    color = HEATING_COLOR if panel.heating else COOLING_COLOR
    ax.plot(panel.temperature_c, panel.heat_flow_w_per_g, color=color, lw=1.2, label="heat flow")
    if len(panel.baseline[0]):
        ax.plot(*panel.baseline, color="k", lw=0.9, ls="--", label="baseline")
    for k, ((t0, q0), (t1, q1)) in enumerate(panel.tangents):
        ax.plot([t0, t1], [q0, q1], color="0.4", lw=0.8, label="tangents" if k == 0 else None)
    for k, (name, (t, q)) in enumerate(panel.marks.items()):
        ax.plot([t], [q], "o", color="k", ms=4)
        ax.annotate(
            f"{name} {t:.1f} °C",
            (t, q),
            textcoords="offset points",
            xytext=(-4, 8) if k == 0 else (4, 8),  # the low-temperature mark to the left
            ha="right" if k == 0 else "left",
            fontsize=8,
        )
    for t in panel.peaks:
        ax.axvline(t, color=color, lw=0.6, ls=":")
    if panel.note:
        ax.text(0.02, 0.04, panel.note, transform=ax.transAxes, fontsize=8, color="0.3")
    ax.set_title(panel.title, fontsize=9)
    ax.set_xlabel("specimen temperature [°C]")
    ax.set_ylabel("heat flow [W/g]")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=7, loc="upper right")


def figure_dsc(panels: Sequence[DscPanel | str | None], title: str) -> Figure:
    """The panels in a grid of two columns, filled row by row (the caller puts heating left and
    cooling right); a text in place of a panel is shown as such (e.g. why a scan has none),
    None leaves the place empty."""
    rows = max(1, (len(panels) + 1) // 2)
    fig = Figure(figsize=(11, 3.6 * rows), layout="constrained")
    axes = fig.subplots(rows, 2, squeeze=False).ravel()
    for k, ax in enumerate(axes):
        panel = panels[k] if k < len(panels) else None
        if isinstance(panel, DscPanel):
            _draw(ax, panel)
        elif isinstance(panel, str):
            ax.set_axis_off()
            ax.text(0.5, 0.5, panel, ha="center", va="center", wrap=True, fontsize=8)
        else:
            ax.set_visible(False)
    fig.suptitle(title, fontsize=10)
    return fig


def dsc_figure_file(panels: Sequence[DscPanel], title: str, fmt: str) -> bytes:
    """The figure as the bytes of an ``fmt`` file (`reports.figures.FIGURE_FORMATS`)."""
    return figure_bytes(figure_dsc(panels, title), fmt)
