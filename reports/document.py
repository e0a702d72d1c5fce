"""What the pages show: the typed input of a fit's report and of a batch index.

Frozen records of plain values (numbers in their stored SI units, strings, numpy arrays for the
figures), made by the caller (calib converts a FitResult); ``reports.html`` formats and lays
them out. Nothing here depends on another package of the project.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np

#: One listed value: a number (formatted by the page), a text, None (shown as "—"), or a list.
DetailValue = str | int | float | None | tuple[str | int | float, ...]

#: What the value and interval columns of the parameter table are.
Intervals = Literal["standard_error", "profile", "posterior"]


@dataclass(frozen=True)
class Detail:
    """A (name, value) row: a session's metadata, or an item of the method details."""

    key: str
    value: DetailValue


@dataclass(frozen=True, kw_only=True)
class SamplerDiagnostics:
    """What the banner says of an emcee run."""

    walkers: int
    acceptance_fraction: float
    kept_steps: int  # steps per walker after the burn-in
    steps_per_autocorrelation: float | None  # None: no autocorrelation estimate
    long_enough: bool  # kept_steps >= 50 autocorrelation times (emcee's guideline)
    # the integrated autocorrelation time [steps] per parameter (None: no reliable estimate)
    autocorrelation: tuple[tuple[str, float | None], ...] = ()
    # the kept chain per reported parameter: (name, unit, walkers x steps array), thinned by
    # ``trace_thin`` steps; empty when the result did not keep it
    trace: tuple[tuple[str, str, np.ndarray], ...] = ()
    trace_thin: int = 1


@dataclass(frozen=True, kw_only=True)
class ProfileCurve:
    """One parameter's profile: Delta chi-square [1] of the refit with the parameter held at
    each of ``values`` [unit] (the others refitted), its estimate, standard error and the
    interval found where the curve reaches the threshold."""

    name: str
    unit: str
    values: np.ndarray
    delta_chisqr: np.ndarray
    estimate: float
    stderr: float | None
    interval: tuple[float, float] | None


@dataclass(frozen=True, kw_only=True)
class Profiles:
    """The profile-likelihood curves of a ``--profile-ci`` fit, and how their intervals were
    found: the method, the level and the Delta chi-square threshold [1] an interval end reaches."""

    method: str
    level: float
    threshold: float
    curves: tuple[ProfileCurve, ...]


@dataclass(frozen=True)
class Verdict:
    """The banner's inputs: the fit's status and message, and the sampler's diagnostics."""

    status: str  # converged, failed or not_identified
    message: str
    sampler: SamplerDiagnostics | None = None  # an emcee fit


#: A channel's agreement mark: within the stated limits, worth a look (a fitted session beyond a
#: limit), a warning (a held-out session beyond a limit: the calibration does not predict it), or
#: nothing to judge (no metrics stored).
Mark = Literal["pass", "look", "warn", "none"]


@dataclass(frozen=True, kw_only=True)
class Threshold:
    """A limit the verdict judges a metric against, and why it sits there (stated on the page)."""

    metric: str  # e.g. "NRMSE"
    limit: float
    unit: str
    reason: str


@dataclass(frozen=True, kw_only=True)
class ChannelCheck:
    """One session's channel judged against the thresholds: its metrics, mark and reasons."""

    session: str
    role: Literal["fit", "validation"]
    channel: str
    unit: str | None
    rmse: float | None  # [unit]
    sigma: float | None  # the median noise that weighted the channel [unit]
    nrmse: float | None  # [1]
    redchi: float | None  # mean squared residual in noise units [1]; None without a stored series
    n: int
    mark: Mark
    reasons: tuple[str, ...] = ()  # which limits were exceeded, in words


@dataclass(frozen=True)
class Agreement:
    """The verdict block: every session's channels against ``thresholds``, fit and held out."""

    checks: tuple[ChannelCheck, ...] = ()
    thresholds: tuple[Threshold, ...] = ()


