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
from collections.abc import Mapping

import numpy as np
from matplotlib import rc_context
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from reports.document import ChannelSeries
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


def plot_overlay(ax: Axes, series: ChannelSeries, label: str) -> Axes:
    """Draw measured samples (points) and the simulation (line) of one channel.

    Parameters
    ----------
    ax : the Axes to draw on.
    series : the channel's time [s], measured and simulated values [channel unit].
    label : legend text of the simulated line, e.g. the model name.

    Returns
    -------
    Axes
        ``ax``, with a legend and axis labels in the displayed units.
    """
    time, measured, simulated, _ = _arrays(series)
    keep = scatter_indices(simulated - measured)
    # The measured points are rasterized: as vector markers each point would cost ~110 bytes of
    # SVG; as one embedded image the panel stays small and the simulated line stays vector.
    ax.plot(
        time[keep],
        measured[keep],
        linestyle="none",
        marker=".",
        markersize=2.5,
        color="0.35",
        label="measured",
        rasterized=True,
    )
    if series.clean is not None:  # the Kalman-smoothed signal, where the cleaning stage ran
        clean = display_unit(series.unit)[1] * np.asarray(series.clean, dtype=np.float64)
        keep = envelope_indices(clean)
        ax.plot(time[keep], clean[keep], color="tab:blue", linewidth=0.9, label="clean (Kalman)")
    keep = envelope_indices(simulated)
    ax.plot(time[keep], simulated[keep], color="tab:red", linewidth=1.4, label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(channel_label(series.channel, series.unit))
    ax.grid(True, linewidth=0.4, alpha=0.5)
    ax.legend(loc="best", fontsize="small", frameon=False)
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
        ``ax``, labelled ``simulated − measured [<displayed unit>]``.
    """
    time, measured, simulated, sigma = _arrays(series)
    residual = simulated - measured
    if sigma.size == time.size and np.any(np.isfinite(sigma) & (sigma > 0)):
        band = np.arange(0, time.size, max(1, math.ceil(time.size / MAX_BAND_POINTS)))
        band = np.union1d(band, [time.size - 1])
        t, s = time[band], sigma[band]
        ax.fill_between(t, -2 * s, 2 * s, color="tab:blue", alpha=0.12, linewidth=0, label="±2σ")
        ax.fill_between(t, -s, s, color="tab:blue", alpha=0.22, linewidth=0, label="±1σ")
    ax.axhline(0.0, color="0.2", linewidth=0.6)
    keep = scatter_indices(residual)
    ax.plot(
        time[keep],
        residual[keep],
        linestyle="none",
        marker=".",
        markersize=2.0,
        alpha=0.7,
        color="tab:red",
        label="simulated − measured",
        rasterized=True,
    )
    unit = display_unit(series.unit)[0]
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"simulated − measured [{unit}]")
    ax.grid(True, linewidth=0.4, alpha=0.5)
    ax.legend(loc="upper right", fontsize="x-small", ncols=3, framealpha=0.8)
    return ax


def figure_channel(series: ChannelSeries, title: str) -> Figure:
    """Return a figure with the overlay of one channel above its residuals (shared time axis)."""
    fig = Figure(figsize=(7.5, 4.8), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2.2, 1.0]})
    plot_overlay(top, series, "simulated")
    top.set_title(title, fontsize="medium")
    top.set_xlabel("")  # shared with the residual panel, labelled there
    plot_residuals(bottom, series)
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
