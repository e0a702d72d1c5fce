"""FitResult -> ReportDocument: what the report shows, read from a hand-made result."""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np
import pytest
from smacal_testing import EXAMPLES

from calib.batch import BatchEntry, index_entries
from calib.catalog import FitRow
from calib.catalog import ParameterRow as CatalogParameter
from calib.report_document import NRMSE_LIMIT, REDCHI_LIMIT, channel_redchi, report_document
from calib.report_sessions import read_session_extras
from calib.result import (
    ChannelMetrics,
    ChannelSeries,
    FitResult,
    InputFile,
    NoiseSetting,
    ParameterEstimate,
)
from calib.result_records import EmceeDiagnostics
from calib.terminal import print_result
from calib.versions import run_context, software_versions
from ingest.session import load_session
from reports import document as doc

EMCEE = {
    "walkers": 16, "steps": 300, "burn": 100, "seed": 0, "workers": 1, "samples_kept": 3200,
    "acceptance_fraction": 0.594, "autocorrelation_steps": None,
    "steps_per_autocorrelation": None, "long_enough": False,
    "posterior": {"As": {"median": 70.5, "sigma68": 0.01, "ci95": [70.48, 70.52]}},
}  # fmt: skip
CHANNEL_REPORT = {
    "channel": "displacement", "unit": "m", "model": "rate", "states": ["value", "rate"],
    "measurement_sigma": 5.4e-06, "measurement_sigma_method": "quiet segment 0..1 s",
    "densities": {"value": 1.03e-07}, "density_method": "maximum likelihood", "gate_chi2": 23.9,
    "max_spike_run": 3, "samples": 3, "outliers": 1, "missing": 0, "level_changes": 1,
    "log_likelihood": 17.5, "raw_minus_clean_rms": 4.7e-06, "path": "numba fast path",
}  # fmt: skip


def _estimate(name: str, vary: bool, stderr: float | None) -> ParameterEstimate:
    return ParameterEstimate(
        name=name,
        unit="degC",
        value=70.5,
        stderr=stderr,
        ci95=None if stderr is None else (70.0, 71.0),
        min=-50.0,
        max=math.inf,
        vary=vary,
        initial=68.0,
        reference=69.0,
        source="Dynalloy",
        description="austenite start",
        origin="fitted" if vary else "default",
        initial_origin="data start",
        initial_source="tangent method (s1)",
    )


@pytest.fixture
def result() -> FitResult:
    series = ChannelSeries(
        channel="displacement",
        unit="m",
        time=np.arange(3.0),
        measured=np.ones(3),
        simulated=np.ones(3),
        sigma=np.full(3, 1e-5),
    )
    return FitResult(
        status="converged",
        message="ok",
        model="sma_wire",
        model_version="1",
        method="least_squares",
        parameters={"As": _estimate("As", True, 0.25), "h": _estimate("h", False, None)},
        correlation={"As": {"As": 1.0}},
        metrics={"s1": {"displacement": ChannelMetrics(rmse=1e-5, nrmse=0.01, r2=0.99, n=3)}},
        validation={"s2": {"force": ChannelMetrics(rmse=0.1, nrmse=0.02, r2=0.9, n=3)}},
        chisqr=3.0,
        redchi=1.5,
        aic=-1.0,
        bic=2.0,
        ndata=3,
        nvarys=1,
        nfev=12,
        wall_s=0.5,
        warnings=("h is at its bound",),
        inputs=(InputFile("s1/log.csv", "ab" * 32),),
        versions={"numpy": "2.1", "lmfit": "1.3"},
        command="calib fit s1 --out o",
        noise={
            "s1": {
                "displacement": NoiseSetting(1e-5, "m", "estimated"),
                "temperature": NoiseSetting(0.5, "degC", "manifest"),
            },
            "s2": {"force": NoiseSetting(0.1, "N", "estimated")},
        },
        series={"s1": {"displacement": series}},
        sessions={
            "s1": {"path": "s1", "ambient_c": 23.0, "geometry": {"wire": {"d": 1}}, "role": "fit"},
            "s2": {"path": "s2", "description": None, "blocked": True, "role": "validation"},
            "s3": {"path": "s3", "role": "fit"},
        },
        method_info={
            "global_start": {
                "method": "differential_evolution",
                "nfev": 9180,
                "seed": 0,
                "chisqr": None,
            },
            "identification": {
                "identified": True,
                "unmoved": False,
                "insensitive": ["Ms"],
                "confounded": [],
                "rank": None,
                "nvarys": 1,
            },
            "start": {"requested": "auto", "method": "tangent", "values": {"As": 67.6}},
        },
        cleaning={
            "enabled": True,
            "sessions": {
                "s1": {
                    "enabled": True,
                    "resample_method": None,
                    "channels": {"displacement": CHANNEL_REPORT},
                }
            },
            "sensitivity_method": "least_squares",
            "sensitivity": {"cleaning off": {"As": 71.0}, "process noise x2": {}},
        },
    )


