"""ParameterSet <-> lmfit.Parameters: bounds and vary flags are copied, never "fixed up"."""

from __future__ import annotations

import lmfit

from models.parameters import ParameterSet


def to_lmfit(params: ParameterSet) -> lmfit.Parameters:
    """lmfit.Parameters with the same values, bounds and vary flags.

    ParameterSet has already checked lower < upper and lower <= value <= upper, so lmfit's
    silent swapping and clipping (lmfit/parameter.py::_init_bounds) never happens.
    """
    out = lmfit.Parameters()
    for p in params.entries:
        out.add(p.name, value=p.value, min=p.lower, max=p.upper, vary=p.vary)
    return out


def values_of(params: lmfit.Parameters) -> dict[str, float]:
    """Plain ``{name: value}`` of lmfit parameters."""
    return {name: float(p.value) for name, p in params.items()}
