"""The HTML report and index: content, escaping, inline figures, no external references."""

from __future__ import annotations

import html
import re

import pytest

from calib.result import ChannelSeries, FitResult
from reports.figures import pretty_unit
from reports.html import (
    FittedValue,
    IndexEntry,
    format_interval,
    format_value,
    render_index,
    render_report,
)

EXTERNAL = ('src="http', "src='http", 'href="http', "href='http", "<link", "<script src", "@import")


def _row(page: str, row_id: str) -> str:
    match = re.search(rf'<tr id="{re.escape(row_id)}"[^>]*>(.*?)</tr>', page, flags=re.DOTALL)
    assert match, f"no row {row_id!r} in the page"
    return match.group(1)


def _cells(row: str) -> list[str]:
    return [re.sub(r"<[^>]+>", "", c).strip() for c in re.findall(r"<td[^>]*>(.*?)</td>", row)]


def _section(page: str, section_id: str) -> str:
    match = re.search(rf'<section id="{section_id}">(.*?)</section>', page, flags=re.DOTALL)
    assert match, f"no section {section_id!r}"
    return match.group(1)


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (None, "—"),
        (45.12345, "45.12"),
        (7.0e6, "7e+06"),
        (-0.000123456, "-0.0001235"),
        (120, "120"),
        (float("inf"), "∞"),
        (float("-inf"), "-∞"),
        (float("nan"), "nan"),
    ],
)
def test_format_value(value: float | None, text: str) -> None:
    assert format_value(value) == text


def test_format_interval() -> None:
    assert format_interval((44.897658, 45.349242)) == "[44.9, 45.35]"
    assert format_interval(None) == "—"


def test_parameter_table_has_name_unit_value_stderr_interval(
    result: FitResult, report_html: str
) -> None:
    for p in result.parameters.values():
        row = _row(report_html, f"param-{p.name}")
        cells = _cells(row)
        if p.vary:  # fitted: name (with description), value, stderr, CI, unit, initial, bounds
            assert cells[0] == p.name + html.escape(p.description)
            assert cells[1:5] == [
                format_value(p.value),
                format_value(p.stderr),
                format_interval(p.ci95),
                html.escape(pretty_unit(p.unit)),
            ]
            assert cells[5] == format_value(p.initial)
            assert cells[6].startswith(p.initial_origin)  # where the start came from
            assert cells[7:9] == [format_value(p.min), format_value(p.max)]
            assert cells[9:11] == [format_value(p.reference), p.source]
        else:  # fixed: name, description, value, unit, bounds, source
            assert 'class="fixed"' in _row_tag(report_html, f"param-{p.name}")
            assert cells[0] == p.name and cells[1] == html.escape(p.description)
            assert cells[2:4] == [format_value(p.value), html.escape(pretty_unit(p.unit))]
            assert cells[4].startswith(p.origin)
            assert cells[5:8] == [format_value(p.min), format_value(p.max), p.source]


def _row_tag(page: str, row_id: str) -> str:
    match = re.search(rf'<tr id="{re.escape(row_id)}"[^>]*>', page)
    assert match, f"no row {row_id!r} in the page"
    return match.group(0)


def test_parameter_row_hand_formatted(report_html: str) -> None:
    # As = 45.12345 +- 0.1152 degC; CI = value +- 1.96 * stderr = [44.8977, 45.3492].
    assert _cells(_row(report_html, "param-As"))[1:5] == ["45.12", "0.1152", "[44.9, 45.35]", "°C"]
    h = _cells(_row(report_html, "param-h"))  # a fixed parameter
    assert h[3] == "W/(m²·K)"
    assert h[1] == "convection &lt;coefficient&gt;"  # autoescaped, not markup


def test_converged_result_has_no_failure_banner(report_html: str) -> None:
    assert "banner converged" in report_html
    assert "banner failed" not in report_html