def test_parameters_statistics_and_provenance(result: FitResult) -> None:
    document = report_document(result)
    assert document.parameters[0] == doc.ParameterRow(
        name="As",
        description="austenite start",
        value=70.5,
        stderr=0.25,
        ci95=(70.0, 71.0),
        unit="degC",
        initial=68.0,
        initial_origin="data start",
        initial_source="tangent method (s1)",
        min=-50.0,
        max=math.inf,
        free=True,
        reference=69.0,
        source="Dynalloy",
        origin="fitted",
        interval_method="estimate ± 1.96 standard errors",
    )
    assert [p.free for p in document.parameters] == [True, False]
    assert document.statistics == doc.FitStatistics(
        chisqr=3.0, redchi=1.5, aic=-1.0, bic=2.0, ndata=3, nvarys=1, nfev=12, wall_s=0.5
    )
    assert document.verdict == doc.Verdict("converged", "ok", None)
    assert document.intervals == "standard_error"
    assert document.warnings == ("h is at its bound",)
    assert document.provenance == doc.Provenance(
        (doc.InputFile("s1/log.csv", "ab" * 32),),
        (("numpy", "2.1"), ("lmfit", "1.3")),
        "calib fit s1 --out o",
    )


def test_method_details_are_dotted_rows_in_the_recorded_order(result: FitResult) -> None:
    rows = [(d.key, d.value) for d in report_document(result).method_details]
    assert rows == [
        ("global_start.method", "differential_evolution"),
        ("global_start.nfev", 9180),
        ("global_start.seed", 0),
        ("global_start.chisqr", None),
        ("identification.identified", "True"),
        ("identification.unmoved", "False"),
        ("identification.insensitive", ("Ms",)),
        ("identification.confounded", ()),
        ("identification.rank", None),
        ("identification.nvarys", 1),
        ("start.requested", "auto"),
        ("start.method", "tangent"),
        ("start.values.As", 67.6),
    ]


def test_sessions_fitted_first_then_the_held_out_ones(result: FitResult) -> None:
    document = report_document(result)
    assert [s.name for s in document.sessions] == ["s1", "s3"]  # s2 is held out
    assert [s.name for s in document.validation] == ["s2"]
    s1 = document.sessions[0]
    assert [(c.channel, c.unit) for c in s1.channels] == [
        ("displacement", "m"), ("temperature", "degC")  # the unit of the noise setting
    ]  # fmt: skip
    assert s1.channels[1].metrics is None and s1.channels[1].noise.method == "manifest"
    assert [s.channel for s in s1.series] == ["displacement"]
    assert [(d.key, d.value) for d in s1.metadata] == [
        ("path", "s1"), ("ambient_c", 23.0), ("geometry.wire.d", 1), ("role", "fit")
    ]  # fmt: skip
    s2 = document.validation[0]
    assert [(d.key, d.value) for d in s2.metadata][1:3] == [("description", "None"),
                                                            ("blocked", "True")]  # fmt: skip
    assert s2.channels == (
        doc.ChannelRow(
            channel="force",
            unit="N",
            metrics=doc.ChannelMetrics(rmse=0.1, nrmse=0.02, r2=0.9, n=3),
            noise=doc.NoiseSetting(0.1, "N", "estimated"),
        ),
    )


