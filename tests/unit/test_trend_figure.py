"""The trend figure: a parameter against the fit's date, one series per specimen."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

from matplotlib.dates import num2date

from reports.trend_figure import MIN_SPAN, TrendSeries, figure_trend, trend_svg

T0 = datetime(2026, 12, 17, 11, 0, tzinfo=UTC)


def test_one_fit_shows_the_hours_around_it_not_years():
    fig = figure_trend("Af", "degC", [TrendSeries("W-7", [T0], [80.5], [0.24])])
    ax = fig.axes[0]
    low, high = (num2date(x) for x in ax.get_xlim())
    assert abs((high - low) - MIN_SPAN) < timedelta(seconds=1)
    assert low < T0 < high
    assert ax.get_ylabel() == "Af [°C]"


def test_each_specimen_is_a_series_with_its_error_bars():
    series = [TrendSeries("W-7", [T0, T0 + timedelta(days=3)], [80.5, 81.0], [0.2, None]),
              TrendSeries("W-8", [T0 + timedelta(days=1)], [79.0], [0.5])]  # fmt: skip
    fig = figure_trend("h", "W/(m^2*K)", series)
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["W-7", "W-8"]
    low, high = (num2date(x) for x in ax.get_xlim())
    assert low <= T0 and high >= T0 + timedelta(days=3)  # a longer span is left to matplotlib
    svg = trend_svg("h", "W/(m^2*K)", series)
    assert svg.startswith("<svg") and "W-8" in svg
