"""FitResult: JSON round trip without loss, and clear errors for broken documents."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from calib.errors import ResultError
from calib.result import (
    ChannelMetrics,
    ChannelSeries,
    FitResult,
    InputFile,
    NoiseSetting,
    ParameterEstimate,
)


def sample(rng: np.random.Generator) -> FitResult:
    t = np.cumsum(rng.uniform(0.01, 0.02, 50))
    measured = rng.normal(size=50)
    return FitResult(
        status="converged",
        message="`ftol` termination condition is satisfied.",
        model="sma_wire",
        model_version="1",
        method="least_squares",
        parameters={
            "As": ParameterEstimate(
                "As",
                "degC",
                70.123456789012345,
                0.1 / 3,
                (69.9, 70.3),
                -50.0,
                250.0,
                True,
                68.0,
                68.0,
                "Dynalloy",
                "austenite start",
            ),
            "h": ParameterEstimate(
                "h",
                "W/(m^2*K)",
                96.0,
                None,
                None,
                1.0,
                math.inf,
                False,
                85.0,
                85.0,
                "seed 000",
                "convection",
            ),
        },
        correlation={"As": {"As": 1.0}},
        metrics={"s1": {"displacement": ChannelMetrics(1e-5, 0.0042, 0.9991, 50)}},
        validation={"s2": {"displacement": ChannelMetrics(2e-5, math.nan, -math.inf, 50)}},
        chisqr=48.1,
        redchi=0.99,
        aic=-1.5,
        bic=3.25,
        ndata=50,
        nvarys=1,
        nfev=17,
        wall_s=0.5,
        warnings=("parameters 'As' and 'Af' are correlated",),
        inputs=(InputFile("/data/s1/session.yaml", "ab" * 32),),
        versions={"python": "3.11.7"},
        command="calib fit s1 --out o",
        noise={"s1": {"displacement": NoiseSetting(5e-6, "m", "estimated")}},
        series={
            "s1": {
                "displacement": ChannelSeries(
                    "displacement", "m", t, measured, measured + 1e-3, np.full(50, 5e-6)
                )
            }
        },
        sessions={"s1": {"path": "/data/s1", "ambient_c": 23.0}},
    )


def test_json_round_trip_is_lossless(rng: np.random.Generator) -> None:
    original = sample(rng)
    text = original.to_json()
    json.loads(text)  # strict JSON: no NaN/Infinity literals
    assert "NaN" not in text and "Infinity" not in text
    restored = FitResult.from_json(text)
    assert restored.to_json() == text
    assert restored.parameters["As"].value == original.parameters["As"].value  # bit-identical
    assert restored.parameters["h"].max == math.inf and restored.parameters["h"].stderr is None
    assert math.isnan(restored.validation["s2"]["displacement"].nrmse)
    np.testing.assert_array_equal(
        restored.series["s1"]["displacement"].time, original.series["s1"]["displacement"].time
    )


def test_broken_documents_name_the_problem(rng: np.random.Generator) -> None:
    document = sample(rng).to_dict()
    del document["chisqr"]
    with pytest.raises(ResultError, match="missing field 'chisqr'"):
        FitResult.from_dict(document)
    with pytest.raises(ResultError, match="not valid JSON"):
        FitResult.from_json("{")
    document = sample(rng).to_dict()
    document["parameters"]["As"]["value"] = "seventy"
    with pytest.raises(
        ResultError, match=r"parameters.As.value: expected a number, found 'seventy'"
    ):
        FitResult.from_dict(document)


def test_status_is_checked() -> None:
    with pytest.raises(ResultError, match="status"):
        FitResult("ok", "", "m", "1", "x", {}, {}, {}, {}, 0, 0, 0, 0, 0, 0, 0, 0, (), (), {}, "")  # type: ignore[arg-type]
