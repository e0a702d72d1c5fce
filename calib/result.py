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
from ingest.cleaning import ChannelReport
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


# Typed records of what ``FitResult.method_info`` and ``FitResult.cleaning`` hold. The dicts stay
# what fit.json holds (their layout is the file's); these records read them, and their
# ``to_dict`` gives the same dict back (keys, order and values) for what calib writes.


def _piece(cls: type, d: object, *, where: str, read: Any) -> Any:
    """``read(d)`` with a missing key or a wrong shape reported as a ResultError at ``where``."""
    if not isinstance(d, Mapping):
        raise ResultError(f"fit.json: {where}: expected an object, found {d!r}")
    try:
        return read(d)
    except KeyError as missing:
        raise ResultError(f"fit.json: {where}: missing field {missing}") from None
    except (TypeError, ValueError, IndexError) as error:
        raise ResultError(f"fit.json: {where}: not a {cls.__name__} ({error})") from None


@dataclass(frozen=True, kw_only=True)
class GlobalStart:
    """The differential-evolution start before the least-squares polish."""

    method: str
    nfev: int
    seed: int
    chisqr: float | None

    def to_dict(self) -> dict[str, Any]:
        return {"method": self.method, "nfev": self.nfev, "seed": self.seed, "chisqr": self.chisqr}

    @classmethod
    def from_dict(
        cls, d: Mapping[str, Any], where: str = "method_info.global_start"
    ) -> GlobalStart:
        return _piece(
            cls,
            d,
            where=where,
            read=lambda d: cls(
                method=d["method"], nfev=d["nfev"], seed=d["seed"], chisqr=d["chisqr"]
            ),
        )


@dataclass(frozen=True)
class PosteriorSummary:
    """One parameter's posterior: median, half the 16-84 % width, 2.5-97.5 % interval."""

    median: float
    sigma68: float
    ci95: tuple[float, float]

    def to_dict(self) -> dict[str, Any]:
        return {"median": self.median, "sigma68": self.sigma68, "ci95": list(self.ci95)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str) -> PosteriorSummary:
        return _piece(
            cls,
            d,
            where=where,
            read=lambda d: cls(d["median"], d["sigma68"], (d["ci95"][0], d["ci95"][1])),
        )


@dataclass(frozen=True, kw_only=True)
class EmceeDiagnostics:
    """The emcee run: its size, acceptance, autocorrelation and whether the chain is long enough
    (at least 50 autocorrelation times of kept steps), and the posterior of each parameter."""

    walkers: int
    steps: int
    burn: int
    seed: int
    workers: int
    samples_kept: int
    acceptance_fraction: float
    autocorrelation_steps: dict[str, float | None] | None  # tau per parameter, None: no estimate
    steps_per_autocorrelation: float | None
    long_enough: bool
    posterior: dict[str, PosteriorSummary]

    @property
    def kept_steps(self) -> int:
        """Steps per walker after the burn-in."""
        return self.steps - self.burn

    def to_dict(self) -> dict[str, Any]:
        tau = self.autocorrelation_steps
        return {
            "walkers": self.walkers,
            "steps": self.steps,
            "burn": self.burn,
            "seed": self.seed,
            "workers": self.workers,
            "samples_kept": self.samples_kept,
            "acceptance_fraction": self.acceptance_fraction,
            "autocorrelation_steps": None if tau is None else dict(tau),
            "steps_per_autocorrelation": self.steps_per_autocorrelation,
            "long_enough": self.long_enough,
            "posterior": {n: p.to_dict() for n, p in self.posterior.items()},
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "method_info.emcee") -> EmceeDiagnostics:
        def read(d: Mapping[str, Any]) -> EmceeDiagnostics:
            tau = d["autocorrelation_steps"]
            return cls(
                walkers=d["walkers"],
                steps=d["steps"],
                burn=d["burn"],
                seed=d["seed"],
                workers=d["workers"],
                samples_kept=d["samples_kept"],
                acceptance_fraction=d["acceptance_fraction"],
                autocorrelation_steps=None if tau is None else dict(tau),
                steps_per_autocorrelation=d["steps_per_autocorrelation"],
                long_enough=d["long_enough"],
                posterior={
                    n: PosteriorSummary.from_dict(p, f"{where}.posterior.{n}")
                    for n, p in d["posterior"].items()
                },
            )

        return _piece(cls, d, where=where, read=read)


