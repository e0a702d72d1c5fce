"""Table-driven conversion of lab units to the SI units of the channel table.

Pure numerics, no I/O. Every unit is one row ``si = factor * value + offset``, grouped by the
SI unit it converts to. Only temperatures have an offset (affine units); a *difference* or a
noise amplitude of those converts with the factor alone (see `to_si_difference`).
Temperatures convert to degC, not K, because the SMA literature and the channel table use degC.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ingest.errors import UnitError


@dataclass(frozen=True, kw_only=True)
class Unit:
    """One unit: its symbol, the SI unit it converts to, and ``si = factor * value + offset``."""

    symbol: str
    si_unit: str
    factor: float
    offset: float = 0.0


# Inches and pound-force are exact by definition (NIST SP 811, appendix B).
_INCH_M = 0.0254
_POUND_FORCE_N = 4.4482216152605

_ROWS: tuple[Unit, ...] = (
    # length -> m
    Unit(symbol="m", si_unit="m", factor=1.0),
    Unit(symbol="cm", si_unit="m", factor=1e-2),
    Unit(symbol="mm", si_unit="m", factor=1e-3),
    Unit(symbol="um", si_unit="m", factor=1e-6),
    Unit(symbol="in", si_unit="m", factor=_INCH_M),
    # force -> N
    Unit(symbol="N", si_unit="N", factor=1.0),
    Unit(symbol="kN", si_unit="N", factor=1e3),
    Unit(symbol="mN", si_unit="N", factor=1e-3),
    Unit(symbol="lbf", si_unit="N", factor=_POUND_FORCE_N),
    # voltage -> V
    Unit(symbol="V", si_unit="V", factor=1.0),
    Unit(symbol="mV", si_unit="V", factor=1e-3),
    Unit(symbol="uV", si_unit="V", factor=1e-6),
    # current -> A
    Unit(symbol="A", si_unit="A", factor=1.0),
    Unit(symbol="mA", si_unit="A", factor=1e-3),
    # time -> s
    Unit(symbol="s", si_unit="s", factor=1.0),
    Unit(symbol="ms", si_unit="s", factor=1e-3),
    Unit(symbol="min", si_unit="s", factor=60.0),
    Unit(symbol="h", si_unit="s", factor=3600.0),
    # temperature -> degC (affine): degC = K - 273.15 ; degC = (degF - 32) * 5/9
    Unit(symbol="degC", si_unit="degC", factor=1.0),
    Unit(symbol="K", si_unit="degC", factor=1.0, offset=-273.15),
    Unit(symbol="degF", si_unit="degC", factor=5.0 / 9.0, offset=-32.0 * 5.0 / 9.0),
    # dimensionless (duty, strain, martensite fraction) -> 1
    Unit(symbol="1", si_unit="1", factor=1.0),
    Unit(symbol="%", si_unit="1", factor=1e-2),
    Unit(symbol="ustrain", si_unit="1", factor=1e-6),
    # pressure and stress -> Pa
    Unit(symbol="Pa", si_unit="Pa", factor=1.0),
    Unit(symbol="kPa", si_unit="Pa", factor=1e3),
    Unit(symbol="MPa", si_unit="Pa", factor=1e6),
    Unit(symbol="GPa", si_unit="Pa", factor=1e9),
    # angle -> rad
    Unit(symbol="rad", si_unit="rad", factor=1.0),
    Unit(symbol="deg", si_unit="rad", factor=math.pi / 180.0),
    # angular velocity -> rad/s
    Unit(symbol="rad/s", si_unit="rad/s", factor=1.0),
    Unit(symbol="deg/s", si_unit="rad/s", factor=math.pi / 180.0),
    Unit(symbol="rpm", si_unit="rad/s", factor=2.0 * math.pi / 60.0),
    # torque -> N*m
    Unit(symbol="N*m", si_unit="N*m", factor=1.0),
    Unit(symbol="N*mm", si_unit="N*m", factor=1e-3),
    # curvature -> 1/m
    Unit(symbol="1/m", si_unit="1/m", factor=1.0),
    Unit(symbol="1/mm", si_unit="1/m", factor=1e3),
)

UNITS: dict[tuple[str, str], Unit] = {(u.symbol, u.si_unit): u for u in _ROWS}
"""Every known conversion, keyed by ``(unit, si_unit)``."""

_BY_SI: dict[str, tuple[str, ...]] = {}
for _unit in _ROWS:
    _BY_SI[_unit.si_unit] = (*_BY_SI.get(_unit.si_unit, ()), _unit.symbol)


def accepted_units(si_unit: str) -> tuple[str, ...]:
    """Return the units that convert to ``si_unit``, SI unit first.

    Raises
    ------
    UnitError
        If ``si_unit`` has no row in the table.
    """
    try:
        return _BY_SI[si_unit]
    except KeyError:
        raise UnitError(
            f"no unit table for SI unit '{si_unit}'; known SI units: {', '.join(_BY_SI)}"
        ) from None


_QUANTITIES: dict[str, str] = {
    "m": "length",
    "N": "force",
    "V": "voltage",
    "A": "current",
    "s": "time",
    "degC": "temperature",
    "1": "dimensionless",
    "Pa": "pressure or stress",
    "rad": "angle",
    "rad/s": "angular velocity",
    "N*m": "torque",
    "1/m": "curvature",
}


def conversion_problem(unit: str, si_unit: str) -> str | None:
    """Say why ``unit`` cannot be converted to ``si_unit``, or return None when it can.

    Used by the manifest to reject a unit before any file is read.
    """
    if (unit, si_unit) in UNITS or unit == si_unit:
        return None
    accepted = ", ".join(_BY_SI.get(si_unit, (si_unit,)))
    target = _QUANTITIES.get(si_unit)
    other = [_QUANTITIES.get(u.si_unit, u.si_unit) for u in _ROWS if u.symbol == unit]
    if other and target:
        found = f"unit '{unit}' is a {other[0]} unit, not a {target} unit ('{si_unit}')"
    elif other:
        found = f"unit '{unit}' is a {other[0]} unit and cannot be converted to '{si_unit}'"
    else:
        found = f"unknown unit '{unit}' for '{si_unit}'"
    return f"{found}; accepted: {accepted}"


def _lookup(unit: str, si_unit: str, what: str) -> Unit:
    """Find the row converting ``unit`` to ``si_unit`` or raise a one-line UnitError."""
    problem = conversion_problem(unit, si_unit)
    if problem is not None:
        raise UnitError(f"{what}: {problem}")
    # An SI unit converts to itself even when the table has no row for it.
    return UNITS.get((unit, si_unit), Unit(symbol=unit, si_unit=si_unit, factor=1.0))


def to_si(values: np.ndarray, unit: str, si_unit: str, *, what: str) -> np.ndarray:
    """Convert absolute values given in ``unit`` to ``si_unit`` (offsets applied).

    Parameters
    ----------
    values : array_like
        Values in ``unit``; NaN stays NaN.
    unit : str
        Unit of ``values``, e.g. ``"mm"`` or ``"degF"``.
    si_unit : str
        Target unit from the channel table, e.g. ``"m"`` or ``"degC"``.
    what : str
        Where the unit came from, for the message (``"sensors.logger.channels.displacement"``).

    Returns
    -------
    numpy.ndarray
        New float64 array in ``si_unit``; the input is not changed.

    Raises
    ------
    UnitError
        If ``unit`` is unknown or of another dimension than ``si_unit``.
    """
    row = _lookup(unit, si_unit, what)
    converted = np.asarray(values, dtype=np.float64) * row.factor
    converted += row.offset  # in place: a large column is not copied twice
    return converted


def to_si_difference(values: np.ndarray, unit: str, si_unit: str, *, what: str) -> np.ndarray:
    """Convert a difference or a noise amplitude (no offset, even for degF and K).

    A 1-sigma noise of 1.8 degF is 1.0 degC, whereas the temperature 1.8 degF is -16.8 degC.

    Raises
    ------
    UnitError
        As `to_si`.
    """
    row = _lookup(unit, si_unit, what)
    return np.asarray(values, dtype=np.float64) * row.factor


def scale_factor(unit: str, si_unit: str, *, what: str) -> float:
    """Return the factor of a multiplicative unit: ``si = factor * value``.

    Raises
    ------
    UnitError
        If the unit is unknown or of the wrong dimension, or if it is affine (degF, K): a factor
        alone would convert their absolute values wrongly; use `to_si` or `to_si_difference`.
    """
    row = _lookup(unit, si_unit, what)
    if row.offset != 0.0:
        raise UnitError(
            f"{what}: unit '{unit}' has an offset to '{si_unit}', so no single factor converts "
            "it; use to_si for values or to_si_difference for differences"
        )
    return row.factor


# Unit text as instruments write it -> the symbol of the table above. Instron and MTS put the
# unit in brackets ("(mm)", "Load (N)"), LabVIEW and NI write "Volts", FlukeView and MTS write
# "°C" or just "C" for temperature, MTS writes strain as "mm/mm".
UNIT_ALIASES: dict[str, str] = {
    "Volts": "V", "Volt": "V", "volts": "V", "Amps": "A", "Amperes": "A",
    "°C": "degC", "ºC": "degC", "C": "degC", "deg C": "degC", "Celsius": "degC",
    "°F": "degF", "F": "degF", "Kelvin": "K",
    "mm/mm": "1", "in/in": "1", "m/m": "1",
    "sec": "s", "Sec": "s", "hr": "h", "inch": "in", "lb": "lbf", "°": "deg", "Nm": "N*m",
}  # fmt: skip


def normalize_unit(text: str) -> str | None:
    """The table symbol of unit ``text`` found in a file, or None when it is not recognised.

    Brackets and spaces around the unit are ignored: ``"(mm)"`` -> ``"mm"``, ``"°C"`` ->
    ``"degC"``, ``"Volts"`` -> ``"V"``.
    """
    bare = text.strip().strip("()[]").strip()
    bare = UNIT_ALIASES.get(bare, bare)
    return bare if any(bare == u.symbol for u in _ROWS) else None


def same_quantity_and_scale(file_unit: str, manifest_unit: str) -> bool:
    """Whether a unit stated in a file agrees with the manifest's unit of that column.

    Both are normalised first; an unrecognised file unit cannot disagree (returns True).
    """
    found, declared = normalize_unit(file_unit), normalize_unit(manifest_unit)
    if found is None or declared is None:
        return True
    if found == declared:
        return True
    rows = {u.symbol: u for u in _ROWS}
    a, b = rows[found], rows[declared]
    return a.si_unit == b.si_unit and a.factor == b.factor and a.offset == b.offset
