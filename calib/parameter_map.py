"""Physical parameters <-> lmfit.Parameters: bounds and orderings that hold, per-session nuisances.

Bounds and vary flags are copied, never "fixed up" (lmfit's Parameter silently swaps min > max;
ParameterSet has already refused that). Orderings such as As < Af hold at every trial point
together with both parameters' own bounds, whichever ends are free:

- both free: lmfit varies the lower one ``lo`` in [lo.min, min(lo.max, hi.max - gap)] and the
  position ``p`` in [0, 1] of the upper one in what remains of its range,
  ``hi = a + p (hi.max - a)`` with ``a = max(lo + gap, hi.min)`` (with an infinite hi.max, a
  distance ``hi = a + d``, d >= 0);
- one end fixed: the free end's bound on that side is tightened to the fixed value (minus or
  plus the gap);
- none free: the starting values must already be ordered (the model checks).

So the map is a bounded transform: the optimiser never proposes an unordered or out-of-bound
point. ``gap`` keeps the order strict: GAP_FRACTION of the pair's largest finite bound. Standard
errors of a transformed parameter come from the transform's Jacobian (cov = J C J^T).
Nuisances are named ``<name>__s<i>`` in lmfit and ``<name>[<session>]`` in results; a session
carries only the nuisances that apply to it (``offset.force`` only where force is fitted).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import lmfit
import numpy as np

from calib.problem import Nuisance, Problem
from models.errors import ParameterError
from models.material import ORDERINGS
from models.parameters import Parameter, ParameterSet

GAP_FRACTION = 1e-9  # smallest hi - lo, relative to the pair's largest finite bound (keeps it > 0)


@dataclass(frozen=True, kw_only=True)
class Reported:
    """A free physical parameter as results name it, with the lmfit parameters it depends on."""

    name: str  # "As" or "ambient_c[wire-blocked]"
    lmfit_terms: tuple[str, ...]  # (its own name) for a direct one; (lo, position) for an upper end
    unit: str
    session: int | None  # index of the experiment for a nuisance, None for shared

    @property
    def direct(self) -> bool:
        """Whether lmfit varies this parameter itself (not through a transform)."""
        return self.lmfit_terms == (self.name,)


@dataclass(frozen=True, kw_only=True)
class UpperEnd:
    """The upper parameter of an ordered pair whose ends are both free: hi from (lo, position)."""

    lo: str
    hi: str
    lower: float  # hi's own bounds
    upper: float
    gap: float

    @property
    def term(self) -> str:
        """The lmfit name of hi's position in [0, 1] (or its distance above, if hi.max is inf)."""
        return f"{self.hi}_position" if math.isfinite(self.upper) else f"{self.hi}_above"

    def value(self, lo: np.ndarray | float, position: np.ndarray | float) -> np.ndarray | float:
        """hi at (lo, position); element-wise for arrays (posterior samples)."""
        if isinstance(lo, float) and isinstance(position, float):  # every residual: no numpy
            start = max(lo + self.gap, self.lower)
            if math.isfinite(self.upper):
                return min(self.upper, start + position * (self.upper - start))
            return start + position
        a = np.maximum(np.asarray(lo, dtype=float) + self.gap, self.lower)
        if math.isfinite(self.upper):
            hi = np.minimum(self.upper, a + np.asarray(position) * (self.upper - a))
        else:
            hi = a + np.asarray(position)
        return float(hi) if np.ndim(hi) == 0 else hi

    def gradient(self, lo: float, position: float) -> tuple[float, float]:
        """(d hi / d lo, d hi / d position) at a point."""
        above = lo + self.gap > self.lower  # a follows lo, else a sits at hi's lower bound
        if math.isfinite(self.upper):
            a = max(lo + self.gap, self.lower)
            return ((1.0 - position) if above else 0.0), self.upper - a
        return (1.0 if above else 0.0), 1.0

    def position(self, lo: float, hi: float) -> float:
        """The position that gives ``hi`` at ``lo`` (the inverse of ``value``)."""
        a = max(lo + self.gap, self.lower)
        if not math.isfinite(self.upper):
            return max(hi - a, 0.0)
        span = self.upper - a
        return min(max((hi - a) / span, 0.0), 1.0) if span > 0 else 0.0


def _slug(name: str) -> str:
    return name.replace(".", "_").replace("-", "_")


def _gap(*entries: Parameter) -> float:
    finite = [abs(b) for e in entries for b in (e.lower, e.upper) if math.isfinite(b)]
    return GAP_FRACTION * max([*finite, 1.0])