def test_cleaning_and_its_sensitivity(result: FitResult) -> None:
    document = report_document(result)
    assert document.cleaning_enabled is True
    (cleaned,) = document.sessions[0].cleaning
    assert cleaned == doc.CleanedChannel(
        channel="displacement",
        unit="m",
        model="rate",
        states=("value", "rate"),
        measurement_sigma=5.4e-06,
        measurement_sigma_method="quiet segment 0..1 s",
        densities=(("value", 1.03e-07),),
        density_method="maximum likelihood",
        samples=3,
        outliers=1,
        missing=0,
        level_changes=1,
        path="numba fast path",
    )
    assert document.sessions[1].cleaning == ()
    assert document.sensitivity == doc.Sensitivity(
        ("cleaning off", "process noise x2"),
        (
            doc.SensitivityRow(
                name="As", unit="degC", value=70.5, stderr=0.25, refits=(71.0, None)
            ),
        ),  # free parameters only
    )
    bare = report_document(dataclasses.replace(result, cleaning={}))
    assert bare.cleaning_enabled is None and bare.sensitivity == doc.Sensitivity()


def test_sampler_and_profile_intervals(result: FitResult) -> None:
    sampled = report_document(dataclasses.replace(result, method_info={"emcee": EMCEE}))
    assert sampled.verdict.sampler == doc.SamplerDiagnostics(
        walkers=16,
        acceptance_fraction=0.594,
        kept_steps=200,
        steps_per_autocorrelation=None,
        long_enough=False,
    )
    assert sampled.intervals == "posterior"
    profiled = {"profile_ci95": {"As": [70.1, 70.9]}}
    assert report_document(dataclasses.replace(result, method_info=profiled)).intervals == "profile"
    no_profile = {"profile_ci95": {}, "profile_ci95_error": "As: no minimum"}
    document = report_document(dataclasses.replace(result, method_info=no_profile))
    assert document.intervals == "standard_error"
    assert [d.key for d in document.method_details] == ["profile_ci95_error"]  # {} lists nothing


# --- the verdict block -----------------------------------------------------------------------

N_VERDICT = 2000  # samples per synthetic channel: chi-square/n of pure noise is 1 ± 0.03
NOISE_M = 5.4e-6  # [m] the displacement noise of the wire examples (their Kalman sigma)
SWING_M = 4e-3  # [m] the measured range of a wire stroke (wire-bias-spring moves ~4 mm)


def _noisy_series(rng: np.random.Generator, offset_sigmas: float) -> ChannelSeries:
    """A stroke measured with white noise of NOISE_M, simulated ``offset_sigmas`` noise sigmas off."""
    time = np.linspace(0.0, 10.0, N_VERDICT)
    truth = 0.5 * SWING_M * (1.0 - np.cos(time))
    measured = truth + rng.normal(0.0, NOISE_M, N_VERDICT)
    return ChannelSeries(
        channel="displacement",
        unit="m",
        time=time,
        measured=measured,
        simulated=truth + offset_sigmas * NOISE_M,
        sigma=np.full(N_VERDICT, NOISE_M),
    )


