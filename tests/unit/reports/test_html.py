"""The HTML report and index: content, escaping, inline figures, no external references."""

from __future__ import annotations

import dataclasses
import html
import re

import pytest

from reports.document import (
    Agreement,
    ChannelCheck,
    ChannelSeries,
    CleanedChannel,
    Detail,
    FittedValue,
    IndexChannel,
    IndexEntry,
    ReportDocument,
    SamplerDiagnostics,
    Sensitivity,
    SensitivityRow,
    Threshold,
    Verdict,
)
from reports.figures import figure_across_sessions, pretty_unit
from reports.html import (
    format_detail,
    format_interval,
    format_value,
    interval_caption,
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
    document: ReportDocument, report_html: str
) -> None:
    for p in document.parameters:
        row = _row(report_html, f"param-{p.name}")
        cells = _cells(row)
        if p.free:  # fitted: name (with description), value, stderr, CI, unit, initial, bounds
            assert cells[0] == p.name + " " + html.escape(p.description)
            assert cells[1:5] == [
                format_value(p.value),
                format_value(p.stderr),
                format_interval(p.ci95),
                html.escape(pretty_unit(p.unit)),
            ]
            # the start with where it came from, the bounds, the reference with its source
            assert cells[5].startswith(format_value(p.initial) + " " + p.initial_origin)
            assert cells[6] == f"[{format_value(p.min)}, {format_value(p.max)}]"
            assert cells[7] == f"{format_value(p.reference)} {p.source}"
        else:  # fixed: name, description, value, unit, bounds, source
            assert 'class="fixed"' in _row_tag(report_html, f"param-{p.name}")
            assert cells[0] == p.name and cells[1] == html.escape(p.description)
            assert cells[2:4] == [format_value(p.value), html.escape(pretty_unit(p.unit))]
            assert cells[4].startswith(p.origin)
            assert cells[5:7] == [f"[{format_value(p.min)}, {format_value(p.max)}]", p.source]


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


def test_failed_result_shows_red_banner_with_message(make_document) -> None:
    failed = make_document(verdict=Verdict("failed", "max_nfev reached & no progress"))
    page = render_report(failed)
    banner = re.search(
        r'<div class="banner failed" id="fit-status" role="alert">(.*?)</div>', page, re.DOTALL
    )
    assert banner, "a failed fit must show the red banner"
    assert "FIT FAILED" in banner.group(1)
    assert "max_nfev reached &amp; no progress" in banner.group(1)
    assert "--bad: #b3261e" in page  # the banner colour is defined in the page itself


def test_every_warning_is_listed(document: ReportDocument, report_html: str) -> None:
    warnings = _section(report_html, "warnings")
    for w in document.warnings:
        assert f"<li>{html.escape(w, quote=False)}</li>" in warnings
    assert "2 warnings" in warnings


def test_no_warnings_says_so(make_document) -> None:
    page = render_report(make_document(warnings=()))
    assert "No warnings." in _section(page, "warnings")


def test_fit_statistics_with_units(report_html: str) -> None:
    rows = re.findall(r"<tr>(.*?)</tr>", _section(report_html, "statistics"), flags=re.DOTALL)
    table = {cells[0]: cells[1:] for cells in map(_cells, rows) if cells}
    assert table["chi-square"] == ["123.5", "1"]
    assert table["reduced chi-square"] == ["1.023", "1"]
    assert table["AIC"] == ["-512.3", "1"]
    assert table["BIC"] == ["-498.7", "1"]
    assert table["data points (ndata)"] == ["120", ""]  # counts carry no unit
    assert table["free parameters (nvarys)"] == ["3", ""]
    assert table["model evaluations (nfev)"] == ["87", ""]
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
        "0.01 kalman innovation",  # the noise with how it was found, in small type below
        "mm",
    ]
    assert rows["temperature"][1] == "°C"
    assert rows["temperature"][6] == "0.5 sensor data sheet"
    assert "<dt>ambient_c</dt><dd>23</dd>" in session.group(1)


