"""One session as the fitter sees it: where ingest meets models.

A Session's protocols become the device's inputs (models.Protocol), its geometry the device's
setup, and the measured channels the device predicts its targets: either the recorded samples
with the noise the recording, the manifest or an estimate gives (`RecordedTargets`), or the
samples the Kalman cleaning stage kept, weighted by the measurement noise it found
(`CleanedTargets`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from calib.cleaning_stage import no_noise_error
from calib.errors import CalibError
from calib.problem import ExperimentData, Target
from ingest.cleaning import CleanedRecording
from ingest.manifest import MANIFEST_NAME
from ingest.noise import estimate_noise_sigma, noise_problem
from ingest.recording import Recording, Trace
from ingest.session import ProtocolData, Session
from models.base import Device, Inputs
from models.errors import SetupError
from models.protocol import Protocol
from models.registry import get_device

SIGMA_ESTIMATED = "estimated from the data (MAD of second differences)"
SIGMA_MANIFEST = f"given in {MANIFEST_NAME}"
SIGMA_TRACE = "per-sample, from the recording"
SIGMA_CLEANED = "measurement noise of the Kalman stage; its flagged samples left out"


def resolve_device(name: str, where: str | None = None) -> Device:
    """The registered device ``name``; CalibError (prefixed with ``where``, e.g. the manifest
    and its key) lists the available ones."""
    try:
        return get_device(name)
    except KeyError as error:
        prefix = f"{where}: " if where else ""
        raise CalibError(prefix + str(error.args[0])) from None


def to_protocol(data: ProtocolData) -> Protocol:
    """models.Protocol from the protocol ingest read: the same SI arrays (ingest checked the kind
    and converted its values to the kind's SI unit, which is what a model takes)."""
    return Protocol(
        kind=data.kind, time=data.time, values=data.values, interpolation=data.interpolation
    )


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


def imposed_kinds(session: Session) -> set[str]:
    """Kinds of the session's inputs: channels of these kinds are imposed, never fitted."""
    return {p.kind for p in session.inputs_protocols.values()}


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


def _fitted_channels(session: Session, device: Device, recording: Recording) -> list[str]:
    """Measured channels the device predicts (not the imposed drive); CalibError if none."""
    predicted = {o.name: o.unit for o in device.outputs}
    names = [
        c for c in recording.channels if c in predicted and c not in imposed_kinds(session)
    ]  # the drive is imposed, not predicted
    if not names:
        raise CalibError(
            f"{session.manifest_path}: no measured channel that model '{device.name}' predicts; "
            f"channels: {', '.join(recording.channels) or 'none'}; model outputs: {', '.join(predicted)}"
        )
    return names


def _recorded_target(session: Session, trace: Trace) -> Target:
    """The recorded samples, weighted by the recording's, the manifest's or an estimated sigma."""
    name = trace.channel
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
    return Target(
        channel=name,
        unit=trace.unit,
        time=trace.time,
        values=trace.values,
        sigma=sigma_array,
        sigma_method=method,
    )


@dataclass(frozen=True)
class RecordedTargets:
    """Targets as recorded: every sample, with its noise (cleaning off)."""

    def targets(self, session: Session, device: Device) -> tuple[Target, ...]:
        recording = session.recording
        names = _fitted_channels(session, device, recording)
        return tuple(_recorded_target(session, recording[name]) for name in names)


@dataclass(frozen=True)
class CleanedTargets:
    """Targets through the Kalman stage: the measured samples it did not flag (outliers, gaps),
    weighted by the measurement noise it estimated; the smoothed values go along for the report.
    """

    cleaned: CleanedRecording

    def targets(self, session: Session, device: Device) -> tuple[Target, ...]:
        cleaned = self.cleaned
        recording = cleaned.recording if cleaned.enabled else session.recording
        names = _fitted_channels(session, device, recording)
        return tuple(
            self._target(recording[name])
            if name in cleaned.channels
            else _recorded_target(session, recording[name])
            for name in names
        )

    def _target(self, trace: Trace) -> Target:
        # fit the measured samples the stage kept, weighted by the measurement noise it found:
        # the smoothed values are correlated from sample to sample, and weighting them by the
        # smoother's sigma as if independent would shrink the standard errors several-fold
        name = trace.channel
        channel = self.cleaned.channels[name]
        keep = channel.flags == 0
        sigma = np.full(int(keep.sum()), channel.report.measurement_sigma)
        method = f"{SIGMA_CLEANED} ({channel.report.measurement_sigma_method})"
        raw = self.cleaned.raw[name]
        return Target(
            channel=name,
            unit=trace.unit,
            time=raw.time[keep],
            values=raw.values[keep],
            sigma=sigma,
            sigma_method=method,
            clean=trace.values[keep],
        )


Targets = RecordedTargets | CleanedTargets


def experiment_of(session: Session, device: Device, targets: Targets) -> ExperimentData:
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
        session=manifest.session,
        setup=setup,
        inputs=to_inputs(device, session.inputs_protocols, str(session.manifest_path)),
        targets=targets.targets(session, device),
        meta=meta,
        geometry=manifest.geometry,
        ambient_c=manifest.ambient_c,
    )


def experiments_of(
    device: Device, sessions: Sequence[Session], targets: Sequence[Targets]
) -> tuple[ExperimentData, ...]:
    """The sessions' experiments; a session id given twice is an error."""
    names = [s.manifest.session for s in sessions]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise CalibError(f"session id '{duplicated[0]}' is given more than once")
    return tuple(experiment_of(s, device, t) for s, t in zip(sessions, targets, strict=True))