@dataclass(frozen=True, kw_only=True)
class ParameterRow:
    """A parameter after the fit, in its unit; ``free`` ones were fitted, the others held."""

    name: str
    description: str
    value: float
    stderr: float | None
    ci95: tuple[float, float] | None
    unit: str
    initial: float
    initial_origin: str  # where the starting value came from (models.parameters.ORIGINS)
    initial_source: str  # its detail, e.g. "tangent method (s1, s2)"
    min: float
    max: float
    free: bool
    reference: float  # the model's default
    source: str  # of the reference value
    origin: str  # where the value came from ("fitted" for a free parameter)
    interval_method: str = ""  # what made ``ci95``: posterior, profile likelihood, ±1.96 stderr


@dataclass(frozen=True, kw_only=True)
class FitStatistics:
    """The fit's statistics [1], and its wall time [s]."""

    chisqr: float
    redchi: float
    aic: float
    bic: float
    ndata: int
    nvarys: int
    nfev: int
    wall_s: float


@dataclass(frozen=True, kw_only=True)
class ChannelMetrics:
    """Agreement of one channel: RMSE [channel unit], NRMSE [1], R^2 [1], samples."""

    rmse: float
    nrmse: float
    r2: float
    n: int


@dataclass(frozen=True)
class NoiseSetting:
    """The measurement noise [unit] that weighted a channel, and how it was obtained."""

    sigma: float
    unit: str
    method: str


@dataclass(frozen=True, kw_only=True)
class ChannelRow:
    """One row of a session's metrics table; ``unit`` is the channel's stored unit, if known."""

    channel: str
    unit: str | None
    metrics: ChannelMetrics | None
    noise: NoiseSetting | None


@dataclass(frozen=True, kw_only=True)
class ChannelSeries:
    """Measured and simulated samples of one channel [unit], with the noise used as weight."""

    channel: str
    unit: str
    time: np.ndarray
    measured: np.ndarray
    simulated: np.ndarray
    sigma: np.ndarray
    clean: np.ndarray | None = None  # the Kalman-smoothed samples, where the cleaning stage ran
    # the recorded samples the fit left out (flagged by the cleaning: outliers, level changes),
    # time [s] and value [unit]; None: not known (the session folder was not read)
    flagged_time: np.ndarray | None = None
    flagged_values: np.ndarray | None = None


@dataclass(frozen=True, kw_only=True)
class InputSeries:
    """An applied input of a session (its protocol): current, voltage, duty... [unit] over time
    [s]; ``hold`` steps keep each value until the next time, ``linear`` ones are sampled."""

    name: str
    unit: str
    time: np.ndarray
    values: np.ndarray
    interpolation: Literal["hold", "linear"]


@dataclass(frozen=True, kw_only=True)
class CleanedChannel:
    """What the Kalman cleaning stage did to one channel (sigma in the channel's unit)."""

    channel: str
    unit: str
    model: str
    states: tuple[str, ...]
    measurement_sigma: float
    measurement_sigma_method: str
    densities: tuple[tuple[str, float], ...]  # process noise densities by state
    density_method: str
    samples: int
    outliers: int
    missing: int
    level_changes: int
    path: str


@dataclass(frozen=True, kw_only=True)
class VideoFrame:
    """One video frame with the tracking drawn on it: encoded image bytes (``mime``), its size
    [px], the frame's index, time [s] and tracked cam angle [rad]."""

    index: int
    time: float
    angle: float
    image: bytes
    mime: str  # "image/jpeg" or "image/png"
    width: int
    height: int


@dataclass(frozen=True, kw_only=True)
class VideoView:
    """A video sensor of a session: the tracker's counts line, the fraction of frames tracked
    [1] and a few overlay frames, or a ``note`` saying why they are not shown."""

    sensor: str
    file: str
    counts: str = ""  # e.g. "tracked 43 of 45 frames (95.6 %), 1 gaps (2 frames untracked), ..."
    fraction_tracked: float | None = None
    frames: tuple[VideoFrame, ...] = ()
    note: str = ""


