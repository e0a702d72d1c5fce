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

from calib.campaign_defaults import CampaignDefaults, campaign_defaults
from calib.cleaning_stage import CleaningChoice, clean_session, no_noise_error
from calib.config import apply_overrides, read_nuisances
from calib.data_start import tangent_start
from calib.errors import CalibError
from calib.fit import DEFAULT_OPTIONS, FitOptions, Progress, fit, start_residual
from calib.parameter_map import ParameterMap
from calib.problem import ExperimentData, Nuisance, Problem, Target
from calib.result import FitResult
from calib.versions import software_versions
from ingest.cleaning import CleanedRecording
from ingest.manifest import MANIFEST_NAME
from ingest.noise import estimate_noise_sigma, noise_problem
from ingest.recording import Trace
from ingest.session import ProtocolData, Session, load_session
from models.base import Device, Inputs
from models.errors import SetupError
from models.parameters import ParameterSet
from models.protocol import Protocol
from models.registry import get_device

SIGMA_ESTIMATED = "estimated from the data (MAD of second differences)"
SIGMA_MANIFEST = f"given in {MANIFEST_NAME}"
SIGMA_TRACE = "per-sample, from the recording"
SIGMA_CLEANED = "measurement noise of the Kalman stage; its flagged samples left out"


def resolve_device(name: str) -> Device:
    """The registered device ``name``; CalibError lists the available ones."""
    try:
        return get_device(name)
    except KeyError as error:
        raise CalibError(str(error.args[0])) from None


def to_protocol(data: ProtocolData) -> Protocol:
    """models.Protocol from the protocol ingest read: the same SI arrays (ingest checked the kind
    and converted its values to the kind's SI unit, which is what a model takes)."""
    return Protocol(data.kind, data.time, data.values, data.interpolation)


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
        problem = noise_problem(trace.values, trace.unit)
        if problem is not None:  # a constant channel: the same error as the cleaning stage's
            raise no_noise_error(session, name, problem)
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


STARTS = ("auto", "defaults", "tangent")


@dataclass(frozen=True)
class ParameterChoices:
    """The user's parameter options: a P.yaml, ``--set`` items, ``--free`` names, per-session ones.

    ``start`` is ``auto`` (the tangent start where the sessions hold temperature-deformation
    loops, else the defaults), ``defaults`` or ``tangent``.
    """

    params_file: Path | None = None
    set_items: tuple[str, ...] = ()
    free: tuple[str, ...] | None = None
    per_session: tuple[Nuisance, ...] = ()
    start: str = "auto"

    def __post_init__(self) -> None:
        if self.start not in STARTS:
            raise CalibError(
                f"--start '{self.start}' is unknown; expected one of {', '.join(STARTS)}"
            )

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


def _campaign_parameters(
    device: Device, sessions: Sequence[Session], choices: ParameterChoices
) -> tuple[ParameterSet, tuple[Nuisance, ...], CampaignDefaults]:
    """The starting parameter set and nuisances: device defaults, campaign, then the user's."""
    base = ParameterSet.from_specs(device.parameters, device.default_free)
    params = apply_overrides(base, choices.params_file, choices.set_items, choices.free)
    nuisances = choices.nuisances()
    experiments = _experiments(device, sessions, [None] * len(sessions))
    defaults = campaign_defaults(
        device, experiments, params, choices.free is not None, bool(nuisances)
    )
    if set(defaults.free) != set(params.free):  # P.yaml's vary flags and --set still win
        params = apply_overrides(
            base.with_free(defaults.free), choices.params_file, choices.set_items, choices.free
        )
    return params, nuisances + defaults.nuisances, defaults