def test_failed_result_shows_red_banner_with_message(make_result) -> None:
    failed = make_result(status="failed", message="max_nfev reached & no progress", series={})
    page = render_report(failed)
    banner = re.search(r'<div class="banner failed" role="alert">(.*?)</div>', page, re.DOTALL)
    assert banner, "a failed fit must show the red banner"
    assert "FIT FAILED" in banner.group(1)
    assert "max_nfev reached &amp; no progress" in banner.group(1)
    assert "--bad: #b3261e" in page  # the banner colour is defined in the page itself


def test_every_warning_is_listed(result: FitResult, report_html: str) -> None:
    warnings = _section(report_html, "warnings")
    for w in result.warnings:
        assert f"<li>{html.escape(w, quote=False)}</li>" in warnings
    assert "2 warnings" in warnings


def test_no_warnings_says_so(make_result) -> None:
    page = render_report(make_result(warnings=(), series={}))
    assert "No warnings." in _section(page, "warnings")


def test_fit_statistics_with_units(report_html: str) -> None:
    rows = re.findall(r"<tr>(.*?)</tr>", _section(report_html, "statistics"), flags=re.DOTALL)
    table = {cells[0]: cells[1:] for cells in map(_cells, rows) if cells}
    assert table["chi-square"] == ["123.5", "1"]
    assert table["reduced chi-square"] == ["1.023", "1"]
    assert table["AIC"] == ["-512.3", "1"]
    assert table["BIC"] == ["-498.7", "1"]
    assert table["data points (ndata)"] == ["120", "1"]
    assert table["free parameters (nvarys)"] == ["3", "1"]
    assert table["model evaluations (nfev)"] == ["87", "1"]
    assert table["wall time"] == ["3.25", "s"]


def test_metrics_and_noise_in_display_units(report_html: str) -> None:
    session = re.search(
        r'<article class="session" id="fit-wire-run01">(.*?)</article>',
        report_html,
        flags=re.DOTALL,
    )
    assert session
    rows = [_cells(r) for r in re.findall(r"<tr>(.*?)</tr>", session.group(1), re.DOTALL)]
    rows = {r[0]: r for r in rows if r}
    # RMSE 2e-5 m = 0.02 mm; NRMSE 0.05 = 5 %; sigma 1e-5 m = 0.01 mm.
    assert rows["displacement"] == [
        "displacement",
        "mm",
        "0.02",
        "5",
        "0.9876",
        "60",
        "0.01",
        "mm",
        "kalman innovation",
    ]
    assert rows["temperature"][1] == "°C"
    assert rows["temperature"][8] == "sensor data sheet"
    assert "<dt>ambient_c</dt><dd>23</dd>" in session.group(1)


def test_one_inline_svg_per_channel_plus_correlation(result: FitResult, report_html: str) -> None:
    channels = sum(len(series) for series in result.series.values())
    assert report_html.count("<svg") == channels + 1
    sessions = _section(report_html, "sessions") + _section(report_html, "validation")
    assert sessions.count("<svg") == channels
    assert _section(report_html, "correlation").count("<svg") == 1


def test_svg_count_follows_the_stored_series(make_result) -> None:
    one = ChannelSeries("angle", "rad", [0.0, 1.0], [0.0, 0.1], [0.0, 0.12], [0.01, 0.01])
    page = render_report(make_result(series={"wire-run01": {"angle": one}}, correlation={}))
    assert page.count("<svg") == 1
    assert "Fewer than two free parameters" in page


def test_page_is_self_contained(report_html: str) -> None:
    for reference in EXTERNAL:
        assert reference not in report_html
    assert "<?xml" not in report_html and "<!DOCTYPE svg" not in report_html
    assert re.findall(r'\b(?:src|href)="(?!#|data:)', report_html) == []


def test_validation_section_only_when_present(make_result, report_html: str) -> None:
    validation = _section(report_html, "validation")
    assert 'id="validation-wire-run02"' in validation
    assert "wire-run01" not in validation
    page = render_report(make_result(validation={}, series={}))
    assert 'id="validation"' not in page


def test_strong_correlation_is_highlighted(report_html: str) -> None:
    table = _section(report_html, "correlation")
    assert table.count('class="num strong"') == 2  # As-Af and Af-As, not the diagonal
    assert '<td class="num strong">0.970</td>' in table


