"""Tiny report documents for the report tests: one fitted and one held-out wire session."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pytest

from reports.document import (
    ChannelMetrics,
    ChannelRow,
    ChannelSeries,
    Detail,
    FitStatistics,
    InputFile,
    NoiseSetting,
    ParameterRow,
    Provenance,
    ReportDocument,
    Sensitivity,
    SessionBlock,
    Verdict,
)
from reports.html import render_report

N_SAMPLES = 60


def make_series(channel: str, unit: str, scale: float, sigma: float) -> ChannelSeries:
    """A smooth measured trace and a slightly offset simulation, in SI ``unit``."""
    time = np.linspace(0.0, 6.0, N_SAMPLES)
    measured = scale * np.sin(time)
    simulated = scale * (np.sin(time) + 0.02)
    return ChannelSeries(
        channel=channel,
        unit=unit,
        time=time,
        measured=measured,
        simulated=simulated,
        sigma=np.full(N_SAMPLES, sigma),
    )


def _parameter(
    name: str, unit: str, value: float, stderr: float | None, free: bool, description: str
) -> ParameterRow:
    ci = None if stderr is None else (value - 1.96 * stderr, value + 1.96 * stderr)
    return ParameterRow(
        name=name,
        description=description,
        value=value,
        stderr=stderr,
        ci95=ci,
        unit=unit,
        initial=value * 0.9,
        initial_origin="default",
        initial_source="seed 000, Table 2",
        min=0.0,
        max=float("inf"),
        free=free,
        reference=value * 1.1,
        source="seed 000, Table 2",
        origin="fitted" if free else "default",
    )


def _build() -> ReportDocument:
    parameters = (
        _parameter("As", "degC", 45.12345, 0.1152, True, "austenite start temperature"),
        _parameter("Af", "degC", 62.5, 0.25, True, "austenite finish temperature"),
        _parameter("CA", "Pa/degC", 7.0e6, 3.0e5, True, "stress influence, austenite"),
        _parameter("h", "W/(m^2*K)", 55.0, None, False, "convection <coefficient>"),
    )
    correlation = {
        "As": {"As": 1.0, "Af": 0.97, "CA": -0.3},
        "Af": {"As": 0.97, "Af": 1.0, "CA": 0.1},
        "CA": {"As": -0.3, "Af": 0.1, "CA": 1.0},
    }
    fitted = SessionBlock(
        name="wire-run01",
        metadata=(
            Detail("path", "examples/wire"),
            Detail("device", "sma_wire"),
            Detail("ambient_c", 23.0),
        ),
        channels=(
            ChannelRow(
                channel="displacement",
                unit="m",
                metrics=ChannelMetrics(rmse=2.0e-5, nrmse=0.05, r2=0.9876, n=N_SAMPLES),
                noise=NoiseSetting(1e-5, "m", "kalman innovation"),
            ),
            ChannelRow(
                channel="temperature",
                unit="degC",
                metrics=ChannelMetrics(rmse=0.4, nrmse=0.01, r2=0.99, n=N_SAMPLES),
                noise=NoiseSetting(0.5, "degC", "sensor data sheet"),
            ),
        ),
        series=(
            make_series("displacement", "m", 1e-3, 1e-5),
            make_series("temperature", "degC", 20.0, 0.5),
        ),
    )
    held_out = SessionBlock(
        name="wire-run02",
        metadata=(
            Detail("path", "examples/wire2"),
            Detail("device", "sma_wire"),
            Detail("ambient_c", 22.5),
        ),
        channels=(
            ChannelRow(
                channel="displacement",
                unit="m",
                metrics=ChannelMetrics(rmse=3.0e-5, nrmse=0.07, r2=0.95, n=N_SAMPLES),
                noise=NoiseSetting(1e-5, "m", "kalman innovation"),
            ),
        ),
        series=(make_series("displacement", "m", 1e-3, 1e-5),),
    )
    return ReportDocument(
        model="sma_wire",
        model_version="0.1.0",
        method="least_squares",
        verdict=Verdict("converged", "Both actual and predicted reductions are small."),
        intervals="standard_error",
        warnings=("As and Af are strongly correlated (r = 0.97 > 0.95)", "h is at its bound"),
        parameters=parameters,
        statistics=FitStatistics(
            chisqr=123.4567,
            redchi=1.0234,
            aic=-512.3,
            bic=-498.7,
            ndata=120,
            nvarys=3,
            nfev=87,
            wall_s=3.25,
        ),
        method_details=(),
        cleaning_enabled=None,
        sensitivity=Sensitivity(),
        sessions=(fitted,),
        validation=(held_out,),
        correlation=correlation,
        provenance=Provenance(
            inputs=(
                InputFile("examples/wire/log.csv", "a" * 64),
                InputFile("examples/wire/session.yaml", "0123456789abcdef" * 4),
            ),
            versions=(("smacal", "0.1.0"), ("numpy", "2.1.0"), ("lmfit", "1.3.2")),
            command="calib fit examples/wire --model sma_wire --out out/wire",
        ),
    )


@pytest.fixture(scope="session")
def document() -> ReportDocument:
    """A converged fit of two sessions (one held out), three free parameters and one fixed."""
    return _build()


@pytest.fixture(scope="session")
def report_html(document: ReportDocument) -> str:
    """The rendered report of ``document`` (rendered once: figures take a few tenths of a second)."""
    return render_report(document)


def without_figures(document: ReportDocument) -> ReportDocument:
    """``document`` with no stored series (no figures: quick to render)."""
    return dataclasses.replace(
        document,
        sessions=tuple(dataclasses.replace(s, series=()) for s in document.sessions),
        validation=tuple(dataclasses.replace(s, series=()) for s in document.validation),
    )


@pytest.fixture
def make_document(document: ReportDocument) -> Callable[..., ReportDocument]:
    """Return ``document`` without figures and with some fields replaced."""

    def replace(**changes: object) -> ReportDocument:
        return dataclasses.replace(without_figures(document), **changes)

    return replace