def test_one_session_figure_each_a_hysteresis_view_with_temperature_and_correlation(
    document: ReportDocument, report_html: str
) -> None:
    # the fitted session has displacement and temperature: its figure and a hysteresis view;
    # the held-out one has displacement only: its figure
    fitted = re.search(r'<article class="session" id="fit-wire-run01">(.*?)</article>',
                       report_html, re.DOTALL).group(1)  # fmt: skip
    assert re.findall(r'<figure class="(\w+)">', fitted) == ["session", "hysteresis"]
    held = _section(report_html, "validation")
    assert re.findall(r'<figure class="(\w+)">', held) == ["session"]
    assert held.count("<svg") == 1
    assert _section(report_html, "correlation").count("<svg") == 1
    assert report_html.count("<svg") == 4


def test_back_link_to_the_index_only_when_given(make_document) -> None:
    assert "batch index" not in render_report(make_document())
    page = render_report(make_document(index_href="../index.html"))
    assert '<a href="../index.html">← all sessions (batch index)</a>' in page


def test_svg_count_follows_the_stored_series(document: ReportDocument, make_document) -> None:
    one = ChannelSeries(
        channel="angle",
        unit="rad",
        time=[0.0, 1.0],
        measured=[0.0, 0.1],
        simulated=[0.0, 0.12],
        sigma=[0.01, 0.01],
    )
    fitted = dataclasses.replace(document.sessions[0], series=(one,))
    page = render_report(make_document(sessions=(fitted,), correlation={}))
    assert page.count("<svg") == 1
    assert "Fewer than two free parameters" in page


def test_page_is_self_contained(report_html: str) -> None:
    for reference in EXTERNAL:
        assert reference not in report_html
    assert "<?xml" not in report_html and "<!DOCTYPE svg" not in report_html
    assert re.findall(r'\b(?:src|href)="(?!#|data:)', report_html) == []


def test_validation_section_only_when_present(make_document, report_html: str) -> None:
    validation = _section(report_html, "validation")
    assert 'id="validation-wire-run02"' in validation
    assert "wire-run01" not in validation
    page = render_report(make_document(validation=()))
    assert 'id="validation"' not in page


def test_strong_correlation_is_highlighted(report_html: str) -> None:
    table = _section(report_html, "correlation")
    assert table.count('class="num strong"') == 2  # As-Af and Af-As, not the diagonal
    assert '<td class="num strong">0.970</td>' in table


def test_provenance_lists_hashes_versions_and_command(
    document: ReportDocument, report_html: str
) -> None:
    provenance = _section(report_html, "provenance")
    for item in document.provenance.inputs:
        assert item.sha256 in provenance
        assert item.path in provenance
    versions = re.findall(r"<tr><td>([^<]+)</td><td>([^<]+)</td></tr>", provenance)
    assert versions[1:] == sorted(document.provenance.versions)  # after the model's own row
    for package, version in document.provenance.versions:
        assert f"<td>{package}</td><td>{version}</td>" in provenance
    assert "<code>calib fit examples/wire --model sma_wire --out out/wire</code>" in provenance