def _start(
    device: Device, sessions: Sequence[Session], params: ParameterSet,
    nuisances: tuple[Nuisance, ...], start: str,
) -> tuple[ParameterSet, dict[str, object]]:  # fmt: skip
    """The starting values: the tangent start where asked (or, with ``auto``, where the data
    allow it and the model accepts it), else the defaults; with what was done and why."""
    info: dict[str, object] = {"requested": start, "method": "defaults"}
    if start == "defaults":
        return params, info
    experiments = _experiments(device, sessions, [None] * len(sessions))
    found = tangent_start(Problem(device, experiments, params, nuisances))
    info["notes"] = list(found.notes)
    if not found.values:
        info["why"] = "no session gave a tangent start; the defaults are used"
        if start == "tangent":
            info["why"] = "--start tangent found nothing to start from; the defaults are used"
        return params, info
    candidate = params.with_values(found.values, source=found.source, origin="data start")
    try:
        problem = Problem(device, experiments, candidate, nuisances)
        start_residual(problem, ParameterMap.for_problem(problem))
    except CalibError as error:
        if start == "tangent":
            raise CalibError(f"--start tangent: {error}; try --start defaults") from None
        info["why"] = f"the tangent start was not used: {error}"
        return params, info
    info |= {"method": "tangent", "values": found.values}
    info["why"] = (
        "asked for by --start tangent" if start == "tangent"
        else "the sessions hold temperature-deformation loops (--start auto)"
    )  # fmt: skip
    return candidate, info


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

    Parameters start from the device's defaults and default free set, extended by what the
    campaign implies (calib.campaign_defaults), then ``choices``; the free transformation
    temperatures not set by the user start from the tangent method where ``choices.start``
    asks for it (``auto``: where the sessions allow it). Each
    session goes through the Kalman cleaning stage unless ``cleaning.enabled`` is False; with
    ``cleaning.sensitivity`` the fit is repeated without cleaning and with the process noise
    halved and doubled, and the fitted values of each run are kept in ``result.cleaning``.
    The result carries the inputs with their sha256, the software versions and ``command``.
    """
    sessions = [load_session(p) for p in session_paths]
    held_out = [load_session(p) for p in validate_paths]
    device = resolve_device(model if model is not None else sessions[0].manifest.device)
    params, nuisances, defaults = _campaign_parameters(device, sessions, choices)
    params, start_info = _start(device, sessions, params, nuisances, choices.start)
    # the cleaning-sensitivity refits need values only: no sampler, no profile intervals
    refit_options = dataclasses.replace(
        options, profile_ci=False,
        method="least_squares" if options.method == "emcee" else options.method,
    )  # fmt: skip

    def run(
        factor: float | None, options: FitOptions, progress: Progress | None = None
    ) -> tuple[FitResult, list]:
        everything = [*sessions, *held_out]
        fitted = {o.name for o in device.outputs}  # other channels need no noise
        cleaned = [None if factor is None else clean_session(s, factor, fitted) for s in everything]
        experiments = _experiments(device, everything, cleaned)
        problem = Problem(device, experiments[: len(sessions)], params, nuisances)
        validation = Problem(device, experiments[len(sessions) :], params) if held_out else None
        return fit(problem, options, progress, validation).result, cleaned

    result, cleaned = run(1.0 if cleaning.enabled else None, options, progress)
    info = result.method_info | {"start": start_info, "defaults": defaults.to_dict()}
    result = dataclasses.replace(result, method_info=info)
    report: dict[str, object] = {"enabled": cleaning.enabled}
    if cleaning.enabled:
        report["sessions"] = {
            s.manifest.session: c.report()
            for s, c in zip([*sessions, *held_out], cleaned, strict=True)
        }
        if cleaning.sensitivity:
            report["sensitivity_method"] = refit_options.method
            report["sensitivity"] = {
                label: {
                    n: p.value
                    for n, p in run(factor, refit_options)[0].parameters.items()
                    if p.vary
                }
                for label, factor in SENSITIVITY_RUNS
            }
    inputs = tuple(f for s in [*sessions, *held_out] for f in s.inputs)
    return dataclasses.replace(
        result, inputs=inputs, versions=software_versions(), command=command, cleaning=report
    )
