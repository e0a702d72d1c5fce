"""The calibrated model as ``calib plan`` sees it: fit.json's values and sessions rebuilt as
experiments, and candidate experiments made from them.

A fitted session is rebuilt from fit.json: its geometry and ambient (``sessions``), the samples
it fitted with their noise (``series``: times and sigma; the measured values play no part in
the sensitivities) and its fitted per-session values; only its protocol is read from the
session folder (the caller passes the inputs). A candidate is a copy of one of them with the
candidate's overrides, sampled on a regular grid unless it keeps the session's own times.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from calib.config import nuisance_of
from calib.errors import CalibError
from calib.experiments import to_inputs
from calib.plan_candidates import Candidate
from calib.problem import Ambient, ExperimentData, GeometryValue, Nuisance, Target
from calib.result import FitResult
from ingest.channels import CHANNELS
from models.base import Device, Inputs
from models.errors import SetupError
from models.parameters import ParameterSet


@dataclass(frozen=True, kw_only=True)
class Calibrated:
    """Device, fitted parameters, fitted experiments with their nuisances and values."""

    device: Device
    params: ParameterSet  # fitted values; the fit's free parameters vary
    experiments: tuple[ExperimentData, ...]
    nuisances: tuple[Nuisance, ...]
    per_session: tuple[dict[str, float], ...]  # fitted nuisance values, per experiment
    stderr: dict[str, float]  # fit.json's standard errors by reported name
    units: dict[str, str]  # unit of every reported parameter
    redchi: float


def split_name(name: str) -> tuple[str, str] | None:
    """``("time_offset", "s1")`` from ``"time_offset[s1]"``; None for a shared parameter."""
    if not name.endswith("]") or "[" not in name:
        return None
    base, _, session = name[:-1].partition("[")
    return base, session


def calibrated_from(result: FitResult, device: Device, inputs: Mapping[str, Inputs]) -> Calibrated:
    """The calibrated model of ``result`` (converged or not identified; not a failed fit: its
    values are no optimum); ``inputs`` per fitted session."""
    if result.status == "failed":
        raise CalibError(
            "fit.json: status is 'failed'; plan needs a converged (or not_identified) fit"
        )
    shared = {n: p for n, p in result.parameters.items() if split_name(n) is None}
    free = [n for n, p in shared.items() if p.vary]
    known = {spec.name for spec in device.parameters}
    unknown = sorted(set(shared) - known)
    if unknown:
        raise CalibError(
            f"fit.json: parameter '{unknown[0]}' is not one of model '{device.name}' (a fit "
            "of another version of the model?)"
        )
    params = ParameterSet.from_specs(device.parameters, free).with_overrides(
        {n: {"value": p.value, "min": p.min, "max": p.max} for n, p in shared.items()}
    )  # fit.json's bounds: a P.yaml may have changed the model's
    fitted = [s for s, meta in result.sessions.items() if meta.get("role", "fit") == "fit"]
    nuisances: dict[str, Nuisance] = {}
    values: dict[str, dict[str, float]] = {s: {} for s in fitted}
    for name, p in result.parameters.items():
        parts = split_name(name)
        if parts is None:
            continue
        base, session = parts
        if base not in nuisances:
            nuisances[base] = nuisance_of(
                base, {"min": p.min, "max": p.max}, device=device, where="fit.json"
            )
        values.setdefault(session, {})[base] = p.value
    experiments = tuple(_fitted_experiment(result, device, session, inputs) for session in fitted)
    return Calibrated(
        device=device,
        params=params,
        experiments=experiments,
        nuisances=tuple(nuisances.values()),
        per_session=tuple(values[s] for s in fitted),
        stderr={n: p.stderr for n, p in result.parameters.items() if p.stderr is not None},
        units={n: p.unit for n, p in result.parameters.items()},
        redchi=result.redchi,
    )


def _fitted_experiment(
    result: FitResult, device: Device, session: str, inputs: Mapping[str, Inputs]
) -> ExperimentData:
    meta = result.sessions[session]
    series = result.series.get(session)
    if not series:
        raise CalibError(f"fit.json: session '{session}' has no fitted series")
    for key in ("geometry", "ambient_c"):
        if key not in meta:
            raise CalibError(f"fit.json: sessions.{session}: missing '{key}'")
    geometry, ambient_c = meta["geometry"], float(meta["ambient_c"])
    targets = tuple(
        Target(
            channel=c,
            unit=s.unit,
            time=s.time,
            values=s.measured,
            sigma=s.sigma,
            sigma_method="fit.json",
        )
        for c, s in series.items()
    )
    return ExperimentData(
        session=session,
        setup=device.setup(geometry, ambient_c),
        inputs=inputs[session],
        targets=targets,
        meta=dict(meta),
        geometry=geometry,
        ambient_c=ambient_c,
    )


def _merged(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(dict(base))
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merged(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def applicable(nuisances: Sequence[Nuisance], experiment: ExperimentData) -> tuple[Nuisance, ...]:
    return tuple(n for n in nuisances if n.applies_to(experiment))


def candidate_experiment(
    calibrated: Calibrated, candidate: Candidate
) -> tuple[ExperimentData, dict[str, float], str]:
    """(experiment, its nuisance values, template session) of a candidate, with no data: the
    targets' values are zeros (only the model's sensitivities and the noise matter)."""
    spec, where = candidate.spec, candidate.where
    sessions = [e.session for e in calibrated.experiments]
    if spec.like not in sessions:
        raise CalibError(
            f"{where}.like: '{spec.like}' is not a fitted session of fit.json; "
            f"expected one of {', '.join(sessions)}"
        )
    index = sessions.index(spec.like)
    template, fitted_values = calibrated.experiments[index], calibrated.per_session[index]
    device = calibrated.device
    geometry = _merged(template.geometry, spec.geometry or {})
    ambient_c = spec.ambient_c
    if ambient_c is None:
        ambient_c = fitted_values.get(Ambient.name, template.ambient_c)
    try:
        setup = device.setup(geometry, ambient_c)
    except SetupError as error:
        raise CalibError(f"{where}.geometry: {error}") from None
    inputs = template.inputs
    if candidate.protocol is not None:
        inputs = to_inputs(device, candidate.protocol, f"{where}.protocol")
    targets = _targets(template, candidate, device, inputs)
    experiment = ExperimentData(
        session=spec.name,
        setup=setup,
        inputs=inputs,
        targets=targets,
        meta={"like": spec.like},
        geometry=geometry,
        ambient_c=float(ambient_c),
    )
    values = {}
    for n in applicable(calibrated.nuisances, experiment):
        overridden = (
            isinstance(n.quantity, Ambient)
            and spec.ambient_c is not None
            or isinstance(n.quantity, GeometryValue)
            and _has_path(spec.geometry or {}, n.quantity.path)
        )
        if overridden or n.name not in fitted_values:
            values[n.name] = n.initial(experiment)  # the candidate's own geometry and ambient
        else:
            values[n.name] = fitted_values[n.name]  # as fitted for the session it is like
    return experiment, values, spec.like


def _has_path(mapping: Mapping[str, Any], path: Sequence[str]) -> bool:
    node: Any = mapping
    for key in path:
        if not isinstance(node, Mapping) or key not in node:
            return False
        node = node[key]
    return True


def _targets(
    template: ExperimentData, candidate: Candidate, device: Device, inputs: Inputs
) -> tuple[Target, ...]:
    spec, where = candidate.spec, candidate.where
    by_channel = {t.channel: t for t in template.targets}
    channels = spec.channels or {c: None for c in by_channel}
    outputs = {o.name for o in device.outputs}
    imposed = {p.kind for p in inputs.values()}  # the drive is imposed, not predicted
    start = min(float(t.time[0]) for t in template.targets)
    regular = spec.duration_s is not None or spec.rate_hz is not None
    targets = []
    for channel, sigma in channels.items():
        key = f"{where}.channels.{channel}"
        if channel not in outputs or channel in imposed:
            raise CalibError(
                f"{key}: model '{device.name}' does not predict '{channel}' here; it predicts "
                f"{', '.join(sorted(outputs - imposed))}"
            )
        known = by_channel.get(channel)
        if sigma is None and known is None:
            raise CalibError(
                f"{key}: '{spec.like}' did not record this channel; give its 1-sigma noise "
                f"[{CHANNELS[channel].unit}]"
            )
        noise = float(np.median(known.sigma)) if sigma is None else float(sigma)
        if known is not None and not regular:
            time = known.time  # the session's own samples: a repeat is the same experiment
        else:
            reference = known or next(iter(by_channel.values()))
            dt = 1.0 / spec.rate_hz if spec.rate_hz else float(np.median(np.diff(reference.time)))
            duration = spec.duration_s or float(reference.time[-1] - reference.time[0]) + dt
            time = start + dt * np.arange(max(int(round(duration / dt)), 1))
        targets.append(
            Target(
                channel=channel,
                unit=CHANNELS[channel].unit,
                time=time,
                values=np.zeros(time.size),
                sigma=np.full(time.size, noise),
                sigma_method=f"planned ({where})",
            )
        )
    return tuple(targets)
