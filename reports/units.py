"""How units are written on every page and plot: one style (°C, W/(m²·K), mm) everywhere.

Values are stored in SI units (transformation temperatures in degC); ``display_unit`` says which
friendlier unit a stored one is shown in and the factor to convert, ``pretty_unit`` typesets a
unit string. The report, the batch index and the figures all go through these two functions.
"""

from __future__ import annotations

import math

#: SI unit -> (displayed unit, factor); displayed value = factor * stored value.
DISPLAY_UNITS: dict[str, tuple[str, float]] = {
    "m": ("mm", 1e3),
    "rad": ("deg", 180.0 / math.pi),
    "rad/s": ("deg/s", 180.0 / math.pi),
    "Pa": ("MPa", 1e-6),
    "N": ("N", 1.0),
    "N*m": ("N·m", 1.0),
    "degC": ("°C", 1.0),
    "1/m": ("1/m", 1.0),
    "A": ("A", 1.0),
    "V": ("V", 1.0),
    "1": ("1", 1.0),
}

_PRETTY = (("degC", "°C"), ("^2", "²"), ("^3", "³"), ("*", "·"))


def pretty_unit(unit: str) -> str:
    """Typeset ``unit``: ``degC`` -> ``°C``, ``^2`` -> ``²``, ``^3`` -> ``³``, ``*`` -> ``·``."""
    for plain, symbol in _PRETTY:
        unit = unit.replace(plain, symbol)
    return unit


def display_unit(unit: str) -> tuple[str, float]:
    """Return the unit a stored ``unit`` is shown in, and the factor to convert values to it.

    Units without an entry in ``DISPLAY_UNITS`` are typeset (``pretty_unit``), factor 1.
    """
    return DISPLAY_UNITS.get(unit, (pretty_unit(unit), 1.0))
