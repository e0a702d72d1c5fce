"""What a sweep or a design varies: ``--vary NAME=...`` parsed into named, unit-carrying values.

A varied NAME is addressed as

- a parameter of the device (``h``, ``CA``, ``n_coils``): its value in the parameter's unit;
- ``geometry.<key>``: a number of the setup, a key of the device's ``geometry_units``
  (``geometry.wire.length_m``, ``geometry.load.stiffness_n_per_m``, ``geometry.cam.a_m``) or
  another number the reference geometry holds (``geometry.n_springs``);
- ``ambient_c``: the ambient temperature [degC];
- ``input.<name>.peak``: the input protocol ``<name>`` scaled so that its largest magnitude is
  this value, in the unit of its kind (A, V, 1 for a duty).

Values: ``START:STOP:N`` (N evenly spaced values, ends included), ``v1,v2,...`` (a list), or one
value; ``LO:HI`` (two numbers) is a range for ``calib design``. Errors name the flag.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from calib.errors import CalibError
from models.base import Device

Kind = Literal["parameter", "geometry", "ambient", "input"]
INPUT_UNITS = {"current": "A", "voltage": "V", "duty": "1", "stress": "Pa"}
MAX_POINTS = 1_000_000  # a grid larger than this is a typing mistake, not a study


@dataclass(frozen=True)
class Variable:
    """A varied quantity: its name as typed, how it is applied, and its unit."""

    name: str
    kind: Kind
    unit: str
    key: str  # parameter name, dotted geometry key, or input name
    lower: float = -math.inf
    upper: float = math.inf


def _leaf(geometry: Mapping[str, Any], dotted: str) -> Any:
    node: Any = geometry
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


def resolve_variable(
    device: Device, name: str, geometry: Mapping[str, Any], inputs: Mapping[str, Any], flag: str
) -> Variable:
    """The Variable ``name`` of ``device``; CalibError naming ``flag`` and what is accepted."""
    specs = {p.name: p for p in device.parameters}
    if name in specs:
        spec = specs[name]
        return Variable(name, "parameter", spec.unit, name, spec.lower, spec.upper)
    if name == "ambient_c":
        return Variable(name, "ambient", "degC", name)
    if name.startswith("geometry."):
        key = name.removeprefix("geometry.")
        value = _leaf(geometry, key)
        numeric = isinstance(value, int | float) and not isinstance(value, bool)
        if key in device.geometry_units or numeric:
            return Variable(name, "geometry", device.geometry_units.get(key, "1"), key)
        known = sorted(set(device.geometry_units))
        raise CalibError(
            f"{flag} {name}: {device.name} has no geometry number '{key}'; declared: "
            f"{', '.join('geometry.' + k for k in known) or 'none'}"
        )
    if name.startswith("input.") and name.endswith(".peak"):
        key = name.removeprefix("input.").removesuffix(".peak")
        if key not in inputs:
            raise CalibError(
                f"{flag} {name}: {device.name} has no input '{key}'; inputs: "
                f"{', '.join(inputs) or 'none'}"
            )
        kind = inputs[key].kind
        if kind not in INPUT_UNITS:
            raise CalibError(f"{flag} {name}: a {kind} protocol cannot be scaled to a peak")
        return Variable(name, "input", INPUT_UNITS[kind], key)
    raise CalibError(
        f"{flag} {name}: not a parameter of {device.name} ({', '.join(specs)}), nor "
        "geometry.<key>, ambient_c or input.<name>.peak"
    )


def _number(text: str, flag: str, spec: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise CalibError(f"{flag} {spec}: '{text}' is not a number") from None
    if not math.isfinite(value):
        raise CalibError(f"{flag} {spec}: values must be finite, found '{text}'")
    return value


def split_spec(spec: str, flag: str) -> tuple[str, str]:
    """``NAME=VALUES`` -> (NAME, VALUES); CalibError naming ``flag`` otherwise."""
    name, sep, values = spec.partition("=")
    if not sep or not name.strip() or not values.strip():
        raise CalibError(f"{flag} {spec}: expected NAME=START:STOP:N, NAME=v1,v2,... or NAME=LO:HI")
    return name.strip(), values.strip()


def grid_values(spec: str, flag: str = "--vary") -> tuple[str, np.ndarray]:
    """(NAME, values) from ``NAME=START:STOP:N``, ``NAME=v1,v2,...`` or ``NAME=v``."""
    name, text = split_spec(spec, flag)
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise CalibError(f"{flag} {spec}: expected START:STOP:N, found '{text}'")
        start, stop = _number(parts[0], flag, spec), _number(parts[1], flag, spec)
        try:
            count = int(parts[2])
        except ValueError:
            raise CalibError(
                f"{flag} {spec}: N must be a whole number, found '{parts[2]}'"
            ) from None
        if count < 1 or (count == 1 and start != stop):
            raise CalibError(f"{flag} {spec}: N must be >= 2 (or 1 with START = STOP)")
        return name, np.linspace(start, stop, count)
    values = np.array([_number(v.strip(), flag, spec) for v in text.split(",")])
    return name, values


def range_values(spec: str, flag: str = "--vary") -> tuple[str, float, float]:
    """(NAME, LO, HI) from ``NAME=LO:HI`` with LO < HI."""
    name, text = split_spec(spec, flag)
    parts = text.split(":")
    if len(parts) != 2:
        raise CalibError(f"{flag} {spec}: expected NAME=LO:HI, found '{text}'")
    lo, hi = (_number(p, flag, spec) for p in parts)
    if not lo < hi:
        raise CalibError(f"{flag} {spec}: LO must be below HI")
    return name, lo, hi


def check_within(variable: Variable, values: Sequence[float], flag: str) -> None:
    """CalibError unless every value lies within the variable's (parameter) bounds."""
    for value in values:
        if not variable.lower <= value <= variable.upper:
            raise CalibError(
                f"{flag} {variable.name}={value:g}: outside the bounds "
                f"[{variable.lower:g}, {variable.upper:g}] {variable.unit}"
            )


def grid_points(
    variables: Sequence[Variable], values: Sequence[np.ndarray]
) -> list[dict[str, float]]:
    """Every combination of the values (the first variable varies slowest)."""
    count = math.prod(len(v) for v in values)
    if count > MAX_POINTS:
        raise CalibError(f"--vary: {count} points exceed the limit of {MAX_POINTS}")
    names = [v.name for v in variables]
    return [
        dict(zip(names, map(float, combo), strict=True)) for combo in itertools.product(*values)
    ]