def test_provenance_lists_hashes_versions_and_command(result: FitResult, report_html: str) -> None:
    provenance = _section(report_html, "provenance")
    for item in result.inputs:
        assert item.sha256 in provenance
        assert item.path in provenance
    for package, version in result.versions.items():
        assert f"<td>{package}</td><td>{version}</td>" in provenance
    assert "<code>calib fit examples/wire --model sma_wire --out out/wire</code>" in provenance


def test_index_links_to_each_report() -> None:
    entries = [
        IndexEntry(
            "wire-run01", "sma_wire", "converged", "wire-run01/report.html", 1.0234, "RMSE 0.02 mm"
        ),
        IndexEntry(
            "cam <b>run</b>",
            "bipennate_rotary",
            "failed",
            "cam run/report.html",
            float("nan"),
            "did not converge",
        ),
    ]
    page = render_index(entries)
    assert '<a href="wire-run01/report.html">wire-run01</a>' in page
    assert '<a href="cam run/report.html">cam &lt;b&gt;run&lt;/b&gt;</a>' in page
    assert "1.023" in page
    assert page.count('<tr class="failed">') == 1
    assert "1 failed" in page
    for reference in EXTERNAL:
        assert reference not in page


def test_index_tabulates_fitted_parameters_with_their_spread() -> None:
    def entry(session: str, status: str, As: float, h: float | None = None) -> IndexEntry:
        fitted = (FittedValue("As", "degC", As, 0.1),) + (
            () if h is None else (FittedValue("h", "W/(m^2*K)", h, None),)
        )
        return IndexEntry(session, "sma_wire", status, "", 1.0, "", fitted=fitted)

    page = render_index([entry("a", "converged", 70.0, 90.0), entry("b", "converged", 72.0),
                         entry("c", "failed", 99.0), IndexEntry("d", "—", "error", "", None, "bad")])  # fmt: skip
    assert "<th>As [degC]</th><th>h [W/(m^2*K)]</th>" in page
    assert '<td class="num">99 ± 0.1</td>' in page  # the failed fit is listed ...
    # ... but not averaged: mean and sample standard deviation of 70 and 72 are 71 and sqrt(2)
    assert '<th class="num">71 ± 1.4 (2)</th>' in page
    assert '<tr><td>a</td><td class="num">70 ± 0.1</td><td class="num">90</td></tr>' in page
    assert "<tr><td>d</td>" not in page  # nothing fitted, no row


def test_empty_index() -> None:
    assert "No sessions." in render_index([])


def test_method_details_are_listed(make_result) -> None:
    info = {
        "emcee": {
            "walkers": 16,
            "acceptance_fraction": 0.3125,
            "posterior": {"h": {"ci95": [95.5, 96.5]}},
        }
    }
    page = render_report(make_result(method_info=info))
    assert "<code>emcee.walkers</code>" in page and ">16<" in page
    assert "<code>emcee.posterior.h.ci95</code>" in page and "[95.5, 96.5]" in page
    assert "method-details" not in render_report(make_result(method_info={}))


def test_the_banner_says_what_the_status_and_the_sampler_say(make_result) -> None:
    short = {"emcee": {"walkers": 16, "steps": 120, "burn": 40, "acceptance_fraction": 0.41,
                       "steps_per_autocorrelation": 4.2, "long_enough": False}}  # fmt: skip
    page = render_report(make_result(method_info=short))
    assert 'class="banner warning"' in page and "Posterior sampled, chain too short" in page
    assert "acceptance fraction 0.41" in page and "4.2 autocorrelation times" in page
    assert "values are posterior medians" in page and "termination condition" not in page
    assert "percentile interval of the emcee chain" in page  # the caption follows the method
    page = render_report(
        make_result(method_info=short | {"emcee": short["emcee"] | {"long_enough": True}})
    )
    assert 'class="banner converged"' in page and ">Posterior sampled<" in page
    blind = make_result(status="not_identified", message="not identified: Mf do(es) not change")
    page = render_report(blind)
    assert (
        'class="banner failed" role="alert">NOT IDENTIFIED' in page
        and "Mf do(es) not change" in page
    )
