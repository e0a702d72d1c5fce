"""Did the fit identify its free parameters? Movement from the start and the Jacobian's rank.

A least-squares optimum says nothing about a parameter that the simulated channels do not
depend on, or about a combination of parameters that move them in the same way. Both show in
the Jacobian of the weighted residuals at the optimum (scipy's, which lmfit keeps as
``out.jac``): a column whose effect is negligible, or a near-zero singular value of the
column-normalised matrix. When no free parameter moved from its start at all, the optimiser
found no direction that lowers chi-square, whatever the Jacobian says.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from calib.identifiability import HINTS
from calib.parameter_map import ParameterMap

# a change of the parameter by its own magnitude (or by 1 unit at zero) that moves the weighted
# residuals by less than this (chi-square by < 1e-6, against 1 for a standard error): no effect
INSENSITIVE_EFFECT = 1e-3
# a 2-point finite-difference Jacobian is accurate to ~1e-8 relative: a singular value of the
# column-normalised Jacobian below 1e-6 of the largest cannot be told from zero
RANK_TOLERANCE = 1e-6
NULL_COMPONENT = 0.1  # a parameter with this share of a null direction is part of the confound


@dataclass(frozen=True, kw_only=True)
class Identification:
    """What the fit determined: ``ok``, or the parameters it could not and why (``message``)."""

    ok: bool
    message: str
    unmoved: bool = False
    insensitive: tuple[str, ...] = ()
    confounded: tuple[str, ...] = ()
    rank: int | None = None
    nvarys: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {
            "identified": self.ok,
            "unmoved": self.unmoved,
            "insensitive": list(self.insensitive),
            "confounded": list(self.confounded),
            "rank": self.rank,
            "nvarys": self.nvarys,
        }


def _names(pmap: ParameterMap) -> dict[str, str]:
    """lmfit name -> reported name (an upper end's position term reports as the upper end)."""
    names = {}
    for row in pmap.reported():
        names[row.lmfit_terms[-1]] = row.name
    return names


def identification(out: Any, pmap: ParameterMap) -> Identification:
    """Identification of the free parameters at the optimum ``out`` (an lmfit result)."""
    var_names = list(out.var_names)
    n = len(var_names)
    names = _names(pmap)
    x = np.array([float(out.params[v].value) for v in var_names])
    x0 = np.asarray(getattr(out, "init_vals", x), dtype=float)
    if n and x0.shape == x.shape and np.array_equal(x, x0):
        listed = ", ".join(names.get(v, v) for v in var_names)
        return Identification(
            ok=False,
            message=f"not identified: no free parameter moved from its start ({listed}); the measured "
            "channels do not depend on them near the start",
            unmoved=True,
            nvarys=n,
        )
    jac = getattr(out, "jac", None)
    if jac is None or np.ndim(jac) != 2 or np.shape(jac)[1] != n:
        return Identification(
            ok=True, message="", nvarys=n
        )  # no Jacobian kept (aborted): nothing to judge
    jac = np.asarray(jac, dtype=float)
    columns = np.linalg.norm(jac, axis=0)
    scale = np.where(x != 0, np.abs(x), np.where(x0 != 0, np.abs(x0), 1.0))
    insensitive = tuple(
        names.get(v, v)
        for v, c, s in zip(var_names, columns, scale, strict=True)
        if not c * s > INSENSITIVE_EFFECT
    )
    sensitive = columns * scale > INSENSITIVE_EFFECT
    confounded: tuple[str, ...] = ()
    rank = int(np.count_nonzero(sensitive))
    if rank >= 2:
        normalised = jac[:, sensitive] / columns[sensitive]
        _, s, vt = np.linalg.svd(normalised, full_matrices=False)
        small = s < RANK_TOLERANCE * s[0]
        rank = int(np.count_nonzero(~small))
        if small.any():
            share = np.max(np.abs(vt[small]), axis=0)
            kept = [v for v, ok in zip(var_names, sensitive, strict=True) if ok]
            confounded = tuple(
                names.get(v, v) for v, c in zip(kept, share, strict=True) if c > NULL_COMPONENT
            )
    if not insensitive and not confounded:
        return Identification(ok=True, message="", rank=rank, nvarys=n)
    parts = []
    if insensitive:
        parts.append(f"{', '.join(insensitive)} do(es) not change the simulated channels")
    if confounded:
        parts.append(f"the data cannot separate {', '.join(confounded)}")
        bases = [c.split("[")[0] for c in confounded]
        hints = {
            HINTS[k]
            for i, a in enumerate(bases)
            for b in bases[i + 1 :]
            if (k := frozenset({a, b})) in HINTS
        }
        parts += [f"to separate them, {h}" for h in sorted(hints)]
    return Identification(
        ok=False,
        message=f"not identified (Jacobian rank {rank} of {n}): {'; '.join(parts)}",
        insensitive=insensitive,
        confounded=confounded,
        rank=rank,
        nvarys=n,
    )
