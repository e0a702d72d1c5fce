"""Tiny FitResult fixtures for the report tests: one fitted and one held-out wire session."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pytest

from calib.result import (
    ChannelMetrics,
    ChannelSeries,
    FitResult,
    InputFile,
    NoiseSetting,
    ParameterEstimate,
)
from reports.html import render_report

N_SAMPLES = 60


def make_series(channel: str, unit: str, scale: float, sigma: float) -> ChannelSeries:
    """A smooth measured trace and a slightly offset simulation, in SI ``unit``."""
    time = np.linspace(0.0, 6.0, N_SAMPLES)
    measured = scale * np.sin(time)
    simulated = scale * (np.sin(time) + 0.02)
    return ChannelSeries(channel, unit, time, measured, simulated, np.full(N_SAMPLES, sigma))


def _parameter(
    name: str, unit: str, value: float, stderr: float | None, vary: bool, description: str
) -> ParameterEstimate:
    ci = None if stderr is None else (value - 1.96 * stderr, value + 1.96 * stderr)
    return ParameterEstimate(
        name=name,
        unit=unit,
        value=value,
        stderr=stderr,
        ci95=ci,
        min=0.0,
        max=float("inf"),
        vary=vary,
        initial=value * 0.9,
        reference=value * 1.1,
        source="seed 000, Table 2",
        description=description,
    )


def _build() -> FitResult:
    parameters = [
        _parameter("As", "degC", 45.12345, 0.1152, True, "austenite start temperature"),
        _parameter("Af", "degC", 62.5, 0.25, True, "austenite finish temperature"),
        _parameter("CA", "Pa/degC", 7.0e6, 3.0e5, True, "stress influence, austenite"),
        _parameter("h", "W/(m^2*K)", 55.0, None, False, "convection <coefficient>"),
    ]
    correlation = {
        "As": {"As": 1.0, "Af": 0.97, "CA": -0.3},
        "Af": {"As": 0.97, "Af": 1.0, "CA": 0.1},
        "CA": {"As": -0.3, "Af": 0.1, "CA": 1.0},
    }
    fit_series = {
        "displacement": make_series("displacement", "m", 1e-3, 1e-5),
        "temperature": make_series("temperature", "degC", 20.0, 0.5),
    }
    metrics = {
        "wire-run01": {
            "displacement": ChannelMetrics(rmse=2.0e-5, nrmse=0.05, r2=0.9876, n=N_SAMPLES),
            "temperature": ChannelMetrics(rmse=0.4, nrmse=0.01, r2=0.99, n=N_SAMPLES),
        }
    }
    validation = {"wire-run02": {"displacement": ChannelMetrics(3.0e-5, 0.07, 0.95, N_SAMPLES)}}
    return FitResult(
        status="converged",
        message="Both actual and predicted reductions are small.",
        model="sma_wire",
        model_version="0.1.0",
        method="least_squares",
        parameters={p.name: p for p in parameters},
        correlation=correlation,
        metrics=metrics,
        validation=validation,
        chisqr=123.4567,
        redchi=1.0234,
        aic=-512.3,
        bic=-498.7,
        ndata=120,
        nvarys=3,
        nfev=87,
        wall_s=3.25,
        warnings=("As and Af are strongly correlated (r = 0.97 > 0.95)", "h is at its bound"),
        inputs=(
            InputFile("examples/wire/log.csv", "a" * 64),
            InputFile("examples/wire/session.yaml", "0123456789abcdef" * 4),
        ),
        versions={"smacal": "0.1.0", "numpy": "2.1.0", "lmfit": "1.3.2"},
        command="calib fit examples/wire --model sma_wire --out out/wire",
        noise={
            "wire-run01": {
                "displacement": NoiseSetting(1e-5, "m", "kalman innovation"),
                "temperature": NoiseSetting(0.5, "degC", "sensor data sheet"),
            },
            "wire-run02": {"displacement": NoiseSetting(1e-5, "m", "kalman innovation")},
        },
        series={
            "wire-run01": fit_series,
            "wire-run02": {"displacement": make_series("displacement", "m", 1e-3, 1e-5)},
        },
        sessions={
            "wire-run01": {"path": "examples/wire", "device": "sma_wire", "ambient_c": 23.0},
            "wire-run02": {"path": "examples/wire2", "device": "sma_wire", "ambient_c": 22.5},
        },
    )


@pytest.fixture(scope="session")
def result() -> FitResult:
    """A converged fit of two sessions (one held out), three free parameters and one fixed."""
    return _build()


@pytest.fixture(scope="session")
def report_html(result: FitResult) -> str:
    """The rendered report of ``result`` (rendered once: figures take a few tenths of a second)."""
    return render_report(result)


@pytest.fixture
def make_result(result: FitResult) -> Callable[..., FitResult]:
    """Return ``result`` with some fields replaced (``dataclasses.replace``)."""

    def replace(**changes: object) -> FitResult:
        return dataclasses.replace(result, **changes)

    return replace