class ParameterMap:
    """Builds the lmfit parameters of a problem and maps lmfit values back to physics."""

    def __init__(
        self,
        params: ParameterSet,
        *,
        sessions: Sequence[str],
        nuisances: Sequence[Sequence[Nuisance]],
        initial_nuisances: Sequence[Mapping[str, float]],
    ) -> None:
        self.params, self.sessions = params, tuple(sessions)
        self.nuisances = [tuple(n) for n in nuisances]
        self.initial_nuisances = [dict(v) for v in initial_nuisances]
        self.upper_ends: dict[str, UpperEnd] = {}
        self.bounds: dict[str, tuple[float, float]] = {
            p.name: (p.lower, p.upper) for p in params.entries
        }
        for lo, hi in ORDERINGS:
            if lo in params and hi in params:
                self._order(params.parameter(lo), params.parameter(hi))

    @classmethod
    def for_problem(
        cls,
        problem: Problem,
        params: ParameterSet | None = None,
        initial_nuisances: Sequence[Mapping[str, float]] | None = None,
    ) -> ParameterMap:
        """The map of ``problem`` (optionally other starting values of its parameters)."""
        return cls(
            problem.params if params is None else params,
            sessions=[e.session for e in problem.experiments],
            nuisances=problem.session_nuisances(),
            initial_nuisances=problem.initial_nuisances()
            if initial_nuisances is None
            else initial_nuisances,
        )

    def _order(self, lo: Parameter, hi: Parameter) -> None:
        """Record the bounds (or transform) that keep lo < hi, or refuse an impossible start."""
        gap = _gap(lo, hi)
        if not lo.vary and not hi.vary:
            return  # fixed values: the model's own check refuses an unordered pair
        if not lo.value < hi.value:
            raise ParameterError(
                f"parameters '{lo.name}' ({lo.value!r}) and '{hi.name}' ({hi.value!r}): the "
                f"starting values must satisfy {lo.name} < {hi.name}"
            )
        if lo.vary and hi.vary:
            lo_upper = min(lo.upper, hi.upper - gap)
            if not lo.lower < lo_upper:
                raise ParameterError(
                    f"parameters '{lo.name}' in [{lo.lower!r}, {lo.upper!r}] and '{hi.name}' in "
                    f"[{hi.lower!r}, {hi.upper!r}]: no {lo.name} < {hi.name} within the bounds"
                )
            self.bounds[lo.name] = (lo.lower, lo_upper)
            self.upper_ends[hi.name] = UpperEnd(
                lo=lo.name, hi=hi.name, lower=hi.lower, upper=hi.upper, gap=gap
            )
        elif hi.vary:
            self.bounds[hi.name] = (max(hi.lower, lo.value + gap), hi.upper)
        else:
            self.bounds[lo.name] = (lo.lower, min(lo.upper, hi.value - gap))

    def nuisance_name(self, nuisance: Nuisance, session: int) -> str:
        return f"{_slug(nuisance.name)}__s{session}"

    def lmfit_parameters(self) -> lmfit.Parameters:
        """lmfit.Parameters of the shared parameters, positions and per-session nuisances."""
        out = lmfit.Parameters()
        for p in self.params.entries:
            if p.name in self.upper_ends:
                continue
            lower, upper = self.bounds[p.name]
            out.add(p.name, value=p.value, min=lower, max=upper, vary=p.vary)
        for end in self.upper_ends.values():
            position = end.position(self.params[end.lo], self.params[end.hi])
            upper = 1.0 if math.isfinite(end.upper) else math.inf
            out.add(end.term, value=position, min=0.0, max=upper, vary=True)
        for i, values in enumerate(self.initial_nuisances):
            for n in self.nuisances[i]:
                value = values[n.name]
                if not n.lower <= value <= n.upper:
                    raise ParameterError(
                        f"per-session parameter '{n.name}' of session '{self.sessions[i]}': "
                        f"initial value {value!r} is outside its bounds [{n.lower!r}, {n.upper!r}]"
                    )
                out.add(self.nuisance_name(n, i), value=value, min=n.lower, max=n.upper)
        return out

    def unpack(self, p: lmfit.Parameters) -> tuple[dict[str, float], list[dict[str, float]]]:
        """(shared physical values, per-session nuisance values) from lmfit parameters."""
        shared = {name: float(p[name].value) for name in self.params if name not in self.upper_ends}
        for name, end in self.upper_ends.items():
            shared[name] = float(end.value(shared[end.lo], p[end.term].value))
        per_session = [
            {n.name: float(p[self.nuisance_name(n, i)].value) for n in self.nuisances[i]}
            for i in range(len(self.sessions))
        ]
        return shared, per_session

    def reported(self) -> list[Reported]:
        """Free physical parameters in result order: shared first, then nuisances per session."""
        rows = []
        for name in self.params.free:
            end = self.upper_ends.get(name)
            terms = (end.lo, end.term) if end else (name,)
            rows.append(
                Reported(
                    name=name,
                    lmfit_terms=terms,
                    unit=self.params.parameter(name).unit,
                    session=None,
                )
            )
        for i, session in enumerate(self.sessions):
            for n in self.nuisances[i]:
                rows.append(
                    Reported(
                        name=f"{n.name}[{session}]",
                        lmfit_terms=(self.nuisance_name(n, i),),
                        unit=n.unit,
                        session=i,
                    )
                )
        return rows

    def reported_values(self, values: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Each reported parameter from arrays of the lmfit values (e.g. posterior samples)."""
        out = {}
        for row in self.reported():
            end = self.upper_ends.get(row.name) if row.session is None else None
            if end is None:
                out[row.name] = np.asarray(values[row.lmfit_terms[0]], dtype=float)
            else:
                out[row.name] = np.asarray(end.value(values[end.lo], values[end.term]))
        return out

    def jacobian(self, var_names: Sequence[str], x: Mapping[str, float]) -> np.ndarray:
        """d(reported parameters) / d(lmfit varying parameters) at the lmfit values ``x``."""
        position = {name: k for k, name in enumerate(var_names)}
        rows = self.reported()
        m = np.zeros((len(rows), len(var_names)))
        for r, row in enumerate(rows):
            end = self.upper_ends.get(row.name) if row.session is None else None
            if end is None:
                m[r, position[row.lmfit_terms[0]]] = 1.0
                continue
            d_lo, d_position = end.gradient(x[end.lo], x[end.term])
            m[r, position[end.lo]] += d_lo
            m[r, position[end.term]] += d_position
        return m

    def covariance(
        self, var_names: Sequence[str], covar: np.ndarray, x: Mapping[str, float]
    ) -> np.ndarray:
        """Covariance of the reported parameters from lmfit's covariance: J C J^T."""
        m = self.jacobian(var_names, x)
        return m @ covar @ m.T