@dataclass(frozen=True)
class ProfileIntervals:
    """95 % profile-likelihood intervals (``--profile-ci``); ``error`` when profiling stopped,
    ``at_bound`` the parameters whose profile reached a bound before the interval's end."""

    intervals: dict[str, tuple[float, float]]
    error: str | None = None
    at_bound: tuple[str, ...] | None = None

    KEYS = ("profile_ci95", "profile_ci95_error", "profile_ci95_at_bound")

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"profile_ci95": {n: list(v) for n, v in self.intervals.items()}}
        if self.error is not None:
            out["profile_ci95_error"] = self.error
        if self.at_bound is not None:
            out["profile_ci95_at_bound"] = list(self.at_bound)
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "method_info") -> ProfileIntervals:
        def read(d: Mapping[str, Any]) -> ProfileIntervals:
            at_bound = d.get("profile_ci95_at_bound")
            return cls(
                {n: (v[0], v[1]) for n, v in d["profile_ci95"].items()},
                d.get("profile_ci95_error"),
                None if at_bound is None else tuple(at_bound),
            )

        return _piece(cls, d, where=where, read=read)


@dataclass(frozen=True)
class FailedEvaluations:
    """Trial points where the model could not be evaluated: how many, and the first message."""

    count: int
    first: str | None

    def to_dict(self) -> dict[str, Any]:
        return {"count": self.count, "first": self.first}

    @classmethod
    def from_dict(
        cls, d: Mapping[str, Any], where: str = "method_info.failed_evaluations"
    ) -> FailedEvaluations:
        return _piece(cls, d, where=where, read=lambda d: cls(d["count"], d["first"]))


@dataclass(frozen=True, kw_only=True)
class IdentificationSummary:
    """Whether the fit identified its free parameters (calib.identification), as recorded."""

    identified: bool
    unmoved: bool
    insensitive: tuple[str, ...]
    confounded: tuple[str, ...]
    rank: int | None
    nvarys: int

    def to_dict(self) -> dict[str, Any]:
        return {
            "identified": self.identified,
            "unmoved": self.unmoved,
            "insensitive": list(self.insensitive),
            "confounded": list(self.confounded),
            "rank": self.rank,
            "nvarys": self.nvarys,
        }

    @classmethod
    def from_dict(
        cls, d: Mapping[str, Any], where: str = "method_info.identification"
    ) -> IdentificationSummary:
        return _piece(
            cls,
            d,
            where=where,
            read=lambda d: cls(
                identified=d["identified"],
                unmoved=d["unmoved"],
                insensitive=tuple(d["insensitive"]),
                confounded=tuple(d["confounded"]),
                rank=d["rank"],
                nvarys=d["nvarys"],
            ),
        )


@dataclass(frozen=True, kw_only=True)
class StartNotes:
    """How the starting values were chosen (``--start``): asked for, used, why, and the values
    the tangent method gave (None where the fit recorded nothing)."""

    requested: str
    method: str
    notes: tuple[str, ...] | None = None
    values: dict[str, float] | None = None
    why: str | None = None

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"requested": self.requested, "method": self.method}
        if self.notes is not None:
            out["notes"] = list(self.notes)
        if self.values is not None:
            out["values"] = dict(self.values)
        if self.why is not None:
            out["why"] = self.why
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "method_info.start") -> StartNotes:
        def read(d: Mapping[str, Any]) -> StartNotes:
            notes, values = d.get("notes"), d.get("values")
            return cls(
                requested=d["requested"],
                method=d["method"],
                notes=None if notes is None else tuple(notes),
                values=None if values is None else dict(values),
                why=d.get("why"),
            )

        return _piece(cls, d, where=where, read=read)


@dataclass(frozen=True)
class DefaultsNotes:
    """What the campaign defaults chose (calib.campaign_defaults): free parameters, per-session
    parameters, and a one-line reason for each decision."""

    free: tuple[str, ...]
    per_session: tuple[str, ...]
    notes: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        return {
            "free": list(self.free),
            "per_session": list(self.per_session),
            "notes": list(self.notes),
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "method_info.defaults") -> DefaultsNotes:
        return _piece(
            cls,
            d,
            where=where,
            read=lambda d: cls(tuple(d["free"]), tuple(d["per_session"]), tuple(d["notes"])),
        )