def _with_series(result: FitResult, fitted: ChannelSeries, held_out: ChannelSeries) -> FitResult:
    def metrics(s: ChannelSeries) -> ChannelMetrics:
        r = s.simulated - s.measured
        rmse = float(np.sqrt(np.mean(r**2)))
        return ChannelMetrics(rmse=rmse, nrmse=rmse / np.ptp(s.measured), r2=0.99, n=r.size)

    return dataclasses.replace(
        result,
        metrics={"s1": {"displacement": metrics(fitted)}},
        validation={"s2": {"displacement": metrics(held_out)}},
        series={"s1": {"displacement": fitted}, "s2": {"displacement": held_out}},
        noise={
            "s1": {"displacement": NoiseSetting(NOISE_M, "m", "Kalman")},
            "s2": {"displacement": NoiseSetting(NOISE_M, "m", "Kalman")},
        },
    )


def test_channel_redchi_is_the_mean_squared_residual_in_noise_units() -> None:
    series = ChannelSeries(
        channel="x",
        unit="m",
        time=np.arange(4.0),
        measured=np.zeros(4),
        simulated=np.array([2.0, -2.0, 2.0, np.nan]),  # a NaN sample is left out
        sigma=np.array([1.0, 1.0, 1.0, 1.0]),
    )
    assert channel_redchi(series) == 4.0  # (2 / 1)^2 on each finite sample
    assert channel_redchi(dataclasses.replace(series, sigma=np.zeros(4))) is None


def test_a_held_out_misfit_beyond_the_noise_is_a_warning(
    result: FitResult, rng: np.random.Generator
) -> None:
    # the fitted session is the noise itself; the held-out one is predicted 3 sigma off, which
    # is a reduced chi-square of 1 + 9 = 10 (the issue's case: 0.0129 mm RMSE on 0.0054 mm noise)
    document = report_document(
        _with_series(result, _noisy_series(rng, 0.0), _noisy_series(rng, 3.0))
    )
    fit, held = document.agreement.checks
    assert (fit.session, fit.role, fit.mark) == ("s1", "fit", "pass")
    assert fit.redchi == pytest.approx(1.0, abs=5 * math.sqrt(2 / N_VERDICT))
    assert (held.session, held.role, held.mark) == ("s2", "validation", "warn")
    assert held.redchi == pytest.approx(10.0, abs=5 * math.sqrt(2 * 19 / N_VERDICT))
    assert held.nrmse < NRMSE_LIMIT  # 16 um on a 4 mm stroke: only the noise scale shows it
    assert [w for w in document.warnings if w.startswith("held-out session s2")] == [
        f"held-out session s2, displacement: reduced χ² {held.redchi:.3g} > {REDCHI_LIMIT:g}: "
        f"residuals {math.sqrt(held.redchi):.2g} σ RMS: the calibration does not predict this "
        "session within its noise"
    ]
    assert [t.limit for t in document.agreement.thresholds] == [NRMSE_LIMIT, REDCHI_LIMIT]


def test_a_fitted_misfit_is_marked_to_look_at_not_warned(
    result: FitResult, rng: np.random.Generator
) -> None:
    document = report_document(
        _with_series(result, _noisy_series(rng, 3.0), _noisy_series(rng, 0.0))
    )
    fit, held = document.agreement.checks
    assert (fit.mark, held.mark) == ("look", "pass")
    assert not any(w.startswith("held-out") for w in document.warnings)


def test_channels_without_series_are_judged_by_nrmse_alone(result: FitResult) -> None:
    # the fixture: s1 displacement has a series and 1 % NRMSE; s2 force has no series, 2 %
    checks = {(c.session, c.channel): c for c in report_document(result).agreement.checks}
    assert checks["s2", "force"].redchi is None and checks["s2", "force"].mark == "pass"
    wide = dataclasses.replace(
        result, validation={"s2": {"force": ChannelMetrics(rmse=1, nrmse=0.2, r2=0.1, n=3)}}
    )
    (held,) = [c for c in report_document(wide).agreement.checks if c.role == "validation"]
    assert held.mark == "warn" and held.reasons == ("NRMSE 20 % > 5 %",)


# --- what the report reads back from the session folder ----------------------------------------


