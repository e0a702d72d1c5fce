"""From session folders to a FitResult: load, pick targets and weights, fit, add provenance.

This is where ingest meets models: a Session's Recording and protocol become the
ExperimentData of a Problem.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from calib.cleaning_stage import CleaningChoice, clean_session
from calib.config import apply_overrides, read_nuisances
from calib.data_start import tangent_start
from calib.errors import CalibError
from calib.fit import DEFAULT_OPTIONS, FitOptions, Progress, fit
from calib.problem import ExperimentData, Nuisance, Problem, Target
from calib.result import FitResult, InputFile
from calib.versions import software_versions
from ingest.cleaning import CleanedRecording
from ingest.noise import estimate_noise_sigma
from ingest.recording import Trace
from ingest.session import ProtocolData, Session, load_session
from models.base import Device, Inputs
from models.errors import SetupError
from models.parameters import ParameterSet
from models.protocol import Protocol
from models.registry import get_device

SIGMA_ESTIMATED = "estimated from the data (MAD of second differences)"
SIGMA_MANIFEST = "given in session.yaml"
SIGMA_TRACE = "per-sample, from the recording"
SIGMA_CLEANED = "measurement noise of the Kalman stage; its flagged samples left out"


def resolve_device(name: str) -> Device:
    """The registered device ``name``; CalibError lists the available ones."""
    try:
        return get_device(name)
    except KeyError as error:
        raise CalibError(str(error.args[0])) from None


def to_protocol(data: ProtocolData) -> Protocol:
    """models.Protocol from the protocol ingest read (same arrays, same units)."""
    return Protocol(data.kind, data.unit, data.time, data.values, data.interpolation)


def to_inputs(device: Device, protocols: Mapping[str, ProtocolData], where: str) -> Inputs:
    """The device's inputs (name -> Protocol) from the protocols a manifest or YAML gave.

    The multi-input form names every input of the device; the single form (keyed by its kind)
    drives a device with one input.
    """
    names = [i.name for i in device.inputs]
    if set(protocols) == set(names):
        return {name: to_protocol(protocols[name]) for name in names}
    if len(protocols) == 1 and len(names) == 1:
        return {names[0]: to_protocol(next(iter(protocols.values())))}
    raise CalibError(
        f"{where}: model '{device.name}' takes the inputs {', '.join(names) or '(none)'}; the "
        f"protocol gives {', '.join(protocols)} (use protocol: {{inputs: {{NAME: ...}}}})"
    )


def targets_of(
    session: Session, device: Device, cleaned: CleanedRecording | None = None
) -> tuple[Target, ...]:
    """Measured channels the device predicts (not the imposed drive), with their noise.

    With a cleaning stage, the targets are the measured samples it did not flag (outliers,
    gaps), weighted by the measurement noise it estimated; the smoothed values go along for the
    report.
    """
    recording = cleaned.recording if cleaned is not None and cleaned.enabled else session.recording
    predicted = {o.name: o.unit for o in device.outputs}
    names = [
        c for c in recording.channels if c in predicted and c not in imposed_kinds(session)
    ]  # the drive is imposed, not predicted
    if not names:
        raise CalibError(
            f"{session.manifest_path}: no measured channel that model '{device.name}' predicts; "
            f"channels: {', '.join(recording.channels) or 'none'}; model outputs: {', '.join(predicted)}"
        )
    return tuple(_target(session, recording[name], cleaned) for name in names)


def imposed_kinds(session: Session) -> set[str]:
    """Kinds of the session's inputs: channels of these kinds are imposed, never fitted."""
    return {p.kind for p in session.inputs_protocols.values()}


def _target(session: Session, trace: Trace, cleaned: CleanedRecording | None) -> Target:
    name = trace.channel
    if cleaned is not None and name in cleaned.channels:
        # fit the measured samples the stage kept, weighted by the measurement noise it found:
        # the smoothed values are correlated from sample to sample, and weighting them by the
        # smoother's sigma as if independent would shrink the standard errors several-fold
        channel = cleaned.channels[name]
        keep = channel.flags == 0
        sigma = np.full(int(keep.sum()), channel.report.measurement_sigma)
        method = f"{SIGMA_CLEANED} ({channel.report.measurement_sigma_method})"
        raw = cleaned.raw[name]
        return Target(name, trace.unit, raw.time[keep], raw.values[keep], sigma, method,
                      trace.values[keep])  # fmt: skip
    if trace.sigma is not None:
        sigma, method = trace.sigma, SIGMA_TRACE
    elif name in session.sigmas:
        sigma, method = session.sigmas[name], SIGMA_MANIFEST
    else:
        try:
            sigma, method = estimate_noise_sigma(trace.values), SIGMA_ESTIMATED
        except ValueError as error:
            raise CalibError(f"{session.manifest_path}: channel '{name}': {error}") from None
    sigma_array = np.broadcast_to(np.asarray(sigma, dtype=float), trace.values.shape)
    return Target(name, trace.unit, trace.time, trace.values, sigma_array, method)


def setup_of(session: Session, device: Device) -> object:
    """The device's validated setup from the session's geometry; the device must match."""
    manifest = session.manifest
    if manifest.device != device.name:
        raise CalibError(
            f"{session.manifest_path}: device is '{manifest.device}' but the command asks for "
            f"model '{device.name}'"
        )
    try:
        return device.setup(manifest.geometry, manifest.ambient_c)
    except SetupError as error:
        raise CalibError(f"{session.manifest_path}: {error}") from None