def test_index_links_to_each_report() -> None:
    entries = [
        IndexEntry(
            session="wire-run01",
            model="sma_wire",
            status="converged",
            report_href="wire-run01/report.html",
            redchi=1.0234,
            summary="RMSE 0.02 mm",
        ),
        IndexEntry(
            session="cam <b>run</b>",
            model="bipennate_rotary",
            status="failed",
            report_href="cam run/report.html",
            redchi=float("nan"),
            summary="did not converge",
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
        fitted = (FittedValue(name="As", unit="degC", value=As, stderr=0.1),) + (
            () if h is None else (FittedValue(name="h", unit="W/(m^2*K)", value=h, stderr=None),)
        )
        return IndexEntry(
            session=session,
            model="sma_wire",
            status=status,
            report_href="",
            redchi=1.0,
            summary="",
            fitted=fitted,
        )

    page = render_index(
        [
            entry("a", "converged", 70.0, 90.0),
            entry("b", "converged", 72.0),
            entry("c", "failed", 99.0),
            IndexEntry(
                session="d", model="—", status="error", report_href="", redchi=None, summary="bad"
            ),
        ]
    )
    assert "<th>As [°C]</th><th>h [W/(m²·K)]</th>" in page
    assert '<td class="num">99 ± 0.1</td>' in page  # the failed fit is listed ...
    # ... but not averaged: mean and sample standard deviation of 70 and 72 are 71 and sqrt(2)
    assert '<th class="num">71 ± 1.4 (2)</th>' in page
    assert '<tr><td>a</td><td class="num">70 ± 0.1</td><td class="num">90</td></tr>' in page
    assert "<tr><td>d</td>" not in page  # nothing fitted, no row


def test_index_shows_the_session_field_beside_the_path() -> None:
    # the row is named by its path below ROOT; its session: field (escaped) stands beside it,
    # and is not repeated when the two are the same
    common = {"model": "sma_wire", "status": "converged", "redchi": 1.0, "summary": ""}
    page = render_index(
        [
            IndexEntry(
                session="day1/w1", report_href="day1/w1/report.html", label="w<1>", **common
            ),
            IndexEntry(session="w2", report_href="w2/report.html", label="w2", **common),
        ]
    )
    assert '<span class="label">session: w&lt;1&gt;</span>' in page
    assert page.count('class="label"') == 1


def test_empty_index() -> None:
    assert "No sessions." in render_index([])


def test_method_details_are_listed(make_document) -> None:
    details = (
        Detail("emcee.walkers", 16),
        Detail("emcee.acceptance_fraction", 0.3125),
        Detail("emcee.autocorrelation_steps", None),
        Detail("emcee.posterior.h.ci95", (95.5, 96.5)),
        Detail("start.notes", ("s1: no loop", "s2: As 70.5")),
    )
    page = render_report(make_document(method_details=details))
    assert "<code>emcee.walkers</code>" in page and ">16<" in page
    assert "<code>emcee.posterior.h.ci95</code>" in page and "[95.5, 96.5]" in page
    assert '<code>emcee.autocorrelation_steps</code></td><td class="num">—<' in page
    assert "[s1: no loop, s2: As 70.5]" in page
    assert 'class="statistics method-details"' not in render_report(
        make_document(method_details=())
    )


@pytest.mark.parametrize(
    ("value", "text"),
    [(None, "—"), (16, "16"), (0.3125, "0.3125"), ("tangent", "tangent"), ((1, 2.5, "x"), "[1, 2.5, x]"), ((), "[]")],
)  # fmt: skip
def test_format_detail(value, text: str) -> None:
    assert format_detail(value) == text


def _banner(page: str) -> str:
    match = re.search(
        r'<div class="banner ([a-z]+)[^"]*" id="fit-status"[^>]*>(.*?)</div>', page, re.DOTALL
    )
    assert match, "no banner"
    return match.group(1) + ": " + re.sub(r"<[^>]+>", " ", match.group(2)).strip()


def test_sampler_banner_says_whether_the_chain_is_long_enough(make_document) -> None:
    short = SamplerDiagnostics(
        walkers=16,
        acceptance_fraction=0.587,
        kept_steps=200,
        steps_per_autocorrelation=12.1,
        long_enough=False,
    )
    page = render_report(make_document(verdict=Verdict("converged", "ok", short)))
    assert _banner(page) == (
        "warning: Posterior sampled, chain too short emcee, 16 walkers; acceptance fraction 0.59; "
        "200 kept steps per walker; 12.1 autocorrelation times; chain length not shown to be "
        "enough (emcee asks for 50 autocorrelation times); values are posterior medians"
    )
    long = SamplerDiagnostics(
        walkers=32,
        acceptance_fraction=0.3,
        kept_steps=400,
        steps_per_autocorrelation=None,
        long_enough=True,
    )  # no autocorrelation time
    page = render_report(make_document(verdict=Verdict("converged", "ok", long)))
    assert _banner(page) == (
        "converged: Posterior sampled emcee, 32 walkers; acceptance fraction 0.30; 400 kept "
        "steps per walker; long enough (emcee asks for 50 autocorrelation times); values are "
        "posterior medians"
    )
    page = render_report(make_document(verdict=Verdict("not_identified", "h & CA", long)))
    assert _banner(page).startswith("failed: NOT IDENTIFIED") and "h &amp; CA" in page


def test_interval_caption_follows_the_method(make_document) -> None:
    assert "emcee chain" in interval_caption("posterior")
    assert "profile-likelihood" in interval_caption("profile")
    assert "estimate ± 1.96 standard errors)" in interval_caption("standard_error")
    page = render_report(make_document(intervals="profile"))
    assert interval_caption("profile") in re.sub(r"\s+", " ", _section(page, "parameters"))


def _table_rows(page: str, table_class: str) -> list[list[str]]:
    match = re.search(rf'<table class="{table_class}">(.*?)</table>', page, flags=re.DOTALL)
    assert match, f"no table {table_class!r}"
    rows = re.findall(r"<tr>(.*?)</tr>", match.group(1).split("</thead>")[-1], flags=re.DOTALL)
    return [_cells(r) for r in rows]


def test_cleaning_rows_and_sensitivity(document: ReportDocument, make_document) -> None:
    cleaned = CleanedChannel(
        channel="displacement",
        unit="m",
        model="random_walk",
        states=("level", "rate"),
        measurement_sigma=2.0e-5,
        measurement_sigma_method="quiet segment",
        densities=(("level", 1e-6), ("rate", 2.5e-3)),
        density_method="likelihood",
        samples=600,
        outliers=3,
        missing=1,
        level_changes=0,
        path="fast",
    )
    fitted = dataclasses.replace(document.sessions[0], series=(), cleaning=(cleaned,))
    sensitivity = Sensitivity(
        ("cleaning off", "process noise x2"),
        (
            SensitivityRow(name="As", unit="degC", value=45.0, stderr=0.5, refits=(45.25, None)),
            SensitivityRow(
                name="h", unit="W/(m^2*K)", value=55.0, stderr=None, refits=(56.0, 54.0)
            ),
        ),
    )
    page = render_report(
        make_document(sessions=(fitted,), sensitivity=sensitivity, cleaning_enabled=True)
    )
    assert _table_rows(page, "metrics cleaning") == [
        ["displacement", "random_walk (level, rate)", "0.02 quiet segment", "mm",
         "level 1e-06, rate 0.0025 likelihood", "600", "3", "1", "0", "fast"],
    ]  # fmt: skip
    assert _table_rows(page, "statistics sensitivity") == [
        ["As", "°C", "45", "45.25 (+0.50 σ)", "—"],
        ["h", "W/(m²·K)", "55", "56", "54"],
    ]
    assert "<th>cleaning off</th><th>process noise x2</th>" in page
    assert "--no-clean" not in page
    assert "--no-clean" in render_report(make_document(cleaning_enabled=False))
    assert "sensitivity" not in render_report(make_document())


def _check(session: str, role: str, mark: str, reasons: tuple[str, ...] = ()) -> ChannelCheck:
    return ChannelCheck(
        session=session,
        role=role,
        channel="displacement",
        unit="m",
        rmse=1.29e-5,
        sigma=5.4e-6,
        nrmse=0.004,
        redchi=5.71,
        n=100,
        mark=mark,
        reasons=reasons,
    )


THRESHOLDS = (
    Threshold(metric="NRMSE", limit=0.05, unit="1", reason="visible by eye"),
    Threshold(metric="reduced χ²", limit=2.0, unit="1", reason="beyond the noise"),
)


def test_verdict_comes_first_with_marks_limits_and_a_held_out_warning(make_document) -> None:
    agreement = Agreement(
        (_check("run01", "fit", "pass"), _check("run02", "validation", "warn", ("χ² 5.71 > 2",))),
        THRESHOLDS,
    )
    page = render_report(make_document(agreement=agreement))
    assert page.index('id="verdict"') < page.index('id="warnings"') < page.index('id="parameters"')
    verdict = _section(page, "verdict")
    assert re.search(
        r'class="banner headline failed"[^>]*>Held-out data not predicted within the noise: '
        r"run02 displacement</div>",
        verdict,
    )
    rows = re.findall(r'<tr class="(\w+)">(.*?)</tr>', verdict, flags=re.DOTALL)
    assert [(mark, _cells(row)) for mark, row in rows] == [
        ("pass", ["run01", "displacement", "0.4", "5.71", "0.0129", "0.0054", "mm", "✓ pass"]),
        ("warn", ["run02", "displacement", "0.4", "5.71", "0.0129", "0.0054", "mm",
                  "✗ warning χ² 5.71 &gt; 2"]),
    ]  # fmt: skip
    assert "Held-out sessions" in verdict and "<strong>NRMSE ≤ 5 %</strong>" in verdict
    assert "<strong>reduced χ² ≤ 2</strong> (beyond the noise)" in verdict


def test_verdict_headline_all_within_or_look_at(make_document) -> None:
    fine = Agreement((_check("run01", "fit", "pass"), _check("run02", "validation", "pass")))
    verdict = _section(render_report(make_document(agreement=fine)), "verdict")
    assert "all 2 channels of 1 fitted and 1 held-out sessions within the limits below" in verdict
    look = Agreement((_check("run01", "fit", "look", ("NRMSE 7 % > 5 %",)),))
    verdict = _section(render_report(make_document(agreement=look)), "verdict")
    assert 'class="banner headline warning"' in verdict and "Look at: run01 displacement" in verdict


def test_index_shows_the_verdict_per_channel_the_error_and_a_figure_across_sessions() -> None:
    def entry(session: str, status: str, As: float, channels=(), message="") -> IndexEntry:
        return IndexEntry(
            session=session,
            model="sma_wire",
            status=status,
            report_href=f"{session}/report.html",
            redchi=1.0,
            summary=f"As = {As} °C",
            fitted=(FittedValue(name="As", unit="degC", value=As, stderr=0.1),),
            message=message,
            channels=channels,
        )

    fine = IndexChannel(channel="displacement", nrmse=0.0013, redchi=0.906, mark="pass")
    off = IndexChannel(channel="force", nrmse=0.07, redchi=3.1, mark="look")
    page = render_index(
        [
            entry("a", "converged", 70.0, (fine,), "ftol"),
            entry("b", "converged", 71.0, (fine, off)),
            entry("c", "failed", 99.0, (), "max_nfev reached"),
        ]
    )
    index = page.split('<table class="parameters">')[0]  # the session table, not the parameters
    found = map(_cells, re.findall(r"<tr[^>]*>(.*?)</tr>", index, re.DOTALL))
    rows = {r[0]: r for r in found if r}  # the header row has no <td>
    assert rows["a"][:4] == ["a", "converged", "✓ pass", "displacement 0.13 % · χ² 0.906"]
    assert rows["b"][2] == "⚠ look at this"  # the worst channel's mark
    assert rows["b"][3] == "displacement 0.13 % · χ² 0.906force 7 % · χ² 3.1"
    assert rows["c"][2] == "—" and "max_nfev reached" in rows["c"][6]  # the error is shown
    assert "ftol" not in page  # a converged fit's message is no news
    assert page.count('<figure class="across">') == 1 and page.count("<svg") == 1


def test_across_sessions_figure_has_a_panel_per_parameter_with_two_sessions() -> None:
    fig = figure_across_sessions(
        [
            ("As", "degC", [("a", 70.0, 0.1, True), ("b", 71.0, None, False)]),
            ("h", "W/(m^2*K)", [("a", 96.0, 0.01, True), ("b", 95.0, 0.02, True)]),
            ("CM", "Pa/degC", [("a", 7e6, 1e5, True)]),  # one session: nothing to compare
        ]
    )
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_ylabel() for ax in visible] == ["As [°C]", "h [W/(m²·K)]"]
    assert [t.get_text() for t in visible[0].get_xticklabels()] == ["a", "b"]
    assert figure_across_sessions([("CM", "Pa/degC", [("a", 7e6, 1e5, True)])]) is None


def test_refits_that_repeat_the_main_fit_are_named_not_tabulated(make_document) -> None:
    # older fit.json files hold process-noise refits equal to the main fit to the last bit
    sensitivity = Sensitivity(
        ("cleaning off", "process noise x0.5", "process noise x2"),
        (
            SensitivityRow(name="As", unit="degC", value=45.0, stderr=0.5, refits=(45.25, 45.0, 45.0)),
            SensitivityRow(name="h", unit="W/(m^2*K)", value=55.0, stderr=1.0, refits=(56.0, 55.0, 55.0)),
        ),
    )  # fmt: skip
    page = render_report(make_document(sensitivity=sensitivity, cleaning_enabled=True))
    assert _table_rows(page, "statistics sensitivity") == [
        ["As", "°C", "45", "45.25 (+0.50 σ)"],
        ["h", "W/(m²·K)", "55", "56 (+1.00 σ)"],
    ]
    assert "<th>process noise" not in page
    assert (
        "process noise x0.5, process noise x2: the same values as the main fit, to the last digit"
        in page
    )
    only_same = Sensitivity(("process noise x2",), (sensitivity.rows[0].__class__(
        name="As", unit="degC", value=45.0, stderr=0.5, refits=(45.0,)),))  # fmt: skip
    page = render_report(make_document(sensitivity=only_same, cleaning_enabled=True))
    assert "Cleaning sensitivity: process noise x2: the same values" in page
    assert 'class="statistics sensitivity"' not in page


def test_autocorrelation_table_of_an_emcee_fit(make_document) -> None:
    sampler = SamplerDiagnostics(
        walkers=16,
        acceptance_fraction=0.5,
        kept_steps=400,
        steps_per_autocorrelation=16.0,
        long_enough=False,
        autocorrelation=(("As", 25.0), ("Af", None)),
    )
    page = render_report(make_document(verdict=Verdict("converged", "ok", sampler)))
    # 400 kept steps over tau = 25 steps: 16 autocorrelation times
    assert _table_rows(page, "statistics autocorrelation") == [["As", "25", "16"], ["Af", "—", "—"]]
    assert "autocorrelation" not in _section(render_report(make_document()), "statistics")


def test_provenance_says_when_where_and_from_which_folder(make_document, document) -> None:
    run = (("date", "2026-12-17T09:00:00+00:00"), ("host", "lab-pc"), ("cwd", "/data/wires"))
    provenance = dataclasses.replace(document.provenance, run=run)
    section = _section(render_report(make_document(provenance=provenance)), "provenance")
    assert (
        "<dt>host</dt><dd>lab-pc</dd>" in section and "<dt>cwd</dt><dd>/data/wires</dd>" in section
    )
    assert "does not say when" in _section(render_report(make_document()), "provenance")


def test_title_and_heading_name_the_fitted_and_the_held_out_sessions(report_html: str) -> None:
    assert "<h1>wire-run01 · held out: wire-run02</h1>" in report_html
    assert "<title>wire-run01 · held out: wire-run02: sma_wire calibration" in report_html
