"""FitResult: JSON round trip without loss, and clear errors for broken documents."""

from __future__ import annotations

import dataclasses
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
from calib.result_records import CleaningSummary, MethodInfo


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
                name="As",
                unit="degC",
                value=70.123456789012345,
                stderr=0.1 / 3,
                ci95=(69.9, 70.3),
                min=-50.0,
                max=250.0,
                vary=True,
                initial=68.0,
                reference=68.0,
                source="Dynalloy",
                description="austenite start",
            ),
            "h": ParameterEstimate(
                name="h",
                unit="W/(m^2*K)",
                value=96.0,
                stderr=None,
                ci95=None,
                min=1.0,
                max=math.inf,
                vary=False,
                initial=85.0,
                reference=85.0,
                source="seed 000",
                description="convection",
            ),
        },
        correlation={"As": {"As": 1.0}},
        metrics={"s1": {"displacement": ChannelMetrics(rmse=1e-5, nrmse=0.0042, r2=0.9991, n=50)}},
        validation={
            "s2": {"displacement": ChannelMetrics(rmse=2e-5, nrmse=math.nan, r2=-math.inf, n=50)}
        },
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
                    channel="displacement",
                    unit="m",
                    time=t,
                    measured=measured,
                    simulated=measured + 1e-3,
                    sigma=np.full(50, 5e-6),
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
        FitResult(
            status="ok",
            message="",
            model="m",
            model_version="1",
            method="x",
            parameters={},
            correlation={},
            metrics={},
            validation={},
            chisqr=0,
            redchi=0,
            aic=0,
            bic=0,
            ndata=0,
            nvarys=0,
            nfev=0,
            wall_s=0,
            warnings=(),
            inputs=(),
            versions={},
            command="",
        )  # type: ignore[arg-type]


# method_info and cleaning as calib writes them (calib.fit, calib.assemble, calib.pipeline,
# ingest.cleaning): every piece the typed records know, and one key they do not
METHOD_INFO = {
    "global_start": {"method": "differential_evolution", "nfev": 9180, "seed": 0, "chisqr": 31.5},
    "optimum": {"As": 70.5, "Af_position": 0.0557},
    "emcee": {
        "walkers": 16, "steps": 300, "burn": 100, "seed": 0, "workers": 1, "samples_kept": 3200,
        "acceptance_fraction": 0.594, "autocorrelation_steps": {"As": 16.59, "Af_position": None},
        "steps_per_autocorrelation": 12.05, "long_enough": False,
        "posterior": {"As": {"median": 70.508, "sigma68": 0.0092, "ci95": [70.489, 70.526]}},
    },
    "profile_ci95": {"As": [70.21, 70.58]},
    "profile_ci95_at_bound": ["Af"],
    "failed_evaluations": {"count": 3, "first": "Af <= As (at As=90)"},
    "identification": {"identified": False, "unmoved": False, "insensitive": ["Ms"],
                       "confounded": [], "rank": None, "nvarys": 4},
    "start": {"requested": "auto", "method": "tangent", "notes": ["s1: tangent As 79.0"],
              "values": {"As": 67.6}, "why": "the sessions hold temperature-deformation loops"},
    "defaults": {"free": ["As", "Af"], "per_session": ["offset.force"], "notes": ["one level"]},
    "from_a_newer_calib": {"anything": [1, 2]},
}  # fmt: skip
CHANNEL_REPORT = {
    "channel": "displacement", "unit": "m", "model": "rate", "states": ["value", "rate"],
    "measurement_sigma": 5.4e-06, "measurement_sigma_method": "quiet segment 0..1 s",
    "densities": {"value": 1.03e-07}, "density_method": "maximum likelihood", "gate_chi2": 23.9,
    "max_spike_run": 3, "samples": 1700, "outliers": 2, "missing": 0, "level_changes": 1,
    "log_likelihood": 17790.5, "raw_minus_clean_rms": 4.7e-06, "path": "numba fast path",
}  # fmt: skip
CLEANING = {
    "enabled": True,
    "sessions": {"s1": {"enabled": True, "resample_method": None,
                        "channels": {"displacement": CHANNEL_REPORT}}},
    "sensitivity_method": "least_squares",
    "sensitivity": {"cleaning off": {"As": 70.4}, "process noise x2": {"As": 70.6}},
}  # fmt: skip


@pytest.mark.parametrize(
    "info",
    [
        METHOD_INFO,
        {},
        {"profile_ci95": {}, "profile_ci95_error": "As: no minimum", "start": {
            "requested": "defaults", "method": "defaults"}},
    ],
)  # fmt: skip
def test_method_info_records_give_the_same_dict_back(info: dict) -> None:
    record = MethodInfo.from_dict(info)
    assert json.dumps(record.to_dict()) == json.dumps(info)  # same keys, order and values


def test_method_info_records_are_typed(rng: np.random.Generator) -> None:
    result = dataclasses.replace(sample(rng), method_info=METHOD_INFO)
    record = result.method_record
    assert record.emcee is not None and record.emcee.kept_steps == 200
    assert record.emcee.posterior["As"].ci95 == (70.489, 70.526)
    assert record.profile is not None and record.profile.at_bound == ("Af",)
    assert record.failed_evaluations is not None and record.failed_evaluations.count == 3
    assert record.identification is not None and record.identification.insensitive == ("Ms",)
    assert record.start is not None and record.start.values == {"As": 67.6}
    assert record.defaults is not None and record.defaults.per_session == ("offset.force",)
    assert record.extra == {"from_a_newer_calib": {"anything": [1, 2]}}
    assert FitResult.from_json(result.to_json()).method_record == record


def test_cleaning_records_give_the_same_dict_back(rng: np.random.Generator) -> None:
    for cleaning in (CLEANING, {"enabled": False}, {}):
        assert json.dumps(CleaningSummary.from_dict(cleaning).to_dict()) == json.dumps(cleaning)
    record = dataclasses.replace(sample(rng), cleaning=CLEANING).cleaning_record
    channel = record.sessions["s1"].channels["displacement"]
    assert channel.states == ("value", "rate") and channel.outliers == 2
    assert list(record.sensitivity) == ["cleaning off", "process noise x2"]
    assert CleaningSummary.from_dict({}).enabled is None  # a result that says nothing


def test_broken_records_name_the_problem() -> None:
    broken = {"emcee": {k: v for k, v in METHOD_INFO["emcee"].items() if k != "burn"}}
    with pytest.raises(ResultError, match=r"method_info.emcee: missing field 'burn'"):
        MethodInfo.from_dict(broken)
    channel = {k: v for k, v in CHANNEL_REPORT.items() if k != "path"}
    cleaning = {"enabled": True, "sessions": {"s1": {"enabled": True, "resample_method": None,
                                                     "channels": {"force": channel}}}}  # fmt: skip
    with pytest.raises(ResultError, match=r"cleaning.sessions.s1.channels.force: missing field"):
        CleaningSummary.from_dict(cleaning)
    with pytest.raises(ResultError, match=r"method_info.start: expected an object"):
        MethodInfo.from_dict({"start": "auto"})
