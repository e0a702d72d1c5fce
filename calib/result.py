"""FitResult: everything a fit produced and a report needs, with a lossless JSON round trip.

Floats are written with ``repr`` (Python's json does), so values read back are bit-identical.
Non-finite numbers (NaN, infinite bounds) are written as strings "nan", "inf", "-inf" so the
file stays strict JSON. No I/O here: ``to_json``/``from_json`` work on strings.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from calib.errors import ResultError
from calib.result_records import CleaningSummary, MethodInfo
from ingest.hashing import InputFile

SCHEMA_VERSION = 2  # 2: parameter origins, status not_identified
READABLE_SCHEMAS = (1, 2)  # a version-1 file reads with origins inferred from its vary flags
STATUSES = ("converged", "failed", "not_identified")


def _num(x: float | None) -> float | str | None:
    if x is None:
        return None
    x = float(x)
    if math.isfinite(x):
        return x
    return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")


def _unnum(x: object, where: str) -> float:
    if isinstance(x, bool) or not isinstance(x, int | float | str):
        raise ResultError(f"fit.json: {where}: expected a number, found {x!r}")
    if isinstance(x, str) and x not in ("nan", "inf", "-inf"):
        raise ResultError(f"fit.json: {where}: expected a number, found {x!r}")
    return float(x)


def _opt(x: object, where: str) -> float | None:
    return None if x is None else _unnum(x, where)


def _array(values: np.ndarray) -> list[float | str]:
    return [_num(v) for v in np.asarray(values, dtype=np.float64).tolist()]  # type: ignore[misc]


def _unarray(values: object, where: str) -> np.ndarray:
    if not isinstance(values, list):
        raise ResultError(f"fit.json: {where}: expected a list of numbers")
    return np.array([_unnum(v, where) for v in values], dtype=np.float64)


@dataclass(frozen=True, kw_only=True)
class ParameterEstimate:
    """A parameter after the fit: value, standard error, 95 % interval, and where it started.

    ``reference`` is the model's default with its literature ``source``; ``origin`` says where
    ``value`` came from (one of models.parameters.ORIGINS: "fitted" for a free parameter) and
    ``initial_origin`` / ``initial_source`` where the starting value ``initial`` came from.
    """

    name: str
    unit: str
    value: float
    stderr: float | None
    ci95: tuple[float, float] | None
    min: float
    max: float
    vary: bool
    initial: float
    reference: float
    source: str
    description: str
    origin: str = "default"
    initial_origin: str = "default"
    initial_source: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {
            "unit": self.unit,
            "value": _num(self.value),
            "stderr": _num(self.stderr),
            "ci95": None if self.ci95 is None else [_num(self.ci95[0]), _num(self.ci95[1])],
            "min": _num(self.min),
            "max": _num(self.max),
            "vary": self.vary,
            "initial": _num(self.initial),
            "reference": _num(self.reference),
            "source": self.source,
            "description": self.description,
            "origin": self.origin,
            "initial_origin": self.initial_origin,
            "initial_source": self.initial_source,
        }

    @classmethod
    def from_dict(cls, name: str, d: Mapping[str, Any]) -> ParameterEstimate:
        w = f"parameters.{name}"
        ci = d.get("ci95")
        inferred = "fitted" if d.get("vary") else "default"  # schema 1 had no origins
        return cls(
            name=name,
            unit=str(d["unit"]),
            value=_unnum(d["value"], f"{w}.value"),
            stderr=_opt(d.get("stderr"), f"{w}.stderr"),
            ci95=None if ci is None else (_unnum(ci[0], f"{w}.ci95"), _unnum(ci[1], f"{w}.ci95")),
            min=_unnum(d["min"], f"{w}.min"),
            max=_unnum(d["max"], f"{w}.max"),
            vary=bool(d["vary"]),
            initial=_unnum(d["initial"], f"{w}.initial"),
            reference=_unnum(d["reference"], f"{w}.reference"),
            source=str(d["source"]),
            description=str(d.get("description", "")),
            origin=str(d.get("origin", inferred)),
            initial_origin=str(d.get("initial_origin", "default")),
            initial_source=str(d.get("initial_source", d["source"])),
        )


@dataclass(frozen=True, kw_only=True)
class ChannelMetrics:
    """Agreement of one channel: RMSE [channel unit], NRMSE (RMSE / measured range), R^2."""

    rmse: float
    nrmse: float
    r2: float
    n: int

    def to_dict(self) -> dict[str, Any]:
        return {
            "rmse": _num(self.rmse),
            "nrmse": _num(self.nrmse),
            "r2": _num(self.r2),
            "n": self.n,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str) -> ChannelMetrics:
        return cls(
            rmse=_unnum(d["rmse"], f"{where}.rmse"),
            nrmse=_unnum(d["nrmse"], f"{where}.nrmse"),
            r2=_unnum(d["r2"], f"{where}.r2"),
            n=int(d["n"]),
        )


@dataclass(frozen=True, kw_only=True)
class ChannelSeries:
    """Measured and simulated samples of one channel, with the noise used as weight."""

    channel: str
    unit: str
    time: np.ndarray
    measured: np.ndarray
    simulated: np.ndarray
    sigma: np.ndarray
    clean: np.ndarray | None = None  # the Kalman-smoothed samples, where the cleaning stage ran

    def to_dict(self) -> dict[str, Any]:
        out = {
            "unit": self.unit,
            "time": _array(self.time),
            "measured": _array(self.measured),
            "simulated": _array(self.simulated),
            "sigma": _array(self.sigma),
        }
        if self.clean is not None:
            out["clean"] = _array(self.clean)
        return out

    @classmethod
    def from_dict(cls, channel: str, d: Mapping[str, Any], where: str) -> ChannelSeries:
        return cls(
            channel=channel,
            unit=str(d["unit"]),
            time=_unarray(d["time"], f"{where}.time"),
            measured=_unarray(d["measured"], f"{where}.measured"),
            simulated=_unarray(d["simulated"], f"{where}.simulated"),
            sigma=_unarray(d["sigma"], f"{where}.sigma"),
            clean=_unarray(d["clean"], f"{where}.clean") if "clean" in d else None,
        )


@dataclass(frozen=True)
class NoiseSetting:
    """The measurement noise used to weight a channel, and how it was obtained."""

    sigma: float
    unit: str
    method: str

    def to_dict(self) -> dict[str, Any]:
        return {"sigma": _num(self.sigma), "unit": self.unit, "method": self.method}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str) -> NoiseSetting:
        return cls(_unnum(d["sigma"], f"{where}.sigma"), str(d["unit"]), str(d["method"]))


Metrics = dict[str, dict[str, ChannelMetrics]]


@dataclass(frozen=True, kw_only=True)
class FitResult:
    """The outcome of ``calib fit``; ``status`` is one of ``STATUSES``."""

    status: Literal["converged", "failed", "not_identified"]
    message: str
    model: str
    model_version: str
    method: str
    parameters: dict[str, ParameterEstimate]
    correlation: dict[str, dict[str, float]]
    metrics: Metrics
    validation: Metrics
    chisqr: float
    redchi: float
    aic: float
    bic: float
    ndata: int
    nvarys: int
    nfev: int
    wall_s: float
    warnings: tuple[str, ...]
    inputs: tuple[InputFile, ...]
    versions: dict[str, str]
    command: str
    noise: dict[str, dict[str, NoiseSetting]] = field(default_factory=dict)
    series: dict[str, dict[str, ChannelSeries]] = field(default_factory=dict)
    sessions: dict[str, dict[str, Any]] = field(default_factory=dict)
    method_info: dict[str, Any] = field(default_factory=dict)
    cleaning: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ResultError(
                f"fit result: status must be one of {', '.join(STATUSES)}, found {self.status!r}"
            )

    @property
    def converged(self) -> bool:
        return self.status == "converged"

    @property
    def method_record(self) -> MethodInfo:
        """``method_info`` read as typed records (the dict stays what fit.json holds)."""
        return MethodInfo.from_dict(self.method_info)

    @property
    def cleaning_record(self) -> CleaningSummary:
        """``cleaning`` read as typed records (the dict stays what fit.json holds)."""
        return CleaningSummary.from_dict(self.cleaning)

    def to_dict(self) -> dict[str, Any]:
        def metrics(m: Metrics) -> dict[str, Any]:
            return {s: {c: v.to_dict() for c, v in ch.items()} for s, ch in m.items()}

        return {
            "schema": SCHEMA_VERSION,
            "status": self.status,
            "message": self.message,
            "model": self.model,
            "model_version": self.model_version,
            "method": self.method,
            "parameters": {n: p.to_dict() for n, p in self.parameters.items()},
            "correlation": {
                a: {b: _num(r) for b, r in row.items()} for a, row in self.correlation.items()
            },
            "metrics": metrics(self.metrics),
            "validation": metrics(self.validation),
            "chisqr": _num(self.chisqr),
            "redchi": _num(self.redchi),
            "aic": _num(self.aic),
            "bic": _num(self.bic),
            "ndata": self.ndata,
            "nvarys": self.nvarys,
            "nfev": self.nfev,
            "wall_s": _num(self.wall_s),
            "warnings": list(self.warnings),
            "inputs": [{"path": i.path, "sha256": i.sha256} for i in self.inputs],
            "versions": dict(self.versions),
            "command": self.command,
            "noise": {s: {c: n.to_dict() for c, n in ch.items()} for s, ch in self.noise.items()},
            "series": {s: {c: v.to_dict() for c, v in ch.items()} for s, ch in self.series.items()},
            "sessions": self.sessions,
            "method_info": self.method_info,
            "cleaning": self.cleaning,
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1, allow_nan=False)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> FitResult:
        try:

            def metrics(m: Mapping[str, Any], key: str) -> Metrics:
                return {
                    s: {c: ChannelMetrics.from_dict(v, f"{key}.{s}.{c}") for c, v in ch.items()}
                    for s, ch in m.items()
                }

            if d.get("schema") not in READABLE_SCHEMAS:
                raise ResultError(
                    f"fit.json: schema must be one of {READABLE_SCHEMAS}, found {d.get('schema')!r}"
                )
            return cls(
                status=d["status"],
                message=str(d["message"]),
                model=str(d["model"]),
                model_version=str(d["model_version"]),
                method=str(d["method"]),
                parameters={
                    n: ParameterEstimate.from_dict(n, p) for n, p in d["parameters"].items()
                },
                correlation={
                    a: {b: _unnum(r, f"correlation.{a}.{b}") for b, r in row.items()}
                    for a, row in d["correlation"].items()
                },
                metrics=metrics(d["metrics"], "metrics"),
                validation=metrics(d["validation"], "validation"),
                chisqr=_unnum(d["chisqr"], "chisqr"),
                redchi=_unnum(d["redchi"], "redchi"),
                aic=_unnum(d["aic"], "aic"),
                bic=_unnum(d["bic"], "bic"),
                ndata=int(d["ndata"]),
                nvarys=int(d["nvarys"]),
                nfev=int(d["nfev"]),
                wall_s=_unnum(d["wall_s"], "wall_s"),
                warnings=tuple(str(w) for w in d["warnings"]),
                inputs=tuple(InputFile(str(i["path"]), str(i["sha256"])) for i in d["inputs"]),
                versions={str(k): str(v) for k, v in d["versions"].items()},
                command=str(d["command"]),
                noise={
                    s: {c: NoiseSetting.from_dict(n, f"noise.{s}.{c}") for c, n in ch.items()}
                    for s, ch in d.get("noise", {}).items()
                },
                series={
                    s: {c: ChannelSeries.from_dict(c, v, f"series.{s}.{c}") for c, v in ch.items()}
                    for s, ch in d.get("series", {}).items()
                },
                sessions=dict(d.get("sessions", {})),
                method_info=dict(d.get("method_info", {})),
                cleaning=dict(d.get("cleaning", {})),
            )
        except KeyError as missing:
            raise ResultError(f"fit.json: missing field {missing}") from None

    @classmethod
    def from_json(cls, text: str) -> FitResult:
        try:
            document = json.loads(text)
        except json.JSONDecodeError as error:
            raise ResultError(f"fit.json: not valid JSON: {error}") from None
        if not isinstance(document, dict):
            raise ResultError("fit.json: expected a JSON object at the top level")
        return cls.from_dict(document)
