"""Typed records of what ``FitResult.method_info`` and ``FitResult.cleaning`` hold.

The dicts stay what fit.json holds (their layout is the file's); these records read them, and
their ``to_dict`` gives the same dict back (keys, order and values) for what calib writes.
No I/O here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from calib.errors import ResultError
from ingest.cleaning import ChannelReport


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
    # the kept chain of each reported parameter, walkers x steps, thinned by ``trace_thin``
    # (None: a result written before the trace was kept)
    trace: dict[str, list[list[float]]] | None = None
    trace_thin: int = 1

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
        } | ({} if self.trace is None else {"trace_thin": self.trace_thin, "trace": self.trace})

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
                trace=d.get("trace"),
                trace_thin=d.get("trace_thin", 1),
            )

        return _piece(cls, d, where=where, read=read)


@dataclass(frozen=True)
class ProfileCurve:
    """One parameter's profile: the values it was held at [its unit] and the rise of chi-square
    of the refit there over the best fit (Delta chi-square [1], 0 at the estimate), by value."""

    values: tuple[float, ...]
    delta_chisqr: tuple[float, ...]

    def to_dict(self) -> dict[str, Any]:
        return {"value": list(self.values), "delta_chisqr": list(self.delta_chisqr)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str) -> ProfileCurve:
        def read(d: Mapping[str, Any]) -> ProfileCurve:
            values, rise = tuple(map(float, d["value"])), tuple(map(float, d["delta_chisqr"]))
            if len(values) != len(rise):
                raise ValueError(f"{len(values)} values but {len(rise)} delta_chisqr")
            return cls(values, rise)

        return _piece(cls, d, where=where, read=read)


@dataclass(frozen=True, kw_only=True)
class ProfileCurves:
    """The profiles behind the profile intervals: how the intervals were found (``method``), at
    which ``level``, the Delta chi-square ``threshold`` [1] an interval end reaches, and each
    parameter's curve (every refit the search made, with the estimate at 0)."""

    method: str
    level: float
    threshold: float
    curves: dict[str, ProfileCurve]

    def to_dict(self) -> dict[str, Any]:
        return {
            "method": self.method,
            "level": self.level,
            "threshold_delta_chisqr": self.threshold,
            "curves": {n: c.to_dict() for n, c in self.curves.items()},
        }

    @classmethod
    def from_dict(
        cls, d: Mapping[str, Any], where: str = "method_info.profile_ci95_curves"
    ) -> ProfileCurves:
        return _piece(
            cls,
            d,
            where=where,
            read=lambda d: cls(
                method=str(d["method"]),
                level=float(d["level"]),
                threshold=float(d["threshold_delta_chisqr"]),
                curves={
                    n: ProfileCurve.from_dict(c, f"{where}.curves.{n}")
                    for n, c in d["curves"].items()
                },
            ),
        )


@dataclass(frozen=True)
class ProfileIntervals:
    """95 % profile-likelihood intervals (``--profile-ci``); ``error`` when profiling stopped,
    ``at_bound`` the parameters whose profile reached a bound before the interval's end, and
    ``curves`` the profiles themselves (None in a result written before they were kept)."""

    intervals: dict[str, tuple[float, float]]
    error: str | None = None
    at_bound: tuple[str, ...] | None = None
    curves: ProfileCurves | None = None

    KEYS = ("profile_ci95", "profile_ci95_error", "profile_ci95_at_bound", "profile_ci95_curves")

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"profile_ci95": {n: list(v) for n, v in self.intervals.items()}}
        if self.error is not None:
            out["profile_ci95_error"] = self.error
        if self.at_bound is not None:
            out["profile_ci95_at_bound"] = list(self.at_bound)
        if self.curves is not None:
            out["profile_ci95_curves"] = self.curves.to_dict()
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "method_info") -> ProfileIntervals:
        def read(d: Mapping[str, Any]) -> ProfileIntervals:
            at_bound, curves = d.get("profile_ci95_at_bound"), d.get("profile_ci95_curves")
            return cls(
                {n: (v[0], v[1]) for n, v in d["profile_ci95"].items()},
                d.get("profile_ci95_error"),
                None if at_bound is None else tuple(at_bound),
                None if curves is None else ProfileCurves.from_dict(curves),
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