def _example_result(result: FitResult, drop: list[int]) -> tuple[FitResult, np.ndarray]:
    """``result`` fitted on the wire-blocked example's force, with samples ``drop`` left out."""
    folder = EXAMPLES / "wire-blocked"
    trace = load_session(folder).recording["force"]
    keep = np.setdiff1d(np.arange(trace.time.size), drop)
    series = ChannelSeries(
        channel="force",
        unit="N",
        time=trace.time[keep],
        measured=trace.values[keep],
        simulated=trace.values[keep],
        sigma=np.full(keep.size, 0.02),
    )
    fitted = dataclasses.replace(
        result,
        sessions={"s1": {"path": str(folder), "role": "fit"}},
        series={"s1": {"force": series}},
        inputs=(),
    )
    return fitted, trace.values


def test_inputs_and_flagged_samples_are_read_back_from_the_session(result: FitResult) -> None:
    fitted, values = _example_result(result, drop=[10, 500])
    extras = read_session_extras(fitted, "s1")
    assert extras.note == ""
    (current,) = extras.inputs  # session.yaml: steps 0 A at 0 s, 0.65 A at 1 s, 0 A at 9 s
    assert (current.name, current.unit, current.interpolation) == ("current", "A", "hold")
    np.testing.assert_array_equal(current.time, [0.0, 1.0, 9.0])
    np.testing.assert_array_equal(current.values, [0.0, 0.65, 0.0])
    time, flagged = extras.flagged["force"]
    np.testing.assert_array_equal(flagged, values[[10, 500]])
    block = report_document(fitted, extras={"s1": extras}).sessions[0]
    assert block.inputs == extras.inputs and block.series[0].flagged_time is time


def test_a_session_folder_that_changed_or_vanished_shows_no_inputs(
    result: FitResult, tmp_path
) -> None:
    fitted, _ = _example_result(result, drop=[])
    manifest = str((EXAMPLES / "wire-blocked" / "session.yaml").resolve())
    changed = dataclasses.replace(fitted, inputs=(InputFile(manifest, "0" * 64),))
    extras = read_session_extras(changed, "s1")
    assert (
        extras.inputs == () and extras.note == f"inputs not shown: {manifest} changed since the fit"
    )
    gone = dataclasses.replace(fitted, sessions={"s1": {"path": str(tmp_path / "gone")}})
    assert read_session_extras(gone, "s1").note.startswith(
        f"inputs not shown: {tmp_path / 'gone'} could not be read"
    )


def test_the_index_reads_each_sessions_verdict_from_its_fit_json(
    result: FitResult, tmp_path
) -> None:
    fit_json = tmp_path / "s1" / "fit.json"
    fit_json.parent.mkdir()
    fit_json.write_text(result.to_json(), encoding="utf-8")
    row = FitRow(
        session="s1", folder=str(tmp_path), key="k", status="failed", message="max_nfev",
        model="sma_wire", redchi=1.5, nfev=12, wall_s=0.5, fit_json=str(fit_json),
        report=str(tmp_path / "s1" / "report.html"),
        parameters=(CatalogParameter(name="As", unit="degC", value=70.5, stderr=0.25, vary=True),),
    )  # fmt: skip
    missing = dataclasses.replace(row, session="s2", fit_json=str(tmp_path / "gone.json"))
    first, second = index_entries(
        [BatchEntry(row, skipped=False), BatchEntry(missing, skipped=True)], tmp_path / "index.html"
    )
    checks = report_document(result).agreement.checks
    assert (
        first.channels
        == tuple(
            doc.IndexChannel(channel=c.channel, nrmse=c.nrmse, redchi=c.redchi, mark=c.mark)
            for c in checks
        )
        and first.channels
    )  # the fixture's s1 displacement, s3 none, s2 force
    assert (first.report_href, first.summary, first.message) == (
        "s1/report.html", "As = 70.5 °C", "max_nfev"
    )  # fmt: skip
    assert second.channels == () and second.skipped  # no fit.json: listed without a verdict


