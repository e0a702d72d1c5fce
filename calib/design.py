"""Constrained design optimisation over a device's headline outputs (no I/O).

``--objective 'maximize stroke'`` and ``--constraint 'peak_temperature <= 90 degC'`` are parsed
by a small grammar (``maximize|minimize OUTPUT``; ``OUTPUT <=|>= NUMBER [UNIT]``, the unit
converted to the output's SI unit with ingest's unit table; spaces in an output name may stand for
underscores). The design variables are scaled to [0, 1]; SLSQP (finite-difference gradients)
starts from each point of a small Latin hypercube (scipy.stats.qmc), and the best feasible end
point (of the converged runs, if any) is the optimum. At the optimum: the active constraints and bounds, the sensitivities of
every output to every variable (central differences), and for each active constraint the shadow
price d(objective)/d(limit) (least squares on the gradients of the free variables, the Lagrange
multiplier in the units of the problem).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from scipy.optimize import minimize
from scipy.stats import qmc

from calib.errors import CalibError
from calib.sweep import StudyCase, evaluate
from models.errors import ModelError
from models.headlines import HeadlineOutput

FEASIBLE_TOL = 1e-4  # a constraint is met within 1e-4 of its scale (limit or 1 unit)
ACTIVE_TOL = 2e-3  # a constraint within 0.2 % of its scale of the limit counts as active
BOUND_TOL = 1e-6  # a variable within 1e-6 of its range of a bound is at that bound
FD_STEP = 1e-4  # SLSQP's finite-difference step, as a fraction of each variable's range
SENSITIVITY_STEP = 1e-3  # central-difference step for the reported sensitivities, same scale
MAX_ITER = 100  # SLSQP iterations per start
FTOL = 1e-7  # SLSQP's tolerance on the scaled objective
PENALTY = 1e3  # scaled objective and constraint value of a point whose simulation fails

_OBJECTIVE = re.compile(r"^\s*(maximi[sz]e|minimi[sz]e|max|min)\s+(.+?)\s*$", re.IGNORECASE)
_CONSTRAINT = re.compile(
    r"^\s*(?P<name>.+?)\s*(?P<op><=|>=|≤|≥)\s*(?P<value>[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)"
    r"\s*(?P<unit>\S.*?)?\s*$"
)


@dataclass(frozen=True)
class Objective:
    """``maximize`` or ``minimize`` one headline output."""

    sense: Literal["maximize", "minimize"]
    output: str
    unit: str

    @property
    def text(self) -> str:
        return f"{self.sense} {self.output}"


@dataclass(frozen=True, kw_only=True)
class Constraint:
    """``output <= limit`` or ``output >= limit``, the limit in the output's SI unit."""

    text: str
    output: str
    op: Literal["<=", ">="]
    limit: float
    unit: str

    @property
    def scale(self) -> float:
        """What a margin is measured against: |limit|, or 1 unit for a limit near zero."""
        return max(abs(self.limit), 1.0)

    def margin(self, value: float) -> float:
        """Scaled slack: >= 0 when met (NaN value: -PENALTY)."""
        if not math.isfinite(value):
            return -PENALTY
        slack = self.limit - value if self.op == "<=" else value - self.limit
        return slack / self.scale


def output_name(text: str, outputs: Mapping[str, HeadlineOutput], where: str) -> str:
    """The headline output ``text`` names (spaces may stand for underscores)."""
    name = re.sub(r"\s+", "_", text.strip())
    if name not in outputs:
        raise CalibError(
            f"{where}: '{text}' is not a headline output; outputs: {', '.join(outputs)}"
        )
    return name


def parse_objective(text: str, outputs: Mapping[str, HeadlineOutput]) -> Objective:
    """Objective from ``maximize OUTPUT`` / ``minimize OUTPUT`` (or ``max``/``min``)."""
    match = _OBJECTIVE.match(text)
    if not match:
        raise CalibError(f"--objective '{text}': expected 'maximize OUTPUT' or 'minimize OUTPUT'")
    sense = "maximize" if match.group(1).lower().startswith("max") else "minimize"
    name = output_name(match.group(2), outputs, f"--objective '{text}'")
    return Objective(sense, name, outputs[name].unit)  # type: ignore[arg-type]


