"""The cleaning stage: raw Recording -> clean Recording with per-sample sigma, and a report.

``clean_recording`` runs the Kalman filter + RTS smoother of ``ingest.kalman`` on every channel
that has a model (``MODEL_OF_CHANNEL``), with its noise settings given or estimated from the
data (``ingest.noise_tuning``), and keeps, per channel, the settings used, how each was chosen
and the number of flagged samples. Pure numerics on Traces.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ingest.errors import FilterSettingError
from ingest.kalman import (
    BIAS_RATE_PRIOR_SIGMAS,
    MODEL_OF_CHANNEL,
    RATE_PRIOR_SAMPLES,
    ChannelSettings,
    FilterModel,
    FilterRun,
    angle_model,
    filter_values,
    force_model,
    rate_model,
)
from ingest.noise import estimate_noise_sigma
from ingest.noise_tuning import maximize_likelihood, quiet_segment_sigma
from ingest.recording import Provenance, Recording, Trace
from ingest.resample import resample_recording
from ingest.timestamps import missing_samples

BLOCK_NAMES = {"force": ("force", "bias"), "angle": ("angle",), "rate": ("value",)}
PATH_NAMES = {"fast": "numba fast path (ingest.kalman_fast)", "reference": "filterpy KalmanFilter + rts_smoother"}  # fmt: skip


@dataclass(frozen=True, kw_only=True)
class CleaningSettings:
    """Settings of the whole stage.

    Parameters
    ----------
    channels : per-channel overrides; other channels get ``ChannelSettings(MODEL_OF_CHANNEL[c])``.
    quiet_segment : (start, end) [s]: no stimulus from start until the change at end (e.g. the
        protocol's first step), used for the measurement noise of every channel without a
        given sigma; the samples used are ``ingest.noise_tuning.quiet_samples`` (half-open, and
        the last sample before the change left out).
    passthrough : channels left as they are (not filtered, not in the report), e.g. a constant
        imposed input that has no noise to estimate.
    process_noise_factor : multiplies every process-noise density after it is chosen (the
        report's sensitivity runs use 0.5 and 2).
    path : ``"fast"`` (numba) or ``"reference"`` (filterpy); the same numbers to 1e-9.
    resample_step_s : if given, every clean channel is put on one common time base (see
        ``ingest.resample``); None keeps each channel's own time stamps.
    enabled : False returns the recording unchanged (the switch to turn cleaning off).
    """

    channels: Mapping[str, ChannelSettings] = field(default_factory=dict)
    quiet_segment: tuple[float, float] | None = None
    passthrough: frozenset[str] = frozenset()
    process_noise_factor: float = 1.0
    path: str = "fast"
    resample_step_s: float | None = None
    enabled: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.process_noise_factor) and self.process_noise_factor > 0):
            raise FilterSettingError(
                f"cleaning process_noise_factor: expected > 0, found {self.process_noise_factor!r}"
            )
        if self.path not in PATH_NAMES:
            raise FilterSettingError(
                f"cleaning path: expected fast or reference, found '{self.path}'"
            )
        object.__setattr__(self, "channels", MappingProxyType(dict(self.channels)))
        object.__setattr__(self, "passthrough", frozenset(self.passthrough))


@dataclass(frozen=True, kw_only=True)
class ChannelReport:
    """What was done to one channel, for the report (all plain values)."""

    channel: str
    unit: str
    model: str
    states: tuple[str, ...]
    measurement_sigma: float
    measurement_sigma_method: str
    densities: Mapping[str, float]
    density_method: str
    gate_chi2: float
    max_spike_run: int
    samples: int
    outliers: int
    missing: int
    level_changes: int
    log_likelihood: float
    raw_minus_clean_rms: float
    path: str

    def to_dict(self) -> dict[str, object]:
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        out["states"], out["densities"] = list(self.states), dict(self.densities)
        return out


@dataclass(frozen=True, kw_only=True)
class ChannelCleaning:
    """Report and arrays of one cleaned channel: raw Trace, flags, smoothed states and sigmas,
    and the level-change variance added per sample (> 0 where the filter found a step)."""

    report: ChannelReport
    raw: Trace
    flags: np.ndarray
    states: np.ndarray
    state_sigma: np.ndarray
    jumps: np.ndarray


@dataclass(frozen=True, kw_only=True)
class CleanedRecording:
    """The clean Recording, the raw one, and per channel what was done."""

    recording: Recording
    raw: Recording
    channels: Mapping[str, ChannelCleaning]
    resample_method: str | None
    enabled: bool

    def report(self) -> dict[str, object]:
        """JSON-ready summary: per channel settings, methods and flag counts."""
        return {
            "enabled": self.enabled,
            "resample_method": self.resample_method,
            "channels": {c: v.report.to_dict() for c, v in self.channels.items()},
        }


def _measurement_noise(
    name: str,
    time: np.ndarray,
    values: np.ndarray,
    *,
    sigma: np.ndarray | None,
    given: float | None,
    quiet: tuple[float, float] | None,
    source: str = "the settings",
) -> tuple[float, np.ndarray | None, str]:
    """(sigma, per-sample variance or None, method) of a series' measurement noise."""
    if given is not None:
        return float(given), None, f"given in {source}"
    if sigma is not None:
        return float(np.median(sigma)), np.square(sigma), "per-sample, from the recording"
    if quiet is not None:
        found = quiet_segment_sigma(time, values, start_s=quiet[0], end_s=quiet[1], what=name)
        return (
            found,
            None,
            (
                f"quiet segment {quiet[0]:g}..{quiet[1]:g} s, up to one sample "
                "before the change (residual of a line fit)"
            ),
        )
    return estimate_noise_sigma(values), None, "MAD of second differences (ingest.noise)"


def build_model(
    name: str,
    time: np.ndarray,
    values: np.ndarray,
    *,
    sigma: float,
    density: float,
    bias_density: float | None,
    drift: bool = True,
) -> FilterModel:
    """The named model with its data-scaled priors (RATE_PRIOR_SAMPLES, BIAS_RATE_PRIOR_SIGMAS)."""
    dt = float(np.median(np.diff(time)))
    span = float(time[-1] - time[0])
    finite = values[np.isfinite(values)]
    rate = max(float(finite.max() - finite.min()), sigma) / (RATE_PRIOR_SAMPLES * dt)
    if name == "force":
        bias = sigma**2 / span**3 if bias_density is None else bias_density
        return force_model(
            sigma, density, bias, bias_rate_sigma=BIAS_RATE_PRIOR_SIGMAS * sigma / span, drift=drift
        )
    if name == "angle":
        return angle_model(
            sigma, density, rate, acceleration_sigma=rate / (RATE_PRIOR_SAMPLES * dt)
        )
    return rate_model(sigma, density, rate)


def clean_series(
    name: str,
    unit: str,
    time: np.ndarray,
    *,
    values: np.ndarray,
    settings: ChannelSettings,
    sigma: np.ndarray | None = None,
    quiet: tuple[float, float] | None = None,
    factor: float = 1.0,
    path: str = "fast",
) -> tuple[FilterRun, ChannelReport]:
    """Filter, gate and smooth one series ``values`` [unit] at ``time`` [s].

    ``sigma`` is an optional per-sample 1-sigma; ``quiet`` a quiet segment [s] for the
    measurement noise; ``factor`` scales the chosen process-noise densities.
    """
    time, values = np.asarray(time, dtype=float), np.asarray(values, dtype=float)
    r_sigma, variance, sigma_method = _measurement_noise(
        name,
        time,
        values,
        sigma=sigma,
        given=settings.measurement_sigma,
        quiet=quiet,
        source=settings.measurement_sigma_source,
    )
    order = {"force": 1, "angle": 3, "rate": 2}[settings.model]
    dt = float(np.median(np.diff(time)))
    if settings.density is not None:
        density, density_method = float(settings.density), "given in the settings"
    else:

        def log_likelihood(q: float) -> float:
            model = build_model(
                settings.model,
                time,
                values,
                sigma=r_sigma,
                density=q,
                bias_density=settings.bias_density,
                drift=settings.drift,
            )
            run = filter_values(
                model, time, values, settings=settings, variance=variance, path="fast", smooth=False
            )
            return run.log_likelihood

        found = maximize_likelihood(log_likelihood, r_sigma**2 / dt ** (2 * order - 1))
        density = found.value
        density_method = f"maximum likelihood ({found.evaluations} filter runs, fast path)"
        if found.at_bound:
            density_method += f"; at the search bound [{found.lower:.3g}, {found.upper:.3g}]"
    if factor != 1.0:
        density_method += f"; then x{factor:g}"
    bias = None if settings.bias_density is None else settings.bias_density * factor
    model = build_model(
        settings.model,
        time,
        values,
        sigma=r_sigma,
        density=density * factor,
        bias_density=bias,
        drift=settings.drift,
    )
    run = filter_values(
        model, time, values, settings=settings, variance=variance, path=path, smooth=True
    )
    clean = run.flags == 0
    residual = values[clean] - run.states[clean] @ model.H
    report = ChannelReport(
        channel=name,
        unit=unit,
        model=model.name,
        states=model.state_names,
        measurement_sigma=r_sigma,
        measurement_sigma_method=sigma_method,
        densities=dict(
            zip(BLOCK_NAMES[model.name][: len(model.blocks)], model.density, strict=True)
        ),
        density_method=density_method,
        gate_chi2=settings.gate_chi2,
        max_spike_run=settings.max_spike_run,
        samples=values.size,
        outliers=int(np.sum(run.flags == 1)),
        missing=missing_samples(time, values),  # NaN samples (flag 2) and time gaps
        level_changes=int(np.sum(run.jumps > 0)),
        log_likelihood=run.log_likelihood,
        raw_minus_clean_rms=float(np.sqrt(np.mean(residual**2))) if residual.size else math.nan,
        path=PATH_NAMES[path],
    )
    return run, report


def clean_trace(
    trace: Trace,
    settings: ChannelSettings,
    quiet: tuple[float, float] | None = None,
    *,
    factor: float = 1.0,
    path: str = "fast",
) -> tuple[FilterRun, ChannelReport]:
    """``clean_series`` of a Trace (its own sigma, if any, is the measurement noise)."""
    return clean_series(
        trace.channel,
        trace.unit,
        trace.time,
        values=trace.values,
        settings=settings,
        sigma=trace.sigma,
        quiet=quiet,
        factor=factor,
        path=path,
    )


def _clean_trace_of(trace: Trace, run: FilterRun, state: int, *, channel: str, unit: str) -> Trace:
    """A Trace of one smoothed state, its sigma from the smoother covariance."""
    sigma = np.sqrt(run.covariances[:, state, state])
    source = trace.provenance
    locator = f"{source.locator}, Kalman-smoothed {run.model.state_names[state]}"
    return Trace(
        channel=channel,
        unit=unit,
        time=trace.time,
        values=run.states[:, state],
        provenance=Provenance(source.path, source.sha256, locator),
        sigma=sigma,
    )


def clean_recording(recording: Recording, settings: CleaningSettings) -> CleanedRecording:
    """Clean every modelled channel of ``recording``; others pass through unchanged.

    The clean Recording holds each channel's smoothed value with its 1-sigma from the
    smoother covariance, plus ``angular_velocity`` from the angle model when the recording
    has none. Flagged samples keep their bridged value and their larger sigma; their flags are
    in ``channels[c].flags``. With ``settings.enabled`` False the raw Recording is returned.
    """
    if not settings.enabled:
        return CleanedRecording(
            recording=recording, raw=recording, channels={}, resample_method=None, enabled=False
        )
    traces: dict[str, Trace] = dict(recording.traces)
    channels: dict[str, ChannelCleaning] = {}
    for name, trace in recording.traces.items():
        chosen = settings.channels.get(name)
        if name in settings.passthrough or (chosen is None and name not in MODEL_OF_CHANNEL):
            continue
        chosen = chosen or ChannelSettings(model=MODEL_OF_CHANNEL[name])
        run, report = clean_trace(
            trace,
            chosen,
            settings.quiet_segment,
            factor=settings.process_noise_factor,
            path=settings.path,
        )
        traces[name] = _clean_trace_of(trace, run, 0, channel=name, unit=trace.unit)
        if chosen.model == "angle" and "angular_velocity" not in recording.traces:
            traces["angular_velocity"] = _clean_trace_of(
                trace, run, 1, channel="angular_velocity", unit="rad/s"
            )
        sigmas = np.sqrt(np.stack([run.covariances[:, i, i] for i in range(run.model.dim)], axis=1))
        channels[name] = ChannelCleaning(
            report=report,
            raw=trace,
            flags=run.flags,
            states=run.states,
            state_sigma=sigmas,
            jumps=run.jumps,
        )
    clean = Recording(recording.session, traces, recording.meta)
    method = None
    if settings.resample_step_s is not None:
        clean, method = resample_recording(clean, settings.resample_step_s)
    return CleanedRecording(
        recording=clean,
        raw=recording,
        channels=MappingProxyType(channels),
        resample_method=method,
        enabled=True,
    )
