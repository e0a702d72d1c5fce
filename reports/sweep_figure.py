"""Figures of a design study: headline outputs against the varied values, and a design's optimum.

A sweep figure has one panel per output against the first varied quantity, one line per value
of the second (if any), with the p5-p95 band where the table has one. A design figure shows the
objective over the design space (a line for one variable, filled contours for two) with each
constraint's limit and the optimum marked. Plain arrays and strings in (reports imports no other
project package); every axis label carries its unit.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from matplotlib.figure import Figure

"""File types a figure is written as, told by the file name's suffix."""
MAX_LINES = 12  # at most this many values of the second variable are drawn as separate lines


@dataclass(frozen=True, kw_only=True)
class Curve:
    """An output column: its label (``name [unit]``), values, and optional p5/p95 band."""

    label: str
    values: np.ndarray
    low: np.ndarray | None = None
    high: np.ndarray | None = None


def figure_sweep(
    x_label: str,
    x: np.ndarray,
    curves: Sequence[Curve],
    *,
    title: str,
    group_label: str | None = None,
    group: np.ndarray | None = None,
) -> Figure:
    """One panel per curve against ``x``; one line per distinct value of ``group``."""
    columns = 2 if len(curves) > 1 else 1
    rows = (len(curves) + columns - 1) // columns
    fig = Figure(figsize=(5.0 * columns, 3.2 * rows), layout="constrained")
    fig.suptitle(title)
    levels = [None] if group is None else list(np.unique(group))[:MAX_LINES]
    for k, curve in enumerate(curves):
        ax = fig.add_subplot(rows, columns, k + 1)
        for level in levels:
            mask = np.ones(x.size, bool) if level is None else group == level
            order = np.argsort(x[mask])
            xs = x[mask][order]
            label = None if level is None else f"{group_label} = {level:.4g}"
            (line,) = ax.plot(xs, curve.values[mask][order], marker=".", label=label)
            if curve.low is not None and curve.high is not None:
                ax.fill_between(
                    xs,
                    curve.low[mask][order],
                    curve.high[mask][order],
                    color=line.get_color(),
                    alpha=0.2,
                    linewidth=0,
                )
        ax.set_xlabel(x_label)
        ax.set_ylabel(curve.label)
        ax.grid(True, alpha=0.3)
        if group is not None and k == 0:
            ax.legend(fontsize="small")
    return fig


@dataclass(frozen=True, kw_only=True)
class DesignView:
    """A design over a grid: variable labels and values, objective and constraint surfaces.

    ``axes`` holds one or two 1-D grids; ``objective`` and each ``constraints`` entry an array of
    shape ``len(axes[0])`` or ``(len(axes[1]), len(axes[0]))``; ``limits`` maps a constraint's
    label to its limit; ``optimum`` is the optimum's coordinates.
    """

    axis_labels: Sequence[str]
    axes: Sequence[np.ndarray]
    objective_label: str
    objective: np.ndarray
    constraints: Mapping[str, np.ndarray] = field(default_factory=dict)
    limits: Mapping[str, float] = field(default_factory=dict)
    optimum: Sequence[float] = ()


def figure_design(view: DesignView, title: str) -> Figure:
    """The objective over the design space, the constraint limits, and the optimum."""
    fig = Figure(figsize=(6.0, 4.2), layout="constrained")
    fig.suptitle(title)
    ax = fig.add_subplot(1, 1, 1)
    if len(view.axes) == 1:
        ax.plot(view.axes[0], view.objective, color="black", label=view.objective_label)
        ax.set_ylabel(view.objective_label)
        other = ax.twinx() if view.constraints else None
        for k, (label, values) in enumerate(view.constraints.items()):
            color = f"C{k % 10}"
            assert other is not None
            other.plot(view.axes[0], values, color=color, linestyle="--", label=label)
            other.axhline(view.limits[label], color=color, linestyle=":", linewidth=1)
            other.set_ylabel(" / ".join(view.constraints))
        if view.optimum:
            ax.axvline(view.optimum[0], color="tab:red", linewidth=1, label="optimum")
        ax.legend(fontsize="small", loc="upper left")
        if other is not None:
            other.legend(fontsize="small", loc="lower right")
    else:
        x, y = np.meshgrid(view.axes[0], view.axes[1])
        filled = ax.contourf(x, y, view.objective, levels=15, cmap="viridis")
        fig.colorbar(filled, ax=ax, label=view.objective_label)
        for k, (label, values) in enumerate(view.constraints.items()):
            color = ("white", "orange", "red")[k % 3]
            finite = np.isfinite(values)
            if finite.any() and np.nanmin(values) < view.limits[label] < np.nanmax(values):
                lines = ax.contour(x, y, values, levels=[view.limits[label]], colors=color)
                text = f"{label} = {view.limits[label]:g}"
                ax.clabel(lines, fmt={view.limits[label]: text}, fontsize="small")
        if view.optimum:
            ax.plot(*view.optimum[:2], marker="*", markersize=14, color="tab:red")
        ax.set_ylabel(view.axis_labels[1])
    ax.set_xlabel(view.axis_labels[0])
    return fig