def parse_constraint(
    text: str,
    outputs: Mapping[str, HeadlineOutput],
    to_si: Callable[[float, str, str, str], float],
) -> Constraint:
    """Constraint from ``OUTPUT <= VALUE [UNIT]``; ``to_si(value, unit, si_unit, where)``."""
    where = f"--constraint '{text}'"
    match = _CONSTRAINT.match(text)
    if not match:
        raise CalibError(f"{where}: expected 'OUTPUT <= VALUE [UNIT]' or 'OUTPUT >= VALUE [UNIT]'")
    name = output_name(match.group("name"), outputs, where)
    unit = outputs[name].unit
    given = match.group("unit") or unit
    limit = to_si(float(match.group("value")), given, unit, where)
    op = {"≤": "<=", "≥": ">="}.get(match.group("op"), match.group("op"))
    return Constraint(text=text.strip(), output=name, op=op, limit=limit, unit=unit)  # type: ignore[arg-type]


@dataclass(frozen=True, kw_only=True)
class Problem:
    """A design problem: the case (its variables are the design variables), ranges, goals."""

    case: StudyCase
    lower: np.ndarray
    upper: np.ndarray
    objective: Objective
    constraints: tuple[Constraint, ...]

    def point(self, u: np.ndarray) -> dict[str, float]:
        """The design point at scaled coordinates ``u`` in [0, 1]."""
        x = self.lower + np.clip(u, 0.0, 1.0) * (self.upper - self.lower)
        return {v.name: float(value) for v, value in zip(self.case.variables, x, strict=True)}


