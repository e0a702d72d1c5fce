"""A device's setup mapping (the manifest's ``geometry``): its declared numbers with their
units, and checks for numbers and allowed keys.

Errors are SetupErrors whose message starts with the dotted key, e.g.
``geometry.load.stiffness_n_per_m: expected a number, found 'stiff'``.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from typing import Any

from models.errors import SetupError

GeometryUnits = Mapping[str, str]
"""The numbers a device reads from ``geometry``: dotted key below it (``"load.preload_n"``) ->
unit of the number (``"N"``). These are what a per-session ``geometry.<key>`` parameter may
move, in that unit; the key's name is not read for a unit."""


def keys_of(units: GeometryUnits, section: str) -> tuple[str, ...]:
    """The keys declared below ``geometry.<section>``, in declaration order."""
    prefix = f"{section}."
    return tuple(key[len(prefix) :] for key in units if key.startswith(prefix))


def number(mapping: Mapping[str, Any], key: str, where: str) -> float:
    """``mapping[key]`` as a float; SetupError naming ``where.key`` unless it is a number."""
    value = mapping.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SetupError(f"{where}.{key}: expected a number, found {value!r}")
    return float(value)


def only_keys(mapping: Mapping[str, Any], allowed: set[str], where: str) -> None:
    """SetupError naming the first key of ``mapping`` that is not in ``allowed``."""
    unknown = sorted(set(mapping) - allowed)
    if unknown:
        close = difflib.get_close_matches(unknown[0], sorted(allowed), n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise SetupError(
            f"{where}.{unknown[0]}: unknown key{hint}; expected one of: {', '.join(sorted(allowed))}"
        )
