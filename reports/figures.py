"""Figures of a fit: measured against simulated, residuals with noise bands, parameter correlation.

Every plotting function takes an Axes and returns it; the ``figure_*`` helpers compose panels on a
``matplotlib.figure.Figure`` created directly, never through pyplot, so no global figure state and
no backend switch (``matplotlib.use``) is needed: ``Figure.savefig`` picks the SVG/PNG canvas
itself. Channels are stored in SI units and drawn in friendlier ones (``DISPLAY_UNITS``); the
displayed unit is always in the axis label.
"""

from __future__ import annotations

import hashlib
import io
import math
import re
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib import rc_context
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from reports.document import ChannelSeries, InputSeries, Profiles
from reports.units import DISPLAY_UNITS, display_unit, pretty_unit

__all__ = ["DISPLAY_UNITS", "display_unit", "pretty_unit"]  # re-exported: the unit style

#: Most points drawn per series. Above this, series are decimated for display only, which keeps
#: an inline SVG small (~150 kB per figure); calib computes the metrics on every sample. A line
#: keeps the minimum and maximum of each bucket (its envelope); a scatter keeps an even stride
#: plus the largest residuals, so the bulk is drawn faithfully and no outlier disappears.
MAX_DISPLAY_POINTS = 2000

#: Share of the scatter budget given to the largest residuals.
OUTLIER_SHARE = 0.1

#: Noise bands are drawn from at most this many samples (sigma varies slowly, a stride suffices).
MAX_BAND_POINTS = 400

#: Resolution [dpi] of the rasterized parts of an SVG (the measured points, see plot_overlay).
RASTER_DPI = 200


def channel_label(channel: str, unit: str) -> str:
    """Axis label of a channel in its displayed unit, e.g. ``displacement [mm]``."""
    return f"{channel.replace('_', ' ')} [{display_unit(unit)[0]}]"


