"""Physical parameters <-> lmfit.Parameters, with ordering constraints and per-session nuisances.

Bounds and vary flags are copied, never "fixed up" (lmfit's Parameter silently swaps min > max;
ParameterSet has already refused that). Ordering constraints such as As < Af are kept by
fitting the positive width: when both ends vary, lmfit varies ``As`` and ``Af_minus_As > 0``,
and ``Af = As + Af_minus_As`` is an lmfit expression. Nuisances are named ``<name>__s<i>`` in
lmfit and ``<name>[<session>]`` in results.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import lmfit
import numpy as np

from calib.problem import Nuisance
from models.errors import ParameterError
from models.parameters import ParameterSet

# (lower, upper) pairs that physics orders, by the shared parameter names of DESIGN.md
ORDERINGS: tuple[tuple[str, str], ...] = (("As", "Af"), ("Mf", "Ms"), ("Gm", "Ga"), ("Em", "Ea"))
WIDTH_FLOOR = 1e-9  # smallest width, relative to the larger bound's magnitude (keeps it > 0)


@dataclass(frozen=True)
class Reported:
    """A free physical parameter as results name it, with where its value lives in lmfit."""

    name: str  # "As" or "ambient_c[wire-blocked]"
    lmfit_terms: tuple[str, ...]  # its value is the sum of these lmfit parameters
    unit: str
    session: int | None  # index of the experiment for a nuisance, None for shared


def _slug(name: str) -> str:
    return name.replace(".", "_").replace("-", "_")


class ParameterMap:
    """Builds the lmfit parameters of a problem and maps lmfit values back to physics."""

    def __init__(
        self,
        params: ParameterSet,
        nuisances: Sequence[Nuisance],
        sessions: Sequence[str],
        initial_nuisances: Sequence[dict[str, float]],
    ) -> None:
        self.params, self.nuisances, self.sessions = params, tuple(nuisances), tuple(sessions)
        self.initial_nuisances = [dict(v) for v in initial_nuisances]
        free = set(params.free)
        self.widths = {hi: lo for lo, hi in ORDERINGS if lo in free and hi in free}
        for hi, lo in self.widths.items():
            if not params[lo] < params[hi]:
                raise ParameterError(
                    f"parameters '{lo}' ({params[lo]!r}) and '{hi}' ({params[hi]!r}): initial "
                    f"values must satisfy {lo} < {hi}"
                )

    def width_name(self, hi: str) -> str:
        return f"{hi}_minus_{self.widths[hi]}"

    def nuisance_name(self, nuisance: Nuisance, session: int) -> str:
        return f"{_slug(nuisance.name)}__s{session}"

    def lmfit_parameters(self) -> lmfit.Parameters:
        """lmfit.Parameters of the shared parameters, widths and per-session nuisances."""
        out = lmfit.Parameters()
        for p in self.params.entries:
            if p.name in self.widths:
                continue
            out.add(p.name, value=p.value, min=p.lower, max=p.upper, vary=p.vary)
        for hi, lo in self.widths.items():
            upper, lower = self.params.parameter(hi), self.params.parameter(lo)
            floor = WIDTH_FLOOR * max(abs(upper.upper), abs(lower.upper), 1.0)
            out.add(self.width_name(hi), value=upper.value - lower.value, min=floor,
                    max=upper.upper - lower.lower, vary=True)  # fmt: skip
            out.add(hi, expr=f"{lo} + {self.width_name(hi)}")
        for i, values in enumerate(self.initial_nuisances):
            for n in self.nuisances:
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
        shared = {name: float(p[name].value) for name in self.params}
        per_session = [
            {n.name: float(p[self.nuisance_name(n, i)].value) for n in self.nuisances}
            for i in range(len(self.sessions))
        ]
        return shared, per_session

    def reported(self) -> list[Reported]:
        """Free physical parameters in result order: shared first, then nuisances per session."""
        rows = []
        for name in self.params.free:
            terms = (self.widths[name], self.width_name(name)) if name in self.widths else (name,)
            rows.append(Reported(name, terms, self.params.parameter(name).unit, None))
        for i, session in enumerate(self.sessions):
            for n in self.nuisances:
                rows.append(
                    Reported(f"{n.name}[{session}]", (self.nuisance_name(n, i),), n.unit, i)
                )
        return rows

    def covariance(self, var_names: Sequence[str], covar: np.ndarray) -> np.ndarray:
        """Covariance of the reported parameters from lmfit's covariance of its varying ones.

        Each reported value is a sum of lmfit parameters (As + Af_minus_As), so with the 0/1
        matrix M, cov = M C M^T.
        """
        position = {name: k for k, name in enumerate(var_names)}
        rows = self.reported()
        m = np.zeros((len(rows), len(var_names)))
        for r, row in enumerate(rows):
            for term in row.lmfit_terms:
                m[r, position[term]] = 1.0
        return m @ covar @ m.T