def test_each_interval_names_its_method_and_emcee_lists_its_autocorrelation(
    result: FitResult,
) -> None:
    tau = EMCEE | {"autocorrelation_steps": {"As": 12.5}, "steps_per_autocorrelation": 16.0}
    sampled = report_document(dataclasses.replace(result, method_info={"emcee": tau}))
    assert sampled.parameters[0].interval_method == "posterior 2.5–97.5 % (emcee)"
    assert sampled.parameters[1].interval_method == ""  # h is fixed: no interval
    assert sampled.verdict.sampler.autocorrelation == (("As", 12.5),)
    two = {"As": _estimate("As", True, 0.25), "Af": _estimate("Af", True, 0.3)}
    profiled = dataclasses.replace(
        result, parameters=two, method_info={"profile_ci95": {"As": [70.1, 70.9]}}
    )  # Af's profile was not found: its interval is the standard error's
    methods = [p.interval_method for p in report_document(profiled).parameters]
    assert methods == ["profile likelihood", "estimate ± 1.96 standard errors"]


def test_when_and_where_the_fit_ran_goes_to_the_provenance(result: FitResult) -> None:
    run = {"date": "2026-12-17T09:00:00+00:00", "host": "lab-pc", "cwd": "/data/wires"}
    document = report_document(dataclasses.replace(result, method_info={"run": run}))
    assert document.provenance.run == tuple(run.items())
    assert document.method_details == ()  # not repeated among the method details


def test_software_versions_name_every_scientific_dependency() -> None:
    versions = software_versions()
    for package in ("numpy", "scipy", "lmfit", "emcee", "numba", "filterpy", "opencv"):
        assert versions[package] != "not installed", package  # all are dependencies of smacal
    context = run_context()
    assert context["cwd"] == os.getcwd() and context["date"].endswith("+00:00")


# --- the terminal ----------------------------------------------------------------------------


def test_terminal_header_lists_only_fitted_sessions_and_prints_the_validation_metric(
    result: FitResult, rng: np.random.Generator, monkeypatch, capsys
) -> None:
    monkeypatch.setenv("COLUMNS", "72")
    held = _with_series(result, _noisy_series(rng, 0.0), _noisy_series(rng, 3.0))
    held = dataclasses.replace(held, sessions={"s1": {"role": "fit"}, "s2": {"role": "validation"}})
    print_result(held)
    out = capsys.readouterr().out
    header = out.splitlines()[0]
    assert header.startswith("s1 (held out: s2) sma_wire: converged")
    assert max(len(line) for line in out.splitlines()) <= 72  # COLUMNS is honoured
    rows = [line for line in out.splitlines() if line.startswith("│ s2")]
    (check,) = [c for c in report_document(held).agreement.checks if c.session == "s2"]
    assert rows and "held out" in rows[0] and f"{check.redchi:.3g}" in rows[0]
    assert "warning" in rows[0]


def test_the_kept_emcee_chain_reaches_the_figures_not_the_details_table(
    result: FitResult,
) -> None:
    walks = [[70.1, 70.2, 70.3], [70.0, 70.1, 70.2]]  # 2 walkers x 3 steps
    kept = EMCEE | {"trace": {"As": walks}, "trace_thin": 2}
    document = report_document(dataclasses.replace(result, method_info={"emcee": kept}))
    ((name, unit, chain),) = document.verdict.sampler.trace
    assert (name, unit, document.verdict.sampler.trace_thin) == ("As", "degC", 2)
    np.testing.assert_array_equal(chain, walks)
    keys = [d.key for d in document.method_details]
    assert "emcee.trace_thin" in keys and not any(k.startswith("emcee.trace.") for k in keys)
    # fit.json round trip of the record keeps the chain; an older record has none
    assert EmceeDiagnostics.from_dict(kept).to_dict()["trace"] == {"As": walks}
    assert EmceeDiagnostics.from_dict(EMCEE).trace is None
