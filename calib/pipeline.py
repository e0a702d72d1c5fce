"""From session folders to a FitResult, in steps:

1. load the sessions (fitted and held out) and pick the device;
2. the campaign's parameters: the device's defaults and free set, what the campaign implies
   (calib.campaign_defaults), the user's P.yaml (read once), ``--set``, ``--free`` and
   per-session parameters; then the starting values (the defaults, or the tangent start);
3. the experiments: each session's targets cleaned by the Kalman stage or as recorded (a
   `Treatment`);
4. the fit, predicting the held-out sessions;
5. the cleaning-sensitivity refit (cleaning off);
6. provenance: the inputs with their sha256, the software versions and the command.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from calib.campaign_defaults import CampaignDefaults, campaign_defaults
from calib.cleaning_stage import CleaningChoice, clean_session
from calib.config import (
    ParameterFile,
    apply_overrides,
    per_session_nuisances,
    read_parameter_file,
)
from calib.data_start import tangent_start
from calib.errors import CalibError
from calib.experiments import CleanedTargets, RecordedTargets, experiments_of, resolve_device
from calib.fit import DEFAULT_OPTIONS, FitOptions, Progress, fit, start_residual
from calib.parameter_map import ParameterMap
from calib.problem import ExperimentData, Nuisance, Problem
from calib.result import FitResult
from calib.versions import run_context, software_versions
from ingest.cleaning import CleanedRecording
from ingest.session import Session, load_session
from models.base import Device
from models.parameters import ParameterSet


def initial_parameters(
    device: Device,
    *,
    params_file: str | Path | None = None,
    set_items: Sequence[str] = (),
    free: tuple[str, ...] | None = None,
) -> ParameterSet:
    """The device's defaults with its default free set, then the user's overrides."""
    params = ParameterSet.from_specs(device.parameters, device.default_free)
    return apply_overrides(
        params, params_file=read_parameter_file(params_file), set_items=set_items, free=free
    )


STARTS = ("auto", "defaults", "tangent")


@dataclass(frozen=True, kw_only=True)
class ParameterChoices:
    """The user's parameter options: a P.yaml, ``--set`` items, ``--free`` names, and the names
    of ``--per-session`` parameters (parsed with the device, with P.yaml's ``per_session``).

    ``start`` is ``auto`` (the tangent start where the sessions hold temperature-deformation
    loops, else the defaults), ``defaults`` or ``tangent``.
    """

    params_file: Path | None = None
    set_items: tuple[str, ...] = ()
    free: tuple[str, ...] | None = None
    per_session: tuple[str, ...] = ()
    start: str = "auto"

    def __post_init__(self) -> None:
        if self.start not in STARTS:
            raise CalibError(
                f"--start '{self.start}' is unknown; expected one of {', '.join(STARTS)}"
            )


@dataclass(frozen=True)
class NoCleaning:
    """Fit the recorded samples, each weighted by its given or estimated noise."""


@dataclass(frozen=True)
class Cleaning:
    """Fit what the Kalman stage kept, its process noise scaled by ``process_noise_factor``."""

    process_noise_factor: float = 1.0


Treatment = NoCleaning | Cleaning
DEFAULT_CLEANING = CleaningChoice()
# Process noise halved and doubled were refits too, and gave the main fit's values to the last
# bit on both demo examples (issue 15): the fit uses the raw samples the stage did not flag,
# weighted by the measurement noise, so the process noise moves a fit only through the flags;
# the refits cost as much as the fit (an emcee fit: least-squares refits) and told nothing.
SENSITIVITY_RUNS: tuple[tuple[str, Treatment], ...] = (("cleaning off", NoCleaning()),)


@dataclass(frozen=True, kw_only=True)
class Campaign:
    """What the fits of a campaign start from: parameters, nuisances, and why."""

    params: ParameterSet
    nuisances: tuple[Nuisance, ...]
    defaults: CampaignDefaults
    start: dict[str, object]  # how the starting values were chosen (method_info.start)


def campaign_parameters(
    device: Device, sessions: Sequence[Session], choices: ParameterChoices
) -> Campaign:
    """The starting parameters and nuisances: device defaults, campaign, then the user's."""
    params_file = read_parameter_file(choices.params_file)
    base = ParameterSet.from_specs(device.parameters, device.default_free)
    params = _user_parameters(base, params_file, choices)
    nuisances = per_session_nuisances(device, params_file, choices.per_session)
    experiments = experiments_of(device, sessions, [RecordedTargets()] * len(sessions))
    defaults = campaign_defaults(
        device,
        experiments,
        params=params,
        free_given=choices.free is not None,
        per_session_given=bool(nuisances),
    )
    if set(defaults.free) != set(params.free):  # P.yaml's vary flags and --set still win
        params = _user_parameters(base.with_free(defaults.free), params_file, choices)
    nuisances += defaults.nuisances
    params, start = starting_values(
        device, experiments=experiments, params=params, nuisances=nuisances, start=choices.start
    )
    return Campaign(params=params, nuisances=nuisances, defaults=defaults, start=start)


def _user_parameters(
    params: ParameterSet, params_file: ParameterFile | None, choices: ParameterChoices
) -> ParameterSet:
    return apply_overrides(
        params, params_file=params_file, set_items=choices.set_items, free=choices.free
    )


def starting_values(
    device: Device,
    *,
    experiments: tuple[ExperimentData, ...],
    params: ParameterSet,
    nuisances: tuple[Nuisance, ...],
    start: str,
) -> tuple[ParameterSet, dict[str, object]]:
    """The starting values: the tangent start where asked (or, with ``auto``, where the data
    allow it and the model accepts it), else the defaults; with what was done and why."""
    info: dict[str, object] = {"requested": start, "method": "defaults"}
    if start == "defaults":
        return params, info
    found = tangent_start(
        Problem(device, experiments=experiments, params=params, nuisances=nuisances)
    )
    info["notes"] = list(found.notes)
    if not found.values:
        info["why"] = "no session gave a tangent start; the defaults are used"
        if start == "tangent":
            info["why"] = "--start tangent found nothing to start from; the defaults are used"
        return params, info
    candidate = params.with_values(found.values, source=found.source, origin="data start")
    try:
        problem = Problem(device, experiments=experiments, params=candidate, nuisances=nuisances)
        start_residual(problem, ParameterMap.for_problem(problem))
    except CalibError as error:
        if start == "tangent":
            raise CalibError(f"--start tangent: {error}; try --start defaults") from None
        info["why"] = f"the tangent start was not used: {error}"
        return params, info
    info |= {"method": "tangent", "values": found.values}
    info["why"] = (
        "asked for by --start tangent"
        if start == "tangent"
        else "the sessions hold temperature-deformation loops (--start auto)"
    )
    return candidate, info


@dataclass(frozen=True)
class Prepared:
    """The experiments of the fitted and held-out sessions, and their cleaning (if any)."""

    fitted: tuple[ExperimentData, ...]
    held_out: tuple[ExperimentData, ...]
    cleaned: tuple[CleanedRecording, ...]  # one per session, fitted then held out; or none


def prepare(
    device: Device,
    *,
    sessions: Sequence[Session],
    held_out: Sequence[Session],
    treatment: Treatment,
) -> Prepared:
    """The experiments of all sessions under ``treatment``."""
    everything = [*sessions, *held_out]
    cleaned: tuple[CleanedRecording, ...] = ()
    if isinstance(treatment, Cleaning):
        fitted = {o.name for o in device.outputs}  # other channels need no noise
        factor = treatment.process_noise_factor
        cleaned = tuple(clean_session(s, factor, fitted) for s in everything)
        targets = [CleanedTargets(c) for c in cleaned]
    else:
        targets = [RecordedTargets()] * len(everything)
    experiments = experiments_of(device, everything, targets)
    n = len(sessions)
    return Prepared(experiments[:n], experiments[n:], cleaned)


def fit_prepared(
    device: Device,
    *,
    prepared: Prepared,
    campaign: Campaign,
    options: FitOptions,
    progress: Progress | None = None,
) -> FitResult:
    """Fit the campaign's parameters to the fitted experiments; predict the held-out ones."""
    problem = Problem(
        device, experiments=prepared.fitted, params=campaign.params, nuisances=campaign.nuisances
    )
    validation = (
        Problem(device, experiments=prepared.held_out, params=campaign.params)
        if prepared.held_out
        else None
    )
    return fit(problem, options=options, progress=progress, validation=validation).result


def sensitivity_refits(
    device: Device,
    *,
    sessions: Sequence[Session],
    held_out: Sequence[Session],
    campaign: Campaign,
    options: FitOptions,
) -> tuple[str, dict[str, dict[str, float]]]:
    """(method, fitted free values per run) of the cleaning-sensitivity refits: values only,
    so no sampler (emcee refits by least squares) and no profile intervals."""
    method = "least_squares" if options.method == "emcee" else options.method
    refit = dataclasses.replace(options, profile_ci=False, method=method)
    runs = {}
    for label, treatment in SENSITIVITY_RUNS:
        result = fit_prepared(
            device,
            prepared=prepare(device, sessions=sessions, held_out=held_out, treatment=treatment),
            campaign=campaign,
            options=refit,
        )
        runs[label] = {n: p.value for n, p in result.parameters.items() if p.vary}
    return refit.method, runs


def fit_sessions(
    session_paths: Sequence[str | Path],
    *,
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
    ``cleaning.sensitivity`` the fit is repeated without cleaning, and the fitted values of
    that run are kept in ``result.cleaning``.
    The result carries the inputs with their sha256, the software versions and ``command``.
    """
    sessions = [load_session(p) for p in session_paths]
    held_out = [load_session(p) for p in validate_paths]
    device = (
        resolve_device(model, "--model")
        if model is not None
        else resolve_device(sessions[0].manifest.device, f"{sessions[0].manifest_path}: device")
    )
    campaign = campaign_parameters(device, sessions, choices)
    treatment = Cleaning() if cleaning.enabled else NoCleaning()
    prepared = prepare(device, sessions=sessions, held_out=held_out, treatment=treatment)
    result = fit_prepared(
        device, prepared=prepared, campaign=campaign, options=options, progress=progress
    )
    info = result.method_info | {
        "start": campaign.start,
        "defaults": campaign.defaults.to_dict(),
        "run": run_context(),  # when, where and from which folder (the report's provenance)
    }
    report: dict[str, object] = {"enabled": cleaning.enabled}
    if cleaning.enabled:
        everything = [*sessions, *held_out]
        report["sessions"] = {
            s.manifest.session: c.report()
            for s, c in zip(everything, prepared.cleaned, strict=True)
        }
        if cleaning.sensitivity:
            method, runs = sensitivity_refits(
                device, sessions=sessions, held_out=held_out, campaign=campaign, options=options
            )
            report |= {"sensitivity_method": method, "sensitivity": runs}
    return dataclasses.replace(
        result,
        method_info=info,
        inputs=tuple(f for s in [*sessions, *held_out] for f in s.inputs),
        versions=software_versions(),
        command=command,
        cleaning=report,
    )
