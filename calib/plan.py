"""The next experiment: rank candidates by how much each would shrink the targets' uncertainty.

The information of the fitted sessions and of each candidate is the Fisher information J^T J
of the weighted residuals (calib.fisher), J by central differences of the project's residuals
(calib.problem) at the fitted values, in physical units (the reported parameters: As in degC,
CA in Pa/degC, each session's nuisances in theirs). A candidate brings its own per-session
nuisances (a new session has its own time offset, offsets, preload...). The predicted
covariance of the targets is the inverse of the Schur complement over everything else,
scaled like fit.json's by the fit's reduced chi-square (lmfit's convention: the noise is
taken to be misjudged by the same factor in every session, planned ones included).

Standard errors before come from the same computation, so before and after are consistent;
``check`` compares them with fit.json's (lmfit's 2-point Jacobian at the optimum). A fit whose
sessions do not determine the targets (status ``not_identified``) has no "before": the plan
then says which candidates would determine them, and ranks those by what they leave.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from calib import fisher
from calib.errors import CalibError
from calib.plan_candidates import Candidate
from calib.plan_model import Calibrated, applicable, candidate_experiment
from calib.problem import ExperimentData, Nuisance, Problem
from models.errors import ParameterError, ProtocolError, SetupError, SimulationError

CRITERIA = {
    "D": "D-optimal: d_gain = log det C_before - log det C_after of the targets' covariance [nats]",
    "A": "A-optimal: a_gain = 1 - mean(C_after_ii / C_before_ii), the mean fractional decrease "
    "of the targets' variances",
}
# when the fitted sessions do not determine the targets (no "before"), candidates that do are
# ranked by what they leave: log det C_after (D), or the mean relative variance
# C_after_ii / x_i^2 (A; x_i the fitted value, 1 where it is 0)
UNDETERMINED = {
    "D": "the targets are not determined by the fitted sessions: ranked by log det C_after",
    "A": "the targets are not determined by the fitted sessions: ranked by "
    "mean(C_after_ii / value_i^2)",
}
# step of the central difference, in standard errors of the fit: the information is the
# curvature of chi-square on the scale of a standard error, and within 0.1 se the model is
# linear; with it "before" agreed with fit.json's standard errors to 2e-6 (tests/integration/
# test_plan.py on the blocked example and on synthetic sessions)
STEP_IN_STDERR = 0.1
RELATIVE_STEP = 1e-4  # where fit.json has no standard error: this fraction of max(|x|, 1)
MODEL_ERRORS = (SimulationError, ParameterError, ProtocolError, SetupError)


@dataclass(frozen=True, kw_only=True)
class Column:
    """A parameter of the information matrix: its reported name, unit, value and FD step."""

    name: str
    unit: str
    value: float
    step: float
    lower: float
    upper: float


@dataclass(frozen=True, kw_only=True)
class CandidatePlan:
    name: str
    like: str
    after: dict[str, float] | None  # None: the targets stay undetermined
    d_gain: float | None  # None without a before or an after
    a_gain: float | None
    d_after: float | None  # log det C_after, in the targets' units
    a_after: float | None  # mean relative variance after


@dataclass(frozen=True, kw_only=True)
class Plan:
    """The ranked candidates and the standard errors before and after each."""

    criterion: str
    targets: tuple[str, ...]
    units: dict[str, str]
    before: dict[str, float] | None  # None: the fitted sessions do not determine the targets
    fit_stderr: dict[str, float]
    noise_scale: float
    candidates: tuple[CandidatePlan, ...]  # best first by ``criterion``

    def to_dict(self) -> dict[str, Any]:
        return {
            "criterion": self.criterion,
            "criterion_definition": CRITERIA[self.criterion]
            if self.before is not None
            else UNDETERMINED[self.criterion],
            "parameterisation": "physical units (fit.json's reported parameters)",
            "noise_scale": self.noise_scale,
            "targets": list(self.targets),
            "units": dict(self.units),
            "before": None if self.before is None else dict(self.before),
            "check": {
                n: {
                    "fit_json": self.fit_stderr.get(n),
                    "fisher": None if self.before is None else self.before[n],
                    "ratio": self.before[n] / self.fit_stderr[n]
                    if self.before is not None and self.fit_stderr.get(n)
                    else None,
                }
                for n in self.targets
            },
            "candidates": [
                {
                    "rank": i + 1,
                    "chosen": i == 0 and c.after is not None,
                    "name": c.name,
                    "like": c.like,
                    "determines_targets": c.after is not None,
                    "after": None if c.after is None else dict(c.after),
                    "d_gain": c.d_gain,
                    "a_gain": c.a_gain,
                    "log_det_after": c.d_after,
                    "mean_relative_variance_after": c.a_after,
                }
                for i, c in enumerate(self.candidates)
            ],
        }


def _step(name: str, value: float, stderr: float | None) -> float:
    if stderr is not None and math.isfinite(stderr) and stderr > 0:
        return STEP_IN_STDERR * stderr
    return RELATIVE_STEP * max(abs(value), 1.0)


def _shared_columns(calibrated: Calibrated) -> list[Column]:
    columns = []
    for name in calibrated.params.free:
        p = calibrated.params.parameter(name)
        columns.append(
            Column(
                name=name,
                unit=p.unit,
                value=p.value,
                step=_step(name, p.value, calibrated.stderr.get(name)),
                lower=p.lower,
                upper=p.upper,
            )
        )
    return columns


def _nuisance_columns(
    nuisances: Sequence[Nuisance],
    session: str,
    values: Mapping[str, float],
    stderr_like: Mapping[str, float | None],
) -> list[Column]:
    return [
        Column(
            name=f"{n.name}[{session}]",
            unit=n.unit,
            value=values[n.name],
            step=_step(n.name, values[n.name], stderr_like.get(n.name)),
            lower=-math.inf,  # a per-session value is not checked against its bounds by the model
            upper=math.inf,
        )
        for n in nuisances
    ]


def _session_information(
    calibrated: Calibrated,
    experiment: ExperimentData,
    shared: Sequence[Column],
    own: Sequence[Nuisance],
    own_columns: Sequence[Column],
    what: str,
) -> np.ndarray:
    """J^T J of one experiment over (shared free parameters, its own nuisances)."""
    problem = Problem(
        calibrated.device,
        experiments=(experiment,),
        params=calibrated.params,
        nuisances=tuple(own),
    )
    columns = [*shared, *own_columns]
    x = np.array([c.value for c in columns])
    k = len(shared)

    def residuals(v: np.ndarray) -> np.ndarray:
        values = {c.name: float(v[i]) for i, c in enumerate(shared)}
        per_session = {n.name: float(v[k + i]) for i, n in enumerate(own)}
        return problem.residual(values, [per_session])

    steps = np.array([c.step for c in columns])
    lower = np.array([c.lower for c in columns])
    upper = np.array([c.upper for c in columns])
    try:
        j = fisher.jacobian(residuals, x, steps, lower=lower, upper=upper)
    except MODEL_ERRORS as error:
        raise CalibError(f"{what}: the model fails near the fitted values: {error}") from None
    return fisher.information(j)


@dataclass(frozen=True)
class _Information:
    matrix: np.ndarray
    columns: list[Column]


def current_information(calibrated: Calibrated) -> _Information:
    """The information of the fit's own sessions over (shared, every session's nuisances)."""
    shared = _shared_columns(calibrated)
    columns = list(shared)
    blocks = []
    for e, values in zip(calibrated.experiments, calibrated.per_session, strict=True):
        own = applicable(calibrated.nuisances, e)
        stderr = {n.name: calibrated.stderr.get(f"{n.name}[{e.session}]") for n in own}
        own_columns = _nuisance_columns(own, e.session, values, stderr)
        index = [*range(len(shared)), *range(len(columns), len(columns) + len(own_columns))]
        columns += own_columns
        what = f"session '{e.session}'"
        blocks.append((_session_information(calibrated, e, shared, own, own_columns, what), index))
    matrix = np.zeros((len(columns), len(columns)))
    for block, index in blocks:
        matrix += fisher.embed(block, index, len(columns))
    return _Information(matrix, columns)


def _covariance(info: np.ndarray, targets: Sequence[int], scale: float) -> np.ndarray | None:
    """The targets' covariance, or None where the information does not determine them."""
    try:
        return scale * fisher.target_covariance(info, targets)
    except np.linalg.LinAlgError:
        return None