class Evaluator:
    """Headline outputs at scaled points, each point simulated once (objective and constraints
    of one SLSQP iterate share a run)."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        self.cache: dict[tuple[float, ...], dict[str, float] | None] = {}

    def outputs(self, u: np.ndarray) -> dict[str, float] | None:
        key = tuple(np.round(np.clip(u, 0.0, 1.0), 12))
        if key not in self.cache:
            try:
                self.cache[key] = evaluate(self.problem.case, self.problem.point(np.array(key)))
            except ModelError:
                self.cache[key] = None
        return self.cache[key]

    def value(self, u: np.ndarray, name: str) -> float:
        outputs = self.outputs(u)
        return math.nan if outputs is None else outputs[name]


@dataclass(frozen=True, kw_only=True)
class StartResult:
    """One SLSQP run: where it started and ended, and how it ended."""

    start: dict[str, float]
    end: dict[str, float]
    u: np.ndarray
    objective: float  # the objective output at the end [its unit]
    worst_margin: float  # the smallest scaled constraint margin (>= -FEASIBLE_TOL: feasible)
    success: bool
    message: str
    nfev: int


def run_start(problem: Problem, u0: np.ndarray, scale: float) -> StartResult:
    """SLSQP from ``u0``; ``scale`` makes the objective O(1) (its magnitude at the start)."""
    ev = Evaluator(problem)
    sign = -1.0 if problem.objective.sense == "maximize" else 1.0

    def objective(u: np.ndarray) -> float:
        value = ev.value(u, problem.objective.output)
        return sign * value / scale if math.isfinite(value) else PENALTY

    constraints = [
        {"type": "ineq", "fun": (lambda u, c=c: c.margin(ev.value(u, c.output)))}
        for c in problem.constraints
    ]
    d = u0.size
    result = minimize(
        objective,
        u0,
        method="SLSQP",
        bounds=[(0.0, 1.0)] * d,
        constraints=constraints,
        options={"maxiter": MAX_ITER, "ftol": FTOL, "eps": FD_STEP},
    )
    u = np.clip(result.x, 0.0, 1.0)
    margins = [c.margin(ev.value(u, c.output)) for c in problem.constraints]
    return StartResult(
        start=problem.point(u0),
        end=problem.point(u),
        u=u,
        objective=ev.value(u, problem.objective.output),
        worst_margin=min(margins, default=0.0),
        success=bool(result.success),
        message=str(result.message),
        nfev=len(ev.cache),
    )


def _run_start(args: tuple[Problem, np.ndarray, float]) -> StartResult:
    return run_start(*args)


@dataclass(frozen=True, kw_only=True)
class DesignResult:
    """The optimum of a design problem and what is known about it."""

    status: Literal["optimal", "not_converged", "infeasible"]
    message: str
    optimum: dict[str, float]
    outputs: dict[str, float]
    active_constraints: list[str]
    at_bounds: dict[str, str]
    sensitivities: dict[str, dict[str, float]]  # output -> variable -> d output / d variable
    shadow_prices: dict[str, float]  # active constraint -> d objective / d limit
    starts: list[StartResult] = field(default_factory=list)


def latin_starts(dimension: int, count: int, seed: int) -> np.ndarray:
    """``count`` start points in [0, 1]^dimension from a Latin hypercube."""
    return qmc.LatinHypercube(d=dimension, seed=seed).random(count)


def sensitivities(problem: Problem, u: np.ndarray) -> dict[str, dict[str, float]]:
    """d(output)/d(variable) at ``u`` for every headline output (central differences, one-sided
    at a bound), in output unit per variable unit; NaN where a run fails."""
    ev = Evaluator(problem)
    names = [o.name for o in problem.case.outputs]
    result: dict[str, dict[str, float]] = {n: {} for n in names}
    span = problem.upper - problem.lower
    for i, variable in enumerate(problem.case.variables):
        lo, hi = u.copy(), u.copy()
        lo[i], hi[i] = max(u[i] - SENSITIVITY_STEP, 0.0), min(u[i] + SENSITIVITY_STEP, 1.0)
        a, b = ev.outputs(lo), ev.outputs(hi)
        dx = (hi[i] - lo[i]) * span[i]
        for n in names:
            result[n][variable.name] = (
                math.nan if a is None or b is None or dx == 0 else (b[n] - a[n]) / dx
            )
    return result


def shadow_prices(
    problem: Problem,
    sens: Mapping[str, Mapping[str, float]],
    active: Sequence[Constraint],
    free: Sequence[str],
) -> dict[str, float]:
    """d(objective)/d(limit) of each active constraint: grad f = sum_k lambda_k grad c_k on the
    free variables (least squares). Empty when no variable is free or gradients are NaN."""
    if not active or not free:
        return {}
    grad_f = np.array([sens[problem.objective.output][v] for v in free])
    grads = np.array([[sens[c.output][v] for v in free] for c in active]).T
    if not (np.all(np.isfinite(grad_f)) and np.all(np.isfinite(grads))):
        return {}
    multipliers, *_ = np.linalg.lstsq(grads, grad_f, rcond=None)
    return {c.text: float(m) for c, m in zip(active, multipliers, strict=True)}


def optimise(problem: Problem, *, starts: int, seed: int, workers: int = 1) -> DesignResult:
    """Multistart SLSQP on ``problem``; the best feasible end point is the optimum."""
    d = len(problem.case.variables)
    points = latin_starts(d, starts, seed)
    center = Evaluator(problem).value(np.full(d, 0.5), problem.objective.output)
    scale = abs(center) if math.isfinite(center) and center != 0 else 1.0
    tasks = [(problem, u0, scale) for u0 in points]
    if workers > 1 and len(tasks) > 1:
        with ProcessPoolExecutor(max_workers=min(workers, len(tasks))) as pool:
            runs = list(pool.map(_run_start, tasks))
    else:
        runs = [_run_start(t) for t in tasks]
    sign = 1.0 if problem.objective.sense == "maximize" else -1.0
    feasible = [r for r in runs if r.worst_margin >= -FEASIBLE_TOL and math.isfinite(r.objective)]
    if feasible:  # a converged end point first: an unconverged one may sit just over a limit
        best = max([r for r in feasible if r.success] or feasible, key=lambda r: sign * r.objective)
        status = "optimal" if best.success else "not_converged"
        message = best.message
    else:
        best = max(runs, key=lambda r: r.worst_margin)
        status, message = "infeasible", "no start reached a point that meets every constraint"
    outputs = Evaluator(problem).outputs(best.u) or {}
    active = [
        c for c in problem.constraints if outputs and abs(c.margin(outputs[c.output])) <= ACTIVE_TOL
    ]
    at_bounds = {
        v.name: ("lower" if best.u[i] <= BOUND_TOL else "upper")
        for i, v in enumerate(problem.case.variables)
        if best.u[i] <= BOUND_TOL or best.u[i] >= 1.0 - BOUND_TOL
    }
    sens = sensitivities(problem, best.u)
    free = [v.name for v in problem.case.variables if v.name not in at_bounds]
    return DesignResult(
        status=status,  # type: ignore[arg-type]
        message=message,
        optimum=best.end,
        outputs=dict(outputs),
        active_constraints=[c.text for c in active],
        at_bounds=at_bounds,
        sensitivities=sens,
        shadow_prices=shadow_prices(problem, sens, active, free),
        starts=runs,
    )
