"""Kalman filter models per quantity, gating, and the filterpy reference path.

Every model is a stack of kinematic blocks driven by continuous white noise: a block of order
m holds a value and its first m-1 derivatives, and its highest derivative is a random walk of
spectral density q [unit^2 / s^(2m-1)]. The blocks' first states add up to the measurement.

- ``force``: force as a random walk (order 1) plus a slowly drifting bias of order 2 (bias and
  bias rate: piezoelectric load cells leak charge, other cells creep). Steps go to the force,
  slow ramps to the bias; the bias is zero at the first sample (the cell is tared there).
- ``angle``: angle, angular velocity and angular acceleration (order 3, white jerk).
- ``rate``: value and its rate (order 2, white acceleration): curvature, strain, temperature,
  displacement, stress, torque.

Gating (shared with the fast path, ``ingest.kalman_gating``): a sample whose innovation y has y^2 / S above the
chi-square threshold ``gate_chi2`` (1 degree of freedom) is flagged and bridged (prediction
only). A run of more than ``max_spike_run`` gated samples whose last two agree (within the
gate) is a real level change, not a spike (a run that never settles is resolved after
RUN_WAIT_FACTOR (max_spike_run + 1) samples, on its median): the filter goes back to the run's
first sample; samples of the run outside the span between the old and the new level (glitches
inside a transition) stay flagged, and at the first other sample ``jump_scale * y^2`` is added
to the variance of the level state; the filter then runs on from there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ingest.errors import FilterSettingError
from ingest.kalman_fast import run_fast
from ingest.kalman_gating import RUN_WAIT_FACTOR

UNIFORM_STEP_RTOL = 1e-9  # steps this close to their mean are one clock tick (float jitter)
GATE_CHI2 = 23.928  # chi-square(1) quantile at p = 1e-6 (4.9 sigma): ~0.6 false flags in 600 000
MAX_SPIKE_RUN = 3  # samples: HX711 glitches last one, a mis-tracked video frame a few
JUMP_SCALE = 10.0  # a level change adds 10 y^2 to the level variance (next y^2/S < 0.1)
INITIAL_LEVEL_SIGMAS = 10.0  # prior sigma of the first value, in measurement sigmas
BIAS_PRIOR_SIGMAS = 0.1  # tared at the first sample; 1e-6 made P ill-conditioned (5e-7 path gap)


@dataclass(frozen=True, kw_only=True)
class FilterModel:
    """A linear Gaussian model of one measured quantity.

    Parameters
    ----------
    name : ``"force"``, ``"angle"`` or ``"rate"``.
    blocks : order of each kinematic block, e.g. ``(1, 2)`` for force + drifting bias.
    density : spectral density q of each block's driving noise [unit^2 / s^(2m-1)].
    measurement_sigma : 1-sigma white measurement noise [unit].
    initial_sigma : prior 1-sigma of every state at the first sample (units of each state).
    state_names : names of the states, in order.
    """

    name: str
    blocks: tuple[int, ...]
    density: tuple[float, ...]
    measurement_sigma: float
    initial_sigma: tuple[float, ...]
    state_names: tuple[str, ...]

    def __post_init__(self) -> None:
        n = sum(self.blocks)
        if len(self.density) != len(self.blocks) or len(self.state_names) != n:
            raise FilterSettingError(
                f"filter model '{self.name}': expected {len(self.blocks)} densities and {n} "
                f"state names, found {len(self.density)} and {len(self.state_names)}"
            )
        if len(self.initial_sigma) != n:
            raise FilterSettingError(
                f"filter model '{self.name}': expected {n} initial sigmas, found {len(self.initial_sigma)}"
            )
        for what, values in (
            ("density", self.density),
            ("initial_sigma", self.initial_sigma),
            ("measurement_sigma", (self.measurement_sigma,)),
        ):
            if not all(math.isfinite(v) and v > 0 for v in values):
                raise FilterSettingError(
                    f"filter model '{self.name}': {what} must be positive and finite, found {values}"
                )

    @property
    def dim(self) -> int:
        return sum(self.blocks)

    @property
    def H(self) -> np.ndarray:
        """Measurement row: the first state of every block."""
        h = np.zeros(self.dim)
        h[np.cumsum((0,) + self.blocks[:-1])] = 1.0
        return h


def force_model(
    sigma: float,
    force_density: float,
    bias_density: float,
    *,
    bias_rate_sigma: float,
    drift: bool = True,
) -> FilterModel:
    """Force [N] random walk + bias [N] with a random-walk rate; ``bias_rate_sigma`` [N/s] prior.

    The bias is zero at the first sample (prior sigma BIAS_PRIOR_SIGMAS measurement sigmas):
    the cell is tared there, so a constant offset stays in the force and only changes drift. With
    ``drift`` False (a strain-gauge cell, which leaks no charge) the model is the force alone.
    """
    if not drift:
        return FilterModel(
            name="force",
            blocks=(1,),
            density=(force_density,),
            measurement_sigma=sigma,
            initial_sigma=(INITIAL_LEVEL_SIGMAS * sigma,),
            state_names=("force",),
        )
    return FilterModel(
        name="force",
        blocks=(1, 2),
        density=(force_density, bias_density),
        measurement_sigma=sigma,
        initial_sigma=(INITIAL_LEVEL_SIGMAS * sigma, BIAS_PRIOR_SIGMAS * sigma, bias_rate_sigma),
        state_names=("force", "bias", "bias_rate"),
    )


def angle_model(
    sigma: float, jerk_density: float, rate_sigma: float, *, acceleration_sigma: float
) -> FilterModel:
    """Angle [rad], angular velocity [rad/s], acceleration [rad/s^2] driven by white jerk."""
    return FilterModel(
        name="angle",
        blocks=(3,),
        density=(jerk_density,),
        measurement_sigma=sigma,
        initial_sigma=(INITIAL_LEVEL_SIGMAS * sigma, rate_sigma, acceleration_sigma),
        state_names=("angle", "angular_velocity", "angular_acceleration"),
    )


def rate_model(sigma: float, acceleration_density: float, rate_sigma: float) -> FilterModel:
    """Value and rate driven by white acceleration (curvature, strain, temperature, ...)."""
    return FilterModel(
        name="rate",
        blocks=(2,),
        density=(acceleration_density,),
        measurement_sigma=sigma,
        initial_sigma=(INITIAL_LEVEL_SIGMAS * sigma, rate_sigma),
        state_names=("value", "rate"),
    )


def kinematic_block(order: int, dt: float, q: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of an order-``order`` integrator chain over ``dt`` [s].

    F[i, j] = dt^(j-i) / (j-i)!; Q[i, j] = q dt^p / (p (m-1-i)! (m-1-j)!) with p = 2m-1-i-j.
    """
    F = np.zeros((order, order))
    Q = np.zeros((order, order))
    for i in range(order):
        for j in range(order):
            if j >= i:
                F[i, j] = dt ** (j - i) / math.factorial(j - i)
            p = 2 * order - 1 - i - j
            Q[i, j] = (
                q * dt**p / (p * math.factorial(order - 1 - i) * math.factorial(order - 1 - j))
            )
    return F, Q