@dataclass(frozen=True, kw_only=True)
class SessionBlock:
    """One fitted or held-out session: metadata, metrics per channel, cleaning and figures."""

    name: str
    metadata: tuple[Detail, ...]
    channels: tuple[ChannelRow, ...]
    series: tuple[ChannelSeries, ...]  # drawn in the session's figure, in this order
    cleaning: tuple[CleanedChannel, ...] = ()
    inputs: tuple[InputSeries, ...] = ()  # the applied protocol, when the session was readable
    inputs_note: str = ""  # why no inputs are shown, when there are none
    videos: tuple[VideoView, ...] = ()  # the session's video sensors: counts and overlay frames


@dataclass(frozen=True, kw_only=True)
class SensitivityRow:
    """A free parameter's fitted value and its value in each refit of the cleaning runs."""

    name: str
    unit: str
    value: float
    stderr: float | None
    refits: tuple[float | None, ...]  # in the order of Sensitivity.runs; None: not in that run


@dataclass(frozen=True)
class Sensitivity:
    """How the fitted values move with the cleaning settings (no runs: none were made)."""

    runs: tuple[str, ...] = ()  # the labels of the refits
    rows: tuple[SensitivityRow, ...] = ()


@dataclass(frozen=True)
class InputFile:
    """A raw input file and its sha256 at the time of the fit."""

    path: str
    sha256: str


@dataclass(frozen=True)
class Provenance:
    """Where the fit came from: its input files, the software versions and the command."""

    inputs: tuple[InputFile, ...]
    versions: tuple[tuple[str, str], ...]  # (package, version)
    command: str
    run: tuple[tuple[str, str], ...] = ()  # (date, host, cwd, platform: their values) of the fit


@dataclass(frozen=True, kw_only=True)
class ReportDocument:
    """Everything the report of one fit shows."""

    model: str
    model_version: str
    method: str
    verdict: Verdict
    intervals: Intervals
    warnings: tuple[str, ...]
    parameters: tuple[ParameterRow, ...]
    statistics: FitStatistics
    method_details: tuple[Detail, ...]  # dotted keys, in the order the fit recorded them
    cleaning_enabled: bool | None  # None: the fit does not say
    sensitivity: Sensitivity
    sessions: tuple[SessionBlock, ...]
    validation: tuple[SessionBlock, ...]  # held-out sessions, predicted without refitting
    correlation: Mapping[str, Mapping[str, float]]  # of the free parameters; pairs may be missing
    provenance: Provenance
    agreement: Agreement = Agreement()  # the verdict block; empty: nothing judged
    index_href: str | None = None  # relative link back to a batch index, when there is one
    profiles: Profiles | None = None  # the profile curves of a --profile-ci fit, when kept


@dataclass(frozen=True, kw_only=True)
class FittedValue:
    """A fitted parameter as the index lists it: name, unit, value and standard error."""

    name: str
    unit: str
    value: float
    stderr: float | None


@dataclass(frozen=True, kw_only=True)
class IndexChannel:
    """A channel's agreement as the index lists it: NRMSE [1], reduced chi-square [1], mark."""

    channel: str
    nrmse: float | None
    redchi: float | None
    mark: Mark


@dataclass(frozen=True, kw_only=True)
class IndexEntry:
    """One row of a batch index: a session's fit and the relative link to its report."""

    session: str
    model: str
    status: str
    report_href: str  # empty when there is no report (a session that could not be fitted)
    redchi: float | None
    summary: str
    skipped: bool = False  # unchanged since an earlier batch run, whose fit is shown
    fitted: tuple[FittedValue, ...] = ()  # the free parameters, for the table across sessions
    message: str = (
        ""  # the fit's or the error's message (shown for a session that did not converge)
    )
    channels: tuple[IndexChannel, ...] = ()  # the verdict per channel, when fit.json was read
    label: str = ""  # the sessions' ``session:`` fields, shown beside the name (a path below ROOT)
