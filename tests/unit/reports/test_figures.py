"""Figures: display units on the axes, residual sign, noise bands, decimation, inline SVG."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from reports.document import ChannelSeries, InputSeries
from reports.figures import (
    MAX_DISPLAY_POINTS,
    display_unit,
    envelope_indices,
    figure_corner,
    figure_correlation,
    figure_hysteresis,
    figure_session,
    figure_to_svg,
    figure_traces,
    heating_phases,
    plot_overlay,
    plot_residuals,
    scatter_indices,
)

#: Display values are products of float64 samples and a factor; only rounding differs.
RTOL = 1e-12


def _series(channel: str = "displacement", unit: str = "m") -> ChannelSeries:
    # Hand-made: residual simulated - measured = [0.5, 0.0, -1.0] mm.
    return ChannelSeries(
        channel=channel,
        unit=unit,
        time=np.array([0.0, 0.5, 1.0]),
        measured=np.array([1.0e-3, 2.0e-3, 4.0e-3]),
        simulated=np.array([1.5e-3, 2.0e-3, 3.0e-3]),
        sigma=np.array([2.0e-4, 2.0e-4, 2.0e-4]),
    )


def _axes() -> Figure:
    return Figure().subplots()


def _line(ax, label: str):
    lines = [line for line in ax.get_lines() if line.get_label() == label]
    assert len(lines) == 1, f"expected one line labelled {label!r}"
    return lines[0]


@pytest.mark.parametrize(
    ("channel", "unit", "label"),
    [
        ("displacement", "m", "displacement [mm]"),
        ("angle", "rad", "angle [deg]"),
        ("stress", "Pa", "stress [MPa]"),
        ("force", "N", "force [N]"),
        ("temperature", "degC", "temperature [°C]"),
        ("martensite_fraction", "1", "martensite fraction [1]"),
        ("torque", "N*m", "torque [N·m]"),
    ],
)
def test_overlay_labels_show_the_display_unit(channel: str, unit: str, label: str) -> None:
    ax = plot_overlay(_axes(), _series(channel, unit), "sma_wire")
    assert ax.get_ylabel() == label
    assert ax.get_xlabel() == "time [s]"


def test_overlay_draws_measured_and_simulated_in_display_units() -> None:
    ax = plot_overlay(_axes(), _series(), "sma_wire")
    np.testing.assert_allclose(_line(ax, "measured").get_ydata(), [1.0, 2.0, 4.0], rtol=RTOL)
    np.testing.assert_allclose(_line(ax, "sma_wire").get_ydata(), [1.5, 2.0, 3.0], rtol=RTOL)
    assert {t.get_text() for t in ax.get_legend().get_texts()} == {"measured", "sma_wire"}


def test_angle_is_drawn_in_degrees() -> None:
    angles = [math.pi / 2, math.pi]
    series = ChannelSeries(
        channel="angle",
        unit="rad",
        time=[0.0, 1.0],
        measured=angles,
        simulated=[0.0, 0.0],
        sigma=[0.1, 0.1],
    )
    ax = plot_overlay(_axes(), series, "model")
    np.testing.assert_allclose(_line(ax, "measured").get_ydata(), [90.0, 180.0], rtol=RTOL)


def test_residuals_are_simulated_minus_measured() -> None:
    ax = plot_residuals(_axes(), _series())
    line = _line(ax, "simulated − measured")
    np.testing.assert_allclose(line.get_xdata(), [0.0, 0.5, 1.0])
    np.testing.assert_allclose(line.get_ydata(), [0.5, 0.0, -1.0], rtol=RTOL, atol=1e-15)
    assert ax.get_ylabel() == "residual\n[mm]"
    assert ax.get_xlabel() == "time [s]"
    assert ax.get_legend() is not None and "simulated − measured" in [
        t.get_text() for t in ax.get_legend().get_texts()
    ]


def test_residual_bands_are_one_and_two_sigma() -> None:
    ax = plot_residuals(_axes(), _series())
    bands = {c.get_label(): c.get_paths()[0].vertices[:, 1] for c in ax.collections}
    # sigma = 2e-4 m = 0.2 mm
    assert bands["±1σ"].max() == pytest.approx(0.2)
    assert bands["±1σ"].min() == pytest.approx(-0.2)
    assert bands["±2σ"].max() == pytest.approx(0.4)
    assert bands["±2σ"].min() == pytest.approx(-0.4)


def test_no_bands_without_a_usable_sigma() -> None:
    series = _series()
    flat = ChannelSeries(
        channel=series.channel,
        unit=series.unit,
        time=series.time,
        measured=series.measured,
        simulated=series.simulated,
        sigma=np.zeros(3),
    )
    assert len(plot_residuals(_axes(), flat).collections) == 0


CURRENT = InputSeries(
    name="current",
    unit="A",
    time=np.array([0.0, 0.25, 0.75]),
    values=np.array([0.0, 0.65, 0.0]),
    interpolation="hold",
)


def _cleaned(series: ChannelSeries) -> ChannelSeries:
    return dataclasses.replace(series, clean=series.measured + 1e-4)


def test_session_figure_has_an_input_then_three_panels_per_cleaned_channel() -> None:
    series = (_cleaned(_series()), _series("temperature", "degC"))  # temperature not cleaned
    fig = figure_session(series, (CURRENT,), "wire-run01")
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == [
        "current\n[A]",
        "displacement\n[mm]", "residual\n[mm]", "raw −\nclean\n[mm]",
        "temperature\n[°C]", "residual\n[°C]",
    ]  # fmt: skip
    assert all(fig.axes[0].get_shared_x_axes().joined(fig.axes[0], ax) for ax in fig.axes)
    assert [ax.get_xlabel() for ax in fig.axes] == [""] * 5 + ["time [s]"]
    # raw - clean of the displacement is -1e-4 m = -0.1 mm on every sample
    raw = _line(fig.axes[3], "raw − cleaned (Kalman)")
    np.testing.assert_allclose(raw.get_ydata(), -0.1, rtol=1e-9)


def test_heating_is_where_the_input_is_on() -> None:
    phases, what = heating_phases((CURRENT,), (_series(),))
    assert phases == [(0.25, 0.75)] and what == "current on"  # held from 0.25 s to 0.75 s
    rising = heating_phases((), (_series("temperature", "degC"),))
    assert rising == ([(0.0, 1.0)], "temperature rising")  # simulated 1.5, 2, 3: always rising


def test_every_label_fits_its_panel_and_legends_sit_above_the_data() -> None:
    series = (_cleaned(_series()), _series("temperature", "degC"))
    fig = figure_session(series, (CURRENT,), "wire-run01")
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw(renderer)
    for ax in fig.axes:
        label = ax.yaxis.label.get_window_extent(renderer)
        box = ax.get_window_extent(renderer)
        assert label.height <= box.height, f"{ax.get_ylabel()!r} is taller than its panel"
        legend = ax.get_legend()
        if legend is not None:
            assert legend.get_window_extent(renderer).y0 >= box.y1 - 1, "legend over the data"


def test_flagged_samples_are_marked_in_the_overlay() -> None:
    series = dataclasses.replace(
        _series(), flagged_time=np.array([0.25]), flagged_values=np.array([9e-3])
    )
    ax = plot_overlay(_axes(), series, "simulated")
    flagged = _line(ax, "flagged, not fitted (1)")
    assert flagged.get_marker() == "x"
    np.testing.assert_allclose(flagged.get_ydata(), [9.0], rtol=RTOL)


def test_hysteresis_draws_each_channel_against_temperature() -> None:
    temperature = _series("temperature", "degC")
    fig = figure_hysteresis((_series(), _series("force", "N"), temperature), "wire-run01")
    assert [(ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes] == [
        ("temperature [°C]", "displacement [mm]"),
        ("temperature [°C]", "force [N]"),
    ]
    # measured displacement against measured temperature: the same time base, so no interpolation
    measured = _line(fig.axes[0], "measured")
    np.testing.assert_allclose(measured.get_xdata(), temperature.measured, rtol=RTOL)
    np.testing.assert_allclose(measured.get_ydata(), [1.0, 2.0, 4.0], rtol=RTOL)
    assert figure_hysteresis((_series(),), "no temperature") is None


def test_correlation_figure_writes_values_in_cells() -> None:
    correlation = {"As": {"As": 1.0, "Af": 0.97}, "Af": {"As": 0.97, "Af": 1.0}}
    fig = figure_correlation(correlation)
    assert fig is not None
    ax = fig.axes[0]
    assert sorted(t.get_text() for t in ax.texts) == ["0.97", "0.97", "1.00", "1.00"]
    np.testing.assert_array_equal(ax.images[0].get_array(), [[1.0, 0.97], [0.97, 1.0]])
    assert [t.get_text() for t in ax.get_xticklabels()] == ["As", "Af"]


def test_no_correlation_figure_below_two_free_parameters() -> None:
    assert figure_correlation({}) is None
    assert figure_correlation({"As": {"As": 1.0}}) is None


def test_long_series_are_decimated_but_keep_the_outlier(rng: np.random.Generator) -> None:
    n = 100_000
    time = np.linspace(0.0, 100.0, n)
    measured = np.sin(time) + 0.01 * rng.standard_normal(n)
    measured[54_321] += 5.0  # a spike the figure must not hide
    series = ChannelSeries(
        channel="force",
        unit="N",
        time=time,
        measured=measured,
        simulated=np.sin(time),
        sigma=np.full(n, 0.01),
    )
    fig = figure_session((series,), (), "long")
    top, bottom = fig.axes
    for line in [*top.get_lines(), *bottom.get_lines()[1:]]:  # [0] is the zero line
        assert 10 < len(line.get_xdata()) <= MAX_DISPLAY_POINTS
    assert _line(bottom, "simulated − measured").get_ydata().min() == pytest.approx(
        np.sin(time[54_321]) - measured[54_321]
    )


def test_envelope_indices_keep_minimum_and_maximum() -> None:
    values = np.zeros(10_000)
    values[1234], values[8765] = -3.0, 7.0
    keep = envelope_indices(values, 100)
    assert len(keep) <= 100
    assert {1234, 8765} <= set(keep.tolist())
    np.testing.assert_array_equal(envelope_indices(values[:50], 100), np.arange(50))


def test_scatter_indices_ignore_nan_and_stay_within_budget() -> None:
    residual = np.full(5_000, 0.1)
    residual[::7] = np.nan
    residual[4321] = -9.0
    keep = scatter_indices(residual, 500)
    assert len(keep) <= 500
    assert 4321 in keep


def test_display_unit_table() -> None:
    assert display_unit("m") == ("mm", 1e3)
    assert display_unit("rad") == ("deg", pytest.approx(180.0 / math.pi))
    assert display_unit("Pa") == ("MPa", 1e-6)
    assert display_unit("W/(m^2*K)") == ("W/(m²·K)", 1.0)


def test_svg_is_inline_ready_and_ids_do_not_collide() -> None:
    first = figure_to_svg(figure_session((_series(),), (), "a"))
    second = figure_to_svg(figure_session((_series("angle", "rad"),), (), "b"))
    for svg in (first, second):
        assert svg.startswith("<svg") and svg.endswith("</svg>")
        assert "<metadata" not in svg
        ids = set(re.findall(r'id="([^"]+)"', svg))
        references = set(re.findall(r'(?:href="#|url\(#)([^")]+)', svg))
        assert references <= ids, "every reference resolves inside its own figure"
    assert not set(re.findall(r'id="([^"]+)"', first)) & set(re.findall(r'id="([^"]+)"', second))


def test_svg_is_reproducible() -> None:
    assert figure_to_svg(figure_session((_series(),), (CURRENT,), "a")) == figure_to_svg(
        figure_session((_series(),), (CURRENT,), "a")
    )


def _trace(rng: np.random.Generator) -> tuple[tuple[str, str, np.ndarray], ...]:
    """Two parameters, 4 walkers x 50 steps, the second correlated with the first."""
    a = 70.0 + 0.1 * rng.standard_normal((4, 50))
    return (("As", "degC", a), ("CA", "Pa/degC", 9e6 + 1e5 * (a - 70.0)))


def test_trace_figure_has_a_panel_per_parameter_and_a_line_per_walker(rng) -> None:
    fig = figure_traces(_trace(rng), thin=3)
    assert [ax.get_ylabel() for ax in fig.axes] == ["As\n[°C]", "CA\n[Pa/°C]"]
    lines = fig.axes[0].get_lines()
    assert len(lines) == 4  # one per walker
    np.testing.assert_array_equal(lines[0].get_xdata(), 3 * np.arange(50))  # steps, thinned
    assert figure_traces(()) is None


def test_corner_figure_is_a_lower_triangle_of_histograms(rng) -> None:
    fig = figure_corner(_trace(rng))
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert len(fig.axes) == 4 and len(visible) == 3  # 2 diagonal histograms, 1 pair below
    assert visible[-1].get_xlabel() == "CA [Pa/°C]" and visible[1].get_ylabel() == "CA [Pa/°C]"