def transition(model: FilterModel, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Block-diagonal F and Q of ``model`` over a step ``dt`` [s]."""
    F, Q = np.zeros((model.dim, model.dim)), np.zeros((model.dim, model.dim))
    start = 0
    for order, q in zip(model.blocks, model.density, strict=True):
        f, qq = kinematic_block(order, dt, q)
        F[start : start + order, start : start + order] = f
        Q[start : start + order, start : start + order] = qq
        start += order
    return F, Q


def step_tables(model: FilterModel, time: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(index, F_table, Q_table): one table entry per distinct step length of ``time``.

    Steps within UNIFORM_STEP_RTOL of their mean are set to the mean, so a uniform logger
    whose float time stamps jitter in the last bits gets one entry.
    """
    time = np.asarray(time, dtype=np.float64)
    dt = np.diff(time)
    mean = float(time[-1] - time[0]) / dt.size
    if np.all(np.abs(dt - mean) <= UNIFORM_STEP_RTOL * mean):
        steps, index = np.array([mean]), np.zeros(time.size, dtype=np.int64)
    else:
        steps, inverse = np.unique(dt, return_inverse=True)
        index = np.empty(time.size, dtype=np.int64)
        index[1:] = inverse
        index[0] = inverse[0]  # sample 0 has no prediction; any entry will do
    F_table = np.empty((steps.size, model.dim, model.dim))
    Q_table = np.empty_like(F_table)
    for i, step in enumerate(steps):
        F_table[i], Q_table[i] = transition(model, float(step))
    return index, F_table, Q_table


def _resolve_run(
    z: np.ndarray, start: int, end: int, *, old: float, new: float, margin: float, spike: np.ndarray
) -> int:
    """Spikes of a gated run start..end and the sample of its level change (as the fast path).

    A sample outside [min(old, new) - margin, max(old, new) + margin], with ``old`` the level
    predicted at ``start`` and ``new`` the level the run leads to, is a spike; the change goes
    on the first other sample (the last one if every sample is outside).
    """
    segment = np.asarray(z[start : end + 1], dtype=float)
    lo, hi = min(old, new) - margin, max(old, new) + margin
    outside = ~np.isnan(segment) & ((segment < lo) | (segment > hi))
    candidates = np.flatnonzero(~np.isnan(segment) & ~outside)
    if candidates.size == 0:
        outside[-1] = False
        candidates = np.array([segment.size - 1])
    spike[start : end + 1] |= outside
    return start + int(candidates[0])


def run_reference(
    z: np.ndarray,
    index: np.ndarray,
    F_table: np.ndarray,
    Q_table: np.ndarray,
    H: np.ndarray,
    r: np.ndarray,
    x0: np.ndarray,
    P0: np.ndarray,
    jump_state: int,
    gate: float,
    max_run: int,
    jump_scale: float,
    smooth: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """Reference path: filterpy ``KalmanFilter`` predict/update and ``rts_smoother``.

    Same arguments, conventions and returns as ``ingest.kalman_fast.run_fast``; only the
    gating and rewind bookkeeping is ours, the filter and smoother algebra is filterpy's.
    """
    from filterpy.kalman import KalmanFilter  # here: importing filterpy (scipy.stats) costs ~1 s

    N, n = len(z), len(H)
    kf = KalmanFilter(dim_x=n, dim_z=1)
    kf.H = np.asarray(H, dtype=float).reshape(1, n)
    xs, Ps = np.empty((N, n)), np.empty((N, n, n))
    flags, jumps, loglik = np.zeros(N, dtype=np.uint8), np.zeros(N), np.zeros(N)
    e = np.zeros((n, n))
    e[jump_state, jump_state] = 1.0
    spike = np.zeros(N, dtype=bool)
    run_len, run_start, run_old, run_S, run_last, k = 0, -1, 0.0, 0.0, 0.0, 0
    while k < N:
        rk = float(r[k] if len(r) > 1 else r[0])
        if k == 0:
            kf.x, kf.P = np.array(x0, dtype=float), np.array(P0, dtype=float) + jumps[0] * e
        else:
            kf.x, kf.P = xs[k - 1].copy(), Ps[k - 1].copy()
            kf.predict(F=F_table[index[k]], Q=Q_table[index[k]] + jumps[k] * e)
        y = float(z[k] - kf.H[0] @ kf.x)
        S = float(kf.H[0] @ kf.P @ kf.H[0] + rk)
        loglik[k] = 0.0
        gated = bool(spike[k]) or (y * y > gate * S and jumps[k] == 0.0)
        if math.isnan(z[k]):
            flags[k] = 2
            kf.update(None)
        elif gated:
            if not spike[k]:
                margin = math.sqrt(gate * run_S) if run_len > 0 else 0.0
                settled = run_len > 0 and abs(z[k] - run_last) <= margin
                if run_len == 0:
                    run_start, run_old, run_S = k, float(z[k]) - y, S
                run_len += 1
                run_last = float(z[k])
                if run_len > max_run and (settled or run_len > RUN_WAIT_FACTOR * (max_run + 1)):
                    new = float(z[k]) if settled else float(np.nanmedian(z[run_start : k + 1]))
                    j = _resolve_run(
                        z,
                        run_start,
                        k,
                        old=run_old,
                        new=new,
                        margin=math.sqrt(gate * run_S),
                        spike=spike,
                    )
                    jumps[j] = jump_scale * (z[j] - run_old) ** 2 / float(H[jump_state]) ** 2
                    k, run_len = run_start, 0
                    continue
            flags[k] = 1
            loglik[k] = -0.5 * (math.log(2.0 * math.pi * S) + gate)  # as if on the gate
            kf.update(None)
        else:
            run_len, flags[k] = 0, 0
            kf.update(np.array([[z[k]]]), R=np.array([[rk]]))
            loglik[k] = float(kf.log_likelihood)
        xs[k], Ps[k] = kf.x, kf.P
        k += 1
    if smooth:
        Fs = [F_table[index[k]] for k in range(N)]
        Qs = [Q_table[index[k]] + jumps[k] * e for k in range(N)]
        xs, Ps, _, _ = kf.rts_smoother(xs, Ps, Fs, Qs)
    return xs, Ps, flags, jumps, float(loglik.sum())


# ---------------------------------------------------------------- the cleaning stage

MODEL_OF_CHANNEL = {
    "force": "force", "angle": "angle", "torque": "rate", "curvature": "rate", "strain": "rate",
    "stress": "rate", "displacement": "rate", "temperature": "rate", "ambient_temperature": "rate",
}  # fmt: skip  # other channels (drives, derived ones) pass through unchanged
RATE_PRIOR_SAMPLES = 10.0  # prior rate sigma: the channel may cross its range in 10 samples
BIAS_RATE_PRIOR_SIGMAS = 10.0  # prior bias rate: up to ~10 measurement sigmas over the record


@dataclass(frozen=True, kw_only=True)
class ChannelSettings:
    """Named filter settings of one channel; None means "estimate from the data".

    Parameters
    ----------
    model : ``"force"``, ``"angle"`` or ``"rate"`` (see the module docstring).
    measurement_sigma : 1-sigma measurement noise [unit]; None: the trace's own sigma, else
        the quiet segment, else the MAD of second differences (``ingest.noise``).
    density : driving-noise density of the value block [unit^2 / s^(2m-1)]; None: maximum
        likelihood (``ingest.noise_tuning.maximize_likelihood``).
    bias_density : force only, drift of the bias rate [N^2/s^3]; None: sigma^2 / T^3 (the bias
        may bend by about one measurement sigma over a record of duration T).
    drift : force only; False drops the bias states (strain-gauge cells do not leak charge).
    gate_chi2, max_spike_run, jump_scale : the gating settings (module docstring).
    measurement_sigma_source : where a given ``measurement_sigma`` came from, for the report
        (``"session.yaml"`` reads "given in session.yaml").
    """

    model: str
    measurement_sigma: float | None = None
    density: float | None = None
    bias_density: float | None = None
    drift: bool = True
    gate_chi2: float = GATE_CHI2
    max_spike_run: int = MAX_SPIKE_RUN
    jump_scale: float = JUMP_SCALE
    measurement_sigma_source: str = "the settings"

    def __post_init__(self) -> None:
        if self.model not in ("force", "angle", "rate"):
            raise FilterSettingError(
                f"cleaning model: expected force, angle or rate, found '{self.model}'"
            )
        if not (self.gate_chi2 > 0 and self.max_spike_run >= 0 and self.jump_scale > 0):
            raise FilterSettingError(
                f"cleaning '{self.model}': expected gate_chi2 > 0, max_spike_run >= 0, "
                f"jump_scale > 0, found {self.gate_chi2!r}, {self.max_spike_run!r}, {self.jump_scale!r}"
            )


@dataclass(frozen=True, kw_only=True)
class FilterRun:
    """The smoothed result of one channel (arrays) and the settings that produced it."""

    model: FilterModel
    states: np.ndarray  # (N, n) smoothed states
    covariances: np.ndarray  # (N, n, n) smoothed covariances
    flags: np.ndarray  # (N,) uint8: 0 clean, 1 outlier bridged, 2 missing bridged
    jumps: np.ndarray  # (N,) level-change variance added per sample
    log_likelihood: float


def filter_values(
    model: FilterModel,
    time: np.ndarray,
    values: np.ndarray,
    *,
    settings: ChannelSettings,
    variance: np.ndarray | None = None,
    path: str = "fast",
    smooth: bool = True,
) -> FilterRun:
    """Filter and smooth ``values`` sampled at ``time`` [s] with ``model``.

    ``variance`` (N,) overrides the model's constant measurement variance per sample;
    ``path`` is ``"fast"`` (numba) or ``"reference"`` (filterpy).
    """
    runners = {"fast": run_fast, "reference": run_reference}
    if path not in runners:
        raise FilterSettingError(f"cleaning path: expected fast or reference, found '{path}'")
    z = np.asarray(values, dtype=np.float64)
    finite = np.flatnonzero(np.isfinite(z))
    if finite.size < 2:
        raise FilterSettingError(
            f"cleaning '{model.name}': expected 2 finite samples, found {finite.size}"
        )
    index, F_table, Q_table = step_tables(model, time)
    r = np.array([model.measurement_sigma**2]) if variance is None else np.asarray(variance, float)
    x0 = np.zeros(model.dim)
    x0[0] = z[finite[0]]
    P0 = np.diag(np.square(model.initial_sigma))
    x, P, flags, jumps, loglik = runners[path](
        z,
        index,
        F_table,
        Q_table,
        model.H,
        r,
        x0,
        P0,
        0,
        settings.gate_chi2,
        settings.max_spike_run,
        settings.jump_scale,
        smooth,
    )
    return FilterRun(
        model=model, states=x, covariances=P, flags=flags, jumps=jumps, log_likelihood=loglik
    )