def _row(
    candidate: Candidate,
    like: str,
    *,
    names: Sequence[str],
    magnitudes: np.ndarray,
    before: np.ndarray | None,
    after: np.ndarray | None,
) -> CandidatePlan:
    both = before is not None and after is not None
    return CandidatePlan(
        name=candidate.spec.name,
        like=like,
        after=None if after is None else _stderr(names, after),
        d_gain=fisher.d_gain(before, after) if both else None,
        a_gain=fisher.a_gain(before, after) if both else None,
        d_after=None if after is None else float(np.linalg.slogdet(after)[1]),
        a_after=None if after is None else float(np.mean(np.diag(after) / magnitudes**2)),
    )


def _rank_key(criterion: str, determined: bool) -> Callable[[CandidatePlan], tuple[bool, float]]:
    """Best first: by gain when there is a before, else by what is left; undetermined last."""

    def key(c: CandidatePlan) -> tuple[bool, float]:
        if c.after is None:
            return True, 0.0
        if determined:
            return False, -(c.d_gain if criterion == "D" else c.a_gain)
        return False, (c.d_after if criterion == "D" else c.a_after)

    return key


def plan(
    calibrated: Calibrated,
    candidates: Sequence[Candidate],
    *,
    targets: Sequence[str] | None = None,
    criterion: str = "D",
) -> Plan:
    """Standard errors of ``targets`` (default: the shared free parameters) before and after
    each candidate, ranked by ``criterion`` ("D" or "A")."""
    if criterion not in CRITERIA:
        raise CalibError(f"--criterion {criterion}: expected one of {', '.join(CRITERIA)}")
    current = current_information(calibrated)
    names = [c.name for c in current.columns]
    chosen = list(targets) if targets else list(calibrated.params.free)
    for name in chosen:
        if name not in names:
            raise CalibError(
                f"--target {name}: not a free parameter of the fit; expected one of "
                f"{', '.join(names)}"
            )
    index = [names.index(n) for n in chosen]
    scale = calibrated.redchi if math.isfinite(calibrated.redchi) else 1.0
    before = _covariance(current.matrix, index, scale)
    magnitudes = np.array([current.columns[i].value for i in index])
    magnitudes = np.where(magnitudes == 0.0, 1.0, magnitudes)
    shared = _shared_columns(calibrated)
    rows = []
    for candidate in candidates:
        experiment, values, like = candidate_experiment(calibrated, candidate)
        own = applicable(calibrated.nuisances, experiment)
        stderr = {n.name: calibrated.stderr.get(f"{n.name}[{like}]") for n in own}
        own_columns = _nuisance_columns(own, experiment.session, values, stderr)
        size = len(names) + len(own_columns)
        block = _session_information(
            calibrated, experiment, shared, own, own_columns, candidate.where
        )
        cand_index = [*range(len(shared)), *range(len(names), size)]
        total = fisher.embed(current.matrix, range(len(names)), size)
        total += fisher.embed(block, cand_index, size)
        after = _covariance(total, index, scale)
        rows.append(
            _row(candidate, like, names=chosen, magnitudes=magnitudes, before=before, after=after)
        )
    return Plan(
        criterion=criterion,
        targets=tuple(chosen),
        units={c.name: c.unit for c in current.columns if c.name in chosen},
        before=None if before is None else _stderr(chosen, before),
        fit_stderr={n: calibrated.stderr[n] for n in chosen if n in calibrated.stderr},
        noise_scale=scale,
        candidates=tuple(sorted(rows, key=_rank_key(criterion, before is not None))),
    )


def _stderr(names: Sequence[str], covariance: np.ndarray) -> dict[str, float]:
    return {n: float(math.sqrt(c)) for n, c in zip(names, np.diag(covariance), strict=True)}