@dataclass(frozen=True, kw_only=True)
class MethodInfo:
    """``FitResult.method_info`` as records; ``extra`` keeps any other key as it is.

    ``to_dict`` writes the keys in the order calib records them (the global start, the emcee
    optimum and run or the profile intervals, failed evaluations, identification, start,
    defaults), then ``extra``.
    """

    global_start: GlobalStart | None = None
    optimum: dict[str, float] | None = None  # emcee: the least-squares optimum it started from
    emcee: EmceeDiagnostics | None = None
    profile: ProfileIntervals | None = None
    failed_evaluations: FailedEvaluations | None = None
    identification: IdentificationSummary | None = None
    start: StartNotes | None = None
    defaults: DefaultsNotes | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.global_start is not None:
            out["global_start"] = self.global_start.to_dict()
        if self.optimum is not None:
            out["optimum"] = dict(self.optimum)
        if self.emcee is not None:
            out["emcee"] = self.emcee.to_dict()
        if self.profile is not None:
            out |= self.profile.to_dict()
        for key in ("failed_evaluations", "identification", "start", "defaults"):
            piece = getattr(self, key)
            if piece is not None:
                out[key] = piece.to_dict()
        return out | self.extra

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> MethodInfo:
        def get(key: str, read: Any) -> Any:
            return None if key not in d else read(d[key])

        profile = {k: d[k] for k in ProfileIntervals.KEYS if k in d}
        typed = {
            "global_start",
            "optimum",
            "emcee",
            "failed_evaluations",
            "identification",
            "start",
            "defaults",
            *ProfileIntervals.KEYS,
        }
        return cls(
            global_start=get("global_start", GlobalStart.from_dict),
            optimum=get("optimum", dict),
            emcee=get("emcee", EmceeDiagnostics.from_dict),
            profile=ProfileIntervals.from_dict(profile) if profile else None,
            failed_evaluations=get("failed_evaluations", FailedEvaluations.from_dict),
            identification=get("identification", IdentificationSummary.from_dict),
            start=get("start", StartNotes.from_dict),
            defaults=get("defaults", DefaultsNotes.from_dict),
            extra={k: v for k, v in d.items() if k not in typed},
        )


def channel_cleaning_report(d: Mapping[str, Any], where: str) -> ChannelReport:
    """What the Kalman stage did to one channel (ingest's ChannelReport), read back from fit.json."""

    def read(d: Mapping[str, Any]) -> ChannelReport:
        values = {k: d[k] for k in ChannelReport.__dataclass_fields__}
        values["states"], values["densities"] = tuple(d["states"]), dict(d["densities"])
        return ChannelReport(**values)

    return _piece(ChannelReport, d, where=where, read=read)


@dataclass(frozen=True)
class SessionCleaning:
    """The cleaning stage on one session: per channel what was done."""

    enabled: bool
    resample_method: str | None
    channels: dict[str, ChannelReport]

    def to_dict(self) -> dict[str, Any]:
        return {
            "enabled": self.enabled,
            "resample_method": self.resample_method,
            "channels": {c: r.to_dict() for c, r in self.channels.items()},
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str) -> SessionCleaning:
        return _piece(
            cls,
            d,
            where=where,
            read=lambda d: cls(
                d["enabled"],
                d["resample_method"],
                {
                    c: channel_cleaning_report(r, f"{where}.channels.{c}")
                    for c, r in d["channels"].items()
                },
            ),
        )


@dataclass(frozen=True, kw_only=True)
class CleaningSummary:
    """``FitResult.cleaning`` as records: whether the stage ran, per session what it did, and the
    refits that show how its settings move the fitted values (None where nothing is recorded)."""

    enabled: bool | None = None
    sessions: dict[str, SessionCleaning] | None = None
    sensitivity_method: str | None = None
    sensitivity: dict[str, dict[str, float]] | None = None  # run label -> free parameter -> value

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.enabled is not None:
            out["enabled"] = self.enabled
        if self.sessions is not None:
            out["sessions"] = {s: c.to_dict() for s, c in self.sessions.items()}
        if self.sensitivity_method is not None:
            out["sensitivity_method"] = self.sensitivity_method
        if self.sensitivity is not None:
            out["sensitivity"] = {label: dict(v) for label, v in self.sensitivity.items()}
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "cleaning") -> CleaningSummary:
        def read(d: Mapping[str, Any]) -> CleaningSummary:
            sessions, sensitivity = d.get("sessions"), d.get("sensitivity")
            return cls(
                enabled=d.get("enabled"),
                sessions=None
                if sessions is None
                else {
                    s: SessionCleaning.from_dict(c, f"{where}.sessions.{s}")
                    for s, c in sessions.items()
                },
                sensitivity_method=d.get("sensitivity_method"),
                sensitivity=None
                if sensitivity is None
                else {label: dict(v) for label, v in sensitivity.items()},
            )

        return _piece(cls, d, where=where, read=read)