def experiment_of(
    session: Session, device: Device, cleaned: CleanedRecording | None = None
) -> ExperimentData:
    """ExperimentData of one session for ``device``: setup, protocol, targets with noise."""
    manifest = session.manifest
    setup = setup_of(session, device)
    meta = {
        "path": str(session.folder),
        "device": manifest.device,
        "ambient_c": manifest.ambient_c,
        "description": manifest.description or "",
        "geometry": manifest.geometry,
    }
    return ExperimentData(
        manifest.session,
        setup,
        to_inputs(device, session.inputs_protocols, str(session.manifest_path)),
        targets_of(session, device, cleaned),
        meta,
        manifest.geometry,
        manifest.ambient_c,
    )


def initial_parameters(
    device: Device,
    params_file: str | Path | None = None,
    set_items: Sequence[str] = (),
    free: tuple[str, ...] | None = None,
) -> ParameterSet:
    """The device's defaults with its default free set, then the user's overrides."""
    params = ParameterSet.from_specs(device.parameters, device.default_free)
    return apply_overrides(params, params_file, set_items, free)


STARTS = ("defaults", "tangent")


@dataclass(frozen=True)
class ParameterChoices:
    """The user's parameter options: a P.yaml, ``--set`` items, ``--free`` names, per-session ones."""

    params_file: Path | None = None
    set_items: tuple[str, ...] = ()
    free: tuple[str, ...] | None = None
    per_session: tuple[Nuisance, ...] = ()
    start: str = "defaults"  # or "tangent": As, Af, Ms, Mf (CA, CM) from the data

    def __post_init__(self) -> None:
        if self.start not in STARTS:
            raise CalibError(f"--start '{self.start}' is unknown; expected {' or '.join(STARTS)}")

    def nuisances(self) -> tuple[Nuisance, ...]:
        """Per-session parameters from the file's ``per_session`` section, then the option."""
        chosen = {n.name: n for n in read_nuisances(self.params_file)}
        chosen |= {n.name: n for n in self.per_session}
        return tuple(chosen.values())


def _experiments(
    device: Device, sessions: Sequence[Session], cleaned: Sequence[CleanedRecording | None]
) -> tuple[ExperimentData, ...]:
    names = [s.manifest.session for s in sessions]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise CalibError(f"session id '{duplicated[0]}' is given more than once")
    return tuple(experiment_of(s, device, c) for s, c in zip(sessions, cleaned, strict=True))


DEFAULT_CLEANING = CleaningChoice()
SENSITIVITY_RUNS = (("cleaning off", None), ("process noise x0.5", 0.5), ("process noise x2", 2.0))


def fit_sessions(
    session_paths: Sequence[str | Path],
    model: str | None = None,
    choices: ParameterChoices = ParameterChoices(),
    options: FitOptions = DEFAULT_OPTIONS,
    progress: Progress | None = None,
    command: str = "",
    validate_paths: Sequence[str | Path] = (),
    cleaning: CleaningChoice = DEFAULT_CLEANING,
) -> FitResult:
    """Fit ``model`` (default: the sessions' device) to the sessions; predict ``validate_paths``.

    Parameters start from the device's defaults and default free set, then ``choices`` (with
    ``choices.start == "tangent"`` the free transformation temperatures not set by the user start
    from the tangent method on the sessions' temperature-deformation loops). Each
    session goes through the Kalman cleaning stage unless ``cleaning.enabled`` is False; with
    ``cleaning.sensitivity`` the fit is repeated without cleaning and with the process noise
    halved and doubled, and the fitted values of each run are kept in ``result.cleaning``.
    The result carries the inputs with their sha256, the software versions and ``command``.
    """
    sessions = [load_session(p) for p in session_paths]
    held_out = [load_session(p) for p in validate_paths]
    device = resolve_device(model if model is not None else sessions[0].manifest.device)
    params = initial_parameters(device, choices.params_file, choices.set_items, choices.free)
    nuisances = choices.nuisances()
    start_info: dict[str, object] = {"method": choices.start}
    if choices.start == "tangent":
        experiments = _experiments(device, sessions, [None] * len(sessions))
        start = tangent_start(Problem(device, experiments, params, nuisances))
        params = params.with_values(start.values, source=start.source)
        start_info |= {"values": start.values, "notes": list(start.notes)}

    def run(factor: float | None, progress: Progress | None = None) -> tuple[FitResult, list]:
        everything = [*sessions, *held_out]
        cleaned = [None if factor is None else clean_session(s, factor) for s in everything]
        experiments = _experiments(device, everything, cleaned)
        problem = Problem(device, experiments[: len(sessions)], params, nuisances)
        validation = Problem(device, experiments[len(sessions) :], params) if held_out else None
        return fit(problem, options, progress, validation).result, cleaned

    result, cleaned = run(1.0 if cleaning.enabled else None, progress)
    result = dataclasses.replace(result, method_info=result.method_info | {"start": start_info})
    report: dict[str, object] = {"enabled": cleaning.enabled}
    if cleaning.enabled:
        report["sessions"] = {
            s.manifest.session: c.report()
            for s, c in zip([*sessions, *held_out], cleaned, strict=True)
        }
        if cleaning.sensitivity:
            report["sensitivity"] = {
                label: {n: p.value for n, p in run(factor)[0].parameters.items() if p.vary}
                for label, factor in SENSITIVITY_RUNS
            }
    inputs = tuple(InputFile(f.path, f.sha256) for s in [*sessions, *held_out] for f in s.inputs)
    return dataclasses.replace(
        result, inputs=inputs, versions=software_versions(), command=command, cleaning=report
    )