def envelope_indices(values: np.ndarray, max_points: int = MAX_DISPLAY_POINTS) -> np.ndarray:
    """Indices of at most ``max_points`` samples of a line that keep its envelope.

    The series is cut into ``max_points // 2`` buckets and the minimum and maximum of each are
    kept (non-finite samples are never chosen unless a bucket holds nothing else).
    """
    values = np.asarray(values, dtype=np.float64)
    n = values.size
    if n <= max_points:
        return np.arange(n)
    size = math.ceil(n / max(max_points // 2, 1))
    pad = (-n) % size
    finite = np.isfinite(values)
    low = np.pad(np.where(finite, values, np.inf), (0, pad), mode="edge").reshape(-1, size)
    high = np.pad(np.where(finite, values, -np.inf), (0, pad), mode="edge").reshape(-1, size)
    offsets = np.arange(low.shape[0]) * size
    picked = np.concatenate([offsets + low.argmin(axis=1), offsets + high.argmax(axis=1)])
    return np.unique(np.minimum(picked, n - 1))


def scatter_indices(residual: np.ndarray, max_points: int = MAX_DISPLAY_POINTS) -> np.ndarray:
    """Indices of at most ``max_points`` samples to draw as points: a stride plus the outliers.

    ``OUTLIER_SHARE`` of the budget goes to the samples with the largest ``|residual|``, the rest
    to an even stride, so the cloud keeps its true density and no outlier is dropped.
    """
    residual = np.asarray(residual, dtype=np.float64)
    n = residual.size
    if n <= max_points:
        return np.arange(n)
    extreme = max(int(max_points * OUTLIER_SHARE), 1)
    stride = np.linspace(0, n - 1, max_points - extreme).astype(np.intp)
    size = np.where(np.isfinite(residual), np.abs(residual), -1.0)
    largest = np.argpartition(size, n - extreme)[n - extreme :]
    return np.union1d(stride, largest)


def _arrays(series: ChannelSeries) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    factor = display_unit(series.unit)[1]
    return (
        np.asarray(series.time, dtype=np.float64),
        factor * np.asarray(series.measured, dtype=np.float64),
        factor * np.asarray(series.simulated, dtype=np.float64),
        factor * np.asarray(series.sigma, dtype=np.float64),
    )


#: Width [in] of every figure: the report's text column is ~1050 px, and an SVG inch is 96 px,
#: so at full width the figure is drawn at about its own size and the fonts stay FONT_SIZE.
FIGURE_WIDTH_IN = 10.5

#: Font size [pt] of the figures' text (ticks one step smaller).
FONT_SIZE = 11.0

#: Height [in] per unit of panel height ratio (PANEL_RATIOS), plus the figure's margins.
INCH_PER_RATIO, MARGIN_IN = 1.0, 0.9

#: Relative panel heights: an input, a channel's overlay, its residuals, raw − cleaned.
PANEL_RATIOS = {"input": 1.0, "overlay": 2.0, "residual": 1.1, "raw": 0.9}

#: Shading of the heating phases (input on, or temperature rising without an input).
HEATING_COLOR, HEATING_ALPHA = "tab:orange", 0.10

#: Colours: measured points, simulated line, samples the cleaning flagged, the noise bands.
MEASURED_COLOR, SIMULATED_COLOR, FLAGGED_COLOR, BAND_COLOR = (
    "0.35",
    "tab:red",
    "tab:purple",
    "tab:blue",
)

FIGURE_RC = {
    "font.size": FONT_SIZE,
    "axes.titlesize": FONT_SIZE,
    "axes.labelsize": FONT_SIZE,
    "xtick.labelsize": FONT_SIZE - 1,
    "ytick.labelsize": FONT_SIZE - 1,
    "legend.fontsize": FONT_SIZE - 1,
}


def _measured_points(ax: Axes, x: np.ndarray, y: np.ndarray, *, keep: np.ndarray) -> None:
    """The measured samples ``keep`` as small dots, rasterized: as vector markers each point
    would cost ~110 bytes of SVG; as one embedded image the panel stays small and the simulated
    line stays vector."""
    ax.plot(
        x[keep],
        y[keep],
        linestyle="none",
        marker=".",
        markersize=2.5,
        color=MEASURED_COLOR,
        label="measured",
        rasterized=True,
    )


def _legend_above(ax: Axes) -> None:
    """A legend in one row above the axes, outside the data."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(
            handles,
            labels,
            loc="lower left",
            bbox_to_anchor=(0.0, 1.0),
            ncols=len(handles),
            frameon=False,
            borderaxespad=0.1,
            handlelength=1.5,
            markerscale=3.0,
        )


def plot_overlay(ax: Axes, series: ChannelSeries, label: str) -> Axes:
    """Draw measured samples (points), the simulation (line) and the samples the cleaning
    flagged (crosses, left out of the fit) of one channel, in its displayed unit.

    Parameters
    ----------
    ax : the Axes to draw on.
    series : the channel's time [s], measured and simulated values [channel unit].
    label : legend text of the simulated line, e.g. the model name.

    Returns
    -------
    Axes
        ``ax``, with a legend above it and axis labels in the displayed units.
    """
    time, measured, simulated, _ = _arrays(series)
    _measured_points(ax, time, measured, keep=scatter_indices(simulated - measured))
    keep = envelope_indices(simulated)
    ax.plot(time[keep], simulated[keep], color=SIMULATED_COLOR, linewidth=1.4, label=label)
    if series.flagged_time is not None and series.flagged_time.size:
        factor = display_unit(series.unit)[1]
        ax.plot(
            series.flagged_time,
            factor * np.asarray(series.flagged_values, dtype=np.float64),
            linestyle="none",
            marker="x",
            markersize=5,
            color=FLAGGED_COLOR,
            label=f"flagged, not fitted ({series.flagged_time.size})",
        )
    ax.set_xlabel("time [s]")
    ax.set_ylabel(channel_label(series.channel, series.unit))
    ax.grid(True, linewidth=0.4, alpha=0.5)
    _legend_above(ax)
    return ax


def plot_residuals(ax: Axes, series: ChannelSeries) -> Axes:
    """Draw the residual simulated − measured against time, with ±1σ and ±2σ noise bands.

    Parameters
    ----------
    ax : the Axes to draw on.
    series : the channel; ``sigma`` [channel unit] is the noise used to weight the fit.

    Returns
    -------
    Axes
        ``ax``, labelled ``residual [<displayed unit>]`` (simulated − measured, in the legend).
    """
    time, measured, simulated, sigma = _arrays(series)
    residual = simulated - measured
    if sigma.size == time.size and np.any(np.isfinite(sigma) & (sigma > 0)):
        band = np.arange(0, time.size, max(1, math.ceil(time.size / MAX_BAND_POINTS)))
        band = np.union1d(band, [time.size - 1])
        t, s = time[band], sigma[band]
        ax.fill_between(t, -2 * s, 2 * s, color=BAND_COLOR, alpha=0.12, linewidth=0, label="±2σ")
        ax.fill_between(t, -s, s, color=BAND_COLOR, alpha=0.22, linewidth=0, label="±1σ")
    ax.axhline(0.0, color="0.2", linewidth=0.6)
    keep = scatter_indices(residual)
    ax.plot(
        time[keep],
        residual[keep],
        linestyle="none",
        marker=".",
        markersize=2.0,
        alpha=0.7,
        color=SIMULATED_COLOR,
        label="simulated − measured",
        rasterized=True,
    )
    unit = display_unit(series.unit)[0]
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"residual\n[{unit}]")  # two lines: the label fits its short panel
    ax.grid(True, linewidth=0.4, alpha=0.5)
    _legend_above(ax)
    return ax


def plot_raw_clean(ax: Axes, series: ChannelSeries) -> Axes:
    """Draw what the cleaning took out: the recorded samples minus the Kalman-smoothed signal,
    with the ±1σ measurement-noise band it estimated (nothing drawn without a clean signal)."""
    if series.clean is None:
        return ax
    time, measured, _, sigma = _arrays(series)
    clean = display_unit(series.unit)[1] * np.asarray(series.clean, dtype=np.float64)
    if sigma.size == time.size and np.any(np.isfinite(sigma) & (sigma > 0)):
        ax.fill_between(
            [time[0], time[-1]],
            -np.nanmedian(sigma),
            np.nanmedian(sigma),
            color=BAND_COLOR,
            alpha=0.18,
            linewidth=0,
            label="±1σ",
        )
    difference = measured - clean
    keep = scatter_indices(difference)
    ax.plot(
        time[keep],
        difference[keep],
        linestyle="none",
        marker=".",
        markersize=2.0,
        color=MEASURED_COLOR,
        label="raw − cleaned (Kalman)",
        rasterized=True,
    )
    ax.axhline(0.0, color="0.2", linewidth=0.6)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"raw −\nclean\n[{display_unit(series.unit)[0]}]")  # fits the short panel
    ax.grid(True, linewidth=0.4, alpha=0.5)
    _legend_above(ax)
    return ax


def plot_input(ax: Axes, applied: InputSeries, end: float | None = None) -> Axes:
    """Draw an applied input over time: steps held to the next time (to ``end`` [s] for the
    last), or a sampled line."""
    time = np.asarray(applied.time, dtype=np.float64)
    values = display_unit(applied.unit)[1] * np.asarray(applied.values, dtype=np.float64)
    if applied.interpolation == "hold":
        if end is not None and end > time[-1]:
            time, values = np.append(time, end), np.append(values, values[-1])
        ax.step(time, values, where="post", color="black", linewidth=1.2, label=applied.name)
    else:
        keep = envelope_indices(values)
        ax.plot(time[keep], values[keep], color="black", linewidth=1.0, label=applied.name)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(channel_label(applied.name, applied.unit).replace(" [", "\n["))  # fits the panel
    ax.grid(True, linewidth=0.4, alpha=0.5)
    return ax


def _runs(mask: np.ndarray, time: np.ndarray) -> list[tuple[float, float]]:
    """(start, end) times of the runs of True in ``mask`` (sampled at ``time``)."""
    if not mask.any():
        return []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return [
        (float(time[a]), float(time[min(b, time.size - 1)]))
        for a, b in zip(edges[::2], edges[1::2], strict=True)
    ]


def heating_phases(
    inputs: Sequence[InputSeries], series: Sequence[ChannelSeries]
) -> tuple[list[tuple[float, float]], str]:
    """The heating phases [s] and what they were read from: the first input's "on" intervals
    (a value above zero: Joule heating), else where the simulated temperature rises."""
    end = max((float(np.max(s.time)) for s in series if np.size(s.time)), default=None)
    for applied in inputs:
        time = np.asarray(applied.time, dtype=np.float64)
        on = np.asarray(applied.values, dtype=np.float64) > 0
        if applied.interpolation == "hold":
            stops = np.append(time[1:], max(end or time[-1], time[-1]))
            return [(float(a), float(b)) for a, b, o in zip(time, stops, on, strict=True) if o], (
                f"{applied.name} on"
            )
        return _runs(on, time), f"{applied.name} on"
    for s in series:
        if s.channel == "temperature" and np.size(s.time) > 2:
            rising = np.gradient(np.asarray(s.simulated, dtype=np.float64), s.time) > 0
            return _runs(rising, np.asarray(s.time, dtype=np.float64)), "temperature rising"
    return [], ""


def _shade(ax: Axes, phases: Sequence[tuple[float, float]], label: str | None) -> None:
    for i, (a, b) in enumerate(phases):
        ax.axvspan(
            a,
            b,
            color=HEATING_COLOR,
            alpha=HEATING_ALPHA,
            linewidth=0,
            label=label if i == 0 else None,
        )


def session_panels(
    series: Sequence[ChannelSeries], inputs: Sequence[InputSeries] = ()
) -> list[tuple[str, int]]:
    """The panels of a session's figure, top to bottom: (kind, index) with kind one of
    PANEL_RATIOS — each input, then per channel its overlay, residuals and raw − cleaned."""
    panels = [("input", i) for i in range(len(inputs))]
    for i, s in enumerate(series):
        panels += [("overlay", i), ("residual", i)] + ([("raw", i)] if s.clean is not None else [])
    return panels


def figure_session(
    series: Sequence[ChannelSeries], inputs: Sequence[InputSeries], title: str
) -> Figure:
    """A session's figure on one time axis: the applied inputs, then for every fitted channel
    measured vs simulated, the residuals with ±1σ/±2σ bands and raw − cleaned; the heating
    phases shaded in every panel."""
    panels = session_panels(series, inputs)
    ratios = [PANEL_RATIOS[kind] for kind, _ in panels]
    height = INCH_PER_RATIO * sum(ratios) + MARGIN_IN
    with rc_context(FIGURE_RC):
        fig = Figure(figsize=(FIGURE_WIDTH_IN, height), layout="constrained")
        axes = fig.subplots(
            len(panels), 1, sharex=True, gridspec_kw={"height_ratios": ratios}, squeeze=False
        )[:, 0]
        end = max((float(np.max(s.time)) for s in series if np.size(s.time)), default=None)
        phases, what = heating_phases(inputs, series)
        for ax, (kind, i) in zip(axes, panels, strict=True):
            if kind == "input":
                plot_input(ax, inputs[i], end)
            elif kind == "overlay":
                plot_overlay(ax, series[i], "simulated")
                ax.set_ylabel(ax.get_ylabel().replace(" [", "\n[", 1))  # fits the panel
            elif kind == "residual":
                plot_residuals(ax, series[i])
            else:
                plot_raw_clean(ax, series[i])
            _shade(ax, phases, f"heating ({what})" if ax is axes[0] else None)
            ax.set_xlabel("")
        _legend_above(axes[0])  # again, now with the heating phases
        axes[-1].set_xlabel("time [s]")
        fig.suptitle(title, fontsize=FONT_SIZE + 1)
    return fig


#: Channels drawn against temperature in the hysteresis view (what SMA papers show).
HYSTERESIS_CHANNELS = ("displacement", "strain", "force", "angle", "stress", "torque")


def figure_hysteresis(series: Sequence[ChannelSeries], title: str) -> Figure | None:
    """Each of HYSTERESIS_CHANNELS against temperature, measured (points) and simulated (line),
    one panel each; None without a temperature channel or any such channel."""
    temperature = next((s for s in series if s.channel == "temperature"), None)
    others = [s for s in series if s.channel in HYSTERESIS_CHANNELS]
    if temperature is None or not others or np.size(temperature.time) < 2:
        return None
    t_time = np.asarray(temperature.time, dtype=np.float64)
    with rc_context(FIGURE_RC):
        fig = Figure(figsize=(FIGURE_WIDTH_IN, 4.4), layout="constrained")
        axes = fig.subplots(1, len(others), squeeze=False)[0]
        for ax, s in zip(axes, others, strict=True):
            time, measured, simulated, _ = _arrays(s)
            t_measured = np.interp(time, t_time, temperature.measured)
            t_simulated = np.interp(time, t_time, temperature.simulated)
            keep = scatter_indices(simulated - measured)
            _measured_points(ax, t_measured, measured, keep=keep)
            ax.plot(t_simulated, simulated, color=SIMULATED_COLOR, linewidth=1.2, label="simulated")
            ax.set_xlabel(channel_label("temperature", temperature.unit))
            ax.set_ylabel(channel_label(s.channel, s.unit))
            ax.grid(True, linewidth=0.4, alpha=0.5)
            _legend_above(ax)
        fig.suptitle(title, fontsize=FONT_SIZE + 1)
    return fig


def figure_correlation(correlation: Mapping[str, Mapping[str, float]]) -> Figure | None:
    """Return a heat map of the free parameters' correlation, values in the cells.

    Returns None when there are fewer than two free parameters (nothing to correlate).
    Missing pairs are drawn as NaN (blank).
    """
    names = list(correlation)
    n = len(names)
    if n < 2:
        return None
    matrix = np.array(
        [[correlation[a].get(b, math.nan) for b in names] for a in names], dtype=np.float64
    )
    side = min(2.0 + 0.65 * n, 9.0)
    fig = Figure(figsize=(side + 1.0, side), layout="constrained")
    ax = fig.subplots()
    image = ax.imshow(matrix, cmap="RdBu_r", vmin=-1.0, vmax=1.0)
    ax.set_xticks(range(n), names, rotation=45, ha="right")
    ax.set_yticks(range(n), names)
    ax.set_xlabel("parameter")
    ax.set_ylabel("parameter")
    size = "small" if n <= 8 else "x-small"
    for i in range(n):
        for j in range(n):
            r = matrix[i, j]
            text = "—" if math.isnan(r) else f"{r:.2f}"
            color = "white" if abs(r) > 0.6 else "black"
            ax.text(j, i, text, ha="center", va="center", fontsize=size, color=color)
    fig.colorbar(image, ax=ax, shrink=0.8, label="correlation coefficient [1]")
    ax.set_title("correlation of the free parameters", fontsize="medium")
    return fig


_SVG_REFERENCE = re.compile(r'(id="|href="#|url\(#)([^")]+)')


def figure_to_svg(fig: Figure) -> str:
    """Return ``fig`` as an ``<svg>`` element ready to inline in HTML.

    Text stays text (``svg.fonttype: none``, small and searchable), the output is reproducible
    (fixed hash salt, no date), and element ids get a prefix derived from the content, so several
    figures on one page never share an id with different meanings.
    """
    buffer = io.StringIO()
    with rc_context({"svg.fonttype": "none", "svg.hashsalt": "smacal"}):
        fig.savefig(
            buffer,
            format="svg",
            bbox_inches="tight",
            dpi=RASTER_DPI,
            metadata={"Date": None, "Creator": None, "Format": None, "Type": None},
        )
    text = buffer.getvalue()
    text = text[text.index("<svg") :]  # drop the XML declaration and DOCTYPE
    text = re.sub(r"<metadata>.*?</metadata>\s*", "", text, flags=re.DOTALL)
    prefix = "s" + hashlib.sha256(text.encode("utf-8")).hexdigest()[:8] + "-"
    return _SVG_REFERENCE.sub(lambda m: m.group(1) + prefix + m.group(2), text).strip()


FIGURE_FORMATS = ("svg", "png", "pdf")
"""File types a figure is written as, told by the file name's suffix."""


def figure_bytes(fig: Figure, fmt: str) -> bytes:
    """``fig`` as the bytes of an ``fmt`` file (one of FIGURE_FORMATS): SVG as `figure_to_svg`
    with an XML declaration, PNG and PDF rasterized at RASTER_DPI without a date."""
    if fmt == "svg":
        return ('<?xml version="1.0" encoding="utf-8"?>\n' + figure_to_svg(fig) + "\n").encode()
    buffer = io.BytesIO()
    fig.savefig(
        buffer,
        format=fmt,
        dpi=RASTER_DPI,
        bbox_inches="tight",
        metadata={"CreationDate": None} if fmt == "pdf" else {"Software": None},
    )
    return buffer.getvalue()


def figure_across_sessions(
    parameters: Sequence[tuple[str, str, Sequence[tuple[str, float, float | None, bool]]]],
) -> Figure | None:
    """Each parameter across the sessions of a batch, one small panel each: value ± standard
    error per session in batch order (drift over specimens or cycles); open markers for
    sessions that did not converge. ``parameters``: (name, unit, [(session, value, stderr,
    converged)]). None when no parameter has two or more sessions."""
    shown = [p for p in parameters if len(p[2]) >= 2]
    if not shown:
        return None
    columns = min(3, len(shown))
    rows = math.ceil(len(shown) / columns)
    with rc_context(FIGURE_RC):
        fig = Figure(figsize=(FIGURE_WIDTH_IN, 3.0 * rows + 0.6), layout="constrained")
        axes = fig.subplots(rows, columns, squeeze=False).ravel()
        for ax, (name, unit, points) in zip(axes, shown, strict=False):
            shown_unit, factor = display_unit(unit)
            x = np.arange(len(points))
            for k, (_, value, stderr, converged) in enumerate(points):
                ax.errorbar(
                    x[k],
                    factor * value,
                    yerr=None if stderr is None else factor * stderr,
                    marker="o",
                    markersize=5,
                    capsize=3,
                    color="tab:blue" if converged else "tab:red",
                    markerfacecolor="tab:blue" if converged else "none",
                    linestyle="none",
                )
            ax.set_xticks(x, [p[0] for p in points], rotation=30, ha="right")
            ax.set_ylabel(f"{name} [{shown_unit}]")
            ax.set_xlabel("session")
            ax.grid(True, linewidth=0.4, alpha=0.5)
        for ax in axes[len(shown) :]:
            ax.set_visible(False)
    return fig


#: Walkers drawn in a trace panel: enough to see mixing; as vector lines they stay ~30 kB per
#: panel (rasterized, the overlapping translucent lines compress badly, ~400 kB).
MAX_TRACE_WALKERS = 12

#: Bins per axis of the corner plot's histograms.
CORNER_BINS = 30


def figure_traces(trace: Sequence[tuple[str, str, np.ndarray]], thin: int = 1) -> Figure | None:
    """The emcee chain of each parameter against the step after the burn-in, one line per
    walker (a chain that has mixed looks like a flat band); None without a trace."""
    shown = [(n, u, np.asarray(w, dtype=np.float64)) for n, u, w in trace if np.size(w)]
    if not shown:
        return None
    with rc_context(FIGURE_RC):
        fig = Figure(figsize=(FIGURE_WIDTH_IN, 1.5 * len(shown) + 0.8), layout="constrained")
        axes = fig.subplots(len(shown), 1, sharex=True, squeeze=False)[:, 0]
        for ax, (name, unit, walks) in zip(axes, shown, strict=True):
            factor = display_unit(unit)[1] if unit else 1.0
            steps = thin * np.arange(walks.shape[1])
            for walk in walks[:MAX_TRACE_WALKERS]:
                ax.plot(steps, factor * walk, linewidth=0.6, alpha=0.5, color="tab:blue")
            label = name if not unit else f"{name}\n[{display_unit(unit)[0]}]"
            ax.set_ylabel(label)
            ax.grid(True, linewidth=0.4, alpha=0.5)
        axes[-1].set_xlabel("step after the burn-in")
        fig.suptitle("emcee chains (one line per walker)", fontsize=FONT_SIZE + 1)
    return fig


def figure_corner(trace: Sequence[tuple[str, str, np.ndarray]]) -> Figure | None:
    """A corner plot of the posterior samples: each parameter's histogram on the diagonal, each
    pair's 2-D histogram below it; None with fewer than one parameter."""
    shown = [(n, u, np.asarray(w, dtype=np.float64).ravel()) for n, u, w in trace if np.size(w)]
    n = len(shown)
    if n == 0:
        return None
    side = min(FIGURE_WIDTH_IN, 2.2 * n + 0.8)
    with rc_context(FIGURE_RC):
        fig = Figure(figsize=(side, side), layout="constrained")
        axes = fig.subplots(n, n, squeeze=False)
        scaled = [
            (name, unit, (display_unit(unit)[1] if unit else 1.0) * x) for name, unit, x in shown
        ]
        for i, (name_i, unit_i, x_i) in enumerate(scaled):
            for j, (name_j, unit_j, x_j) in enumerate(scaled):
                ax = axes[i, j]
                if j > i:
                    ax.set_visible(False)
                    continue
                if i == j:
                    ax.hist(
                        x_i, bins=CORNER_BINS, color="tab:blue", histtype="stepfilled", alpha=0.6
                    )
                    ax.set_yticks([])
                else:
                    ax.hist2d(x_j, x_i, bins=CORNER_BINS, cmap="Blues", rasterized=True)
                if i == n - 1:
                    ax.set_xlabel(f"{name_j} [{display_unit(unit_j)[0]}]" if unit_j else name_j)
                else:
                    ax.set_xticklabels([])
                if j == 0 and i > 0:
                    ax.set_ylabel(f"{name_i} [{display_unit(unit_i)[0]}]" if unit_i else name_i)
                elif j > 0:
                    ax.set_yticklabels([])
                ax.tick_params(axis="x", labelrotation=45)
        fig.suptitle("posterior samples (emcee)", fontsize=FONT_SIZE + 1)
    return fig


#: The profile panels show Delta chi-square up to this many thresholds (a refit far out, e.g.
#: at a failed evaluation's penalty, would flatten the part that matters).
PROFILE_YMAX_THRESHOLDS = 2.5

#: Room left and right of the refits, in shares of their span, so the interval's ends show.
PROFILE_X_MARGIN = 0.12


def figure_profiles(profiles: Profiles) -> Figure | None:
    """Each profiled parameter's curve, one small panel each: Delta chi-square of the refit with
    the parameter held (points: the refits made), the threshold (dashed), the interval (shaded,
    its ends where the curve reaches the threshold), the estimate, and for comparison the
    parabola through estimate ± 1.96 standard errors at the threshold (dotted). None without a
    curve."""
    shown = [c for c in profiles.curves if np.size(c.values) >= 2]
    if not shown:
        return None
    columns = min(3, len(shown))
    rows = math.ceil(len(shown) / columns)
    threshold = profiles.threshold
    with rc_context(FIGURE_RC):
        fig = Figure(figsize=(FIGURE_WIDTH_IN, 2.9 * rows + 0.5), layout="constrained")
        axes = fig.subplots(rows, columns, squeeze=False).ravel()
        for ax, c in zip(axes, shown, strict=False):
            unit, factor = display_unit(c.unit) if c.unit else ("", 1.0)
            x = factor * np.asarray(c.values, dtype=np.float64)
            y = np.asarray(c.delta_chisqr, dtype=np.float64)
            top = max(
                1.3 * threshold, min(float(np.nanmax(y)), PROFILE_YMAX_THRESHOLDS * threshold)
            )
            if c.interval is not None:
                lo, hi = factor * c.interval[0], factor * c.interval[1]
                ax.axvspan(lo, hi, color="tab:green", alpha=0.12, label="95 % interval")
                for end in (lo, hi):
                    ax.axvline(end, color="tab:green", linewidth=0.9)
            span = float(x.max() - x.min()) or abs(float(x[0])) or 1.0
            left, right = x.min() - PROFILE_X_MARGIN * span, x.max() + PROFILE_X_MARGIN * span
            ax.set_xlim(left, right)
            if c.stderr:
                grid = np.linspace(left, right, 200)
                half = 1.96 * factor * c.stderr
                ax.plot(
                    grid,
                    threshold * ((grid - factor * c.estimate) / half) ** 2,
                    linestyle=":",
                    color="0.45",
                    linewidth=1.0,
                    label="± 1.96 σ parabola",
                )
            ax.plot(x, y, marker="o", markersize=3.5, color="tab:blue", linewidth=1.2,
                    label="profile")  # fmt: skip
            ax.axhline(threshold, color="tab:red", linestyle="--", linewidth=1.0,
                       label=f"threshold {threshold:.3g}")  # fmt: skip
            ax.axvline(factor * c.estimate, color="0.2", linewidth=0.6)
            ax.set_ylim(0.0, top)
            ax.set_xlabel(f"{c.name} [{unit}]" if unit else c.name)
            ax.set_ylabel("Δχ² [1]")
            ax.grid(True, linewidth=0.4, alpha=0.5)
            ax.tick_params(axis="x", labelrotation=30)
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside lower center", ncols=len(handles), frameon=False)
        for ax in axes[len(shown) :]:
            ax.set_visible(False)
        fig.suptitle(
            f"profile likelihood ({100 * profiles.level:g} %: Δχ² threshold {threshold:.3g})",
            fontsize=FONT_SIZE + 1,
        )
    return fig
