"""A ready-to-paste ``sensors:`` entry of session.yaml for one raw file, from what was found.

Pure text from plain values (no I/O): the guessed format and options, and per column its
locator and the unit the file states. A column becomes a channel of the channel table
(`ingest.channels`) by its unit's quantity (``N`` force, ``mm`` displacement, ``degC``
temperature, ``MPa`` stress, ...) or, when the file states no unit, by its name (``Load``,
``Temperature``, ``Strain``), with the unit then marked as assumed. Each channel is taken
once, by its first column; every other column is listed as a comment. A file without column
names gives ``position: N`` entries (1-based): the time from the first column when it
increases, and the other columns as commented templates, since nothing says what they hold.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ingest.channels import CHANNELS
from ingest.units import UNITS, normalize_unit

TIME_NAMES = ("t", "time", "zeit", "x_value", "start time", "t_s", "time_s", "timestamp")
# quantity (SI unit) -> channel, when the name says nothing more precise
CHANNEL_OF_QUANTITY = {
    "N": "force", "m": "displacement", "degC": "temperature", "Pa": "stress", "A": "current",
    "V": "voltage", "rad": "angle", "rad/s": "angular_velocity", "N*m": "torque",
    "1/m": "curvature", "1": "strain",
}  # fmt: skip
# words in a column name -> (channel, the unit assumed when the file states none)
CHANNEL_OF_WORD = (
    ("ambient", "ambient_temperature", "degC"),
    ("temp", "temperature", "degC"),
    ("load", "force", "N"),
    ("force", "force", "N"),
    ("kraft", "force", "N"),
    ("strain", "strain", "1"),
    ("dehnung", "strain", "1"),
    ("stress", "stress", "MPa"),
    ("current", "current", "A"),
    ("strom", "current", "A"),
    ("volt", "voltage", "V"),
    ("spannung", "voltage", "V"),
    ("duty", "duty", "1"),
    ("angle", "angle", "rad"),
    ("winkel", "angle", "rad"),
    ("torque", "torque", "N*m"),
    ("displacement", "displacement", "mm"),
    ("extension", "displacement", "mm"),
    ("crosshead", "displacement", "mm"),
    ("stroke", "displacement", "mm"),
)
ASSUMED = "unit not stated in the file: assumed"


COARSE_STAMPS = 0.1  # more repeated stamps than this fraction of rows: a coarse clock, not glitches


@dataclass(frozen=True, kw_only=True)
class ColumnFound:
    """One column as the file gives it: locator, the unit it states (or ""), value range."""

    locator: str
    unit: str
    rows: int
    minimum: float
    maximum: float
    increasing: bool
    repeats: int = 0  # rows equal to the row before, in a column that never goes back
    step: float = float("nan")  # the smallest increase between rows (the stamp's resolution)


@dataclass(frozen=True, kw_only=True)
class ColumnUse:
    """A column taken as a channel (or as the time), with its manifest unit."""

    column: ColumnFound
    channel: str
    unit: str
    assumed: bool


def column_found(locator: str, unit: str, values: np.ndarray) -> ColumnFound:
    """A column's summary: rows, finite range, and whether its finite values increase."""
    finite = values[np.isfinite(values)]
    steps = np.diff(finite)
    rising = steps[steps > 0]
    return ColumnFound(
        locator=locator,
        unit=unit,
        rows=int(values.size),
        minimum=float(finite.min()) if finite.size else float("nan"),
        maximum=float(finite.max()) if finite.size else float("nan"),
        increasing=bool(finite.size > 1 and np.all(steps > 0)),
        repeats=int(np.sum(steps == 0)) if rising.size and np.all(steps >= 0) else 0,
        step=float(rising.min()) if rising.size else float("nan"),
    )


def quantity(unit: str) -> str | None:
    """The SI unit a file's unit text converts to (``"(mm)"`` -> ``"m"``), or None."""
    symbol = normalize_unit(unit) if unit else None
    return next((si for (s, si) in UNITS if s == symbol), None) if symbol else None


def guess_channel(name: str, unit: str) -> tuple[str, str, bool] | None:
    """(channel, manifest unit, unit assumed) of a column, or None when nothing says."""
    lowered = name.lower()
    si = quantity(unit)
    if si is not None:
        symbol = normalize_unit(unit)
        for word, channel, _ in CHANNEL_OF_WORD:
            if word in lowered and _si_of(channel) == si:
                return channel, symbol, False
        if si == "1" and symbol != "%" and "strain" not in lowered:
            return None  # a ratio without a name saying strain: could be a duty, a fraction
        channel = CHANNEL_OF_QUANTITY.get(si)
        return (channel, symbol, False) if channel else None
    for word, channel, assumed_unit in CHANNEL_OF_WORD:
        if word in lowered:
            return channel, assumed_unit, True
    return None


def _si_of(channel: str) -> str:
    return CHANNELS[channel].unit


def guess_time(columns: Sequence[ColumnFound], *, positional: bool) -> ColumnUse | None:
    """The time column: by name or a time unit; without names, an increasing first column."""
    for c in columns:
        si = quantity(c.unit)
        bare = c.locator.lower().split("(")[0].strip()
        if si == "s" or (si is None and bare in TIME_NAMES):
            if si == "s":
                return ColumnUse(
                    column=c, channel="time", unit=normalize_unit(c.unit), assumed=False
                )
            return ColumnUse(column=c, channel="time", unit="s", assumed=True)
    if positional and columns and columns[0].increasing:
        return ColumnUse(column=columns[0], channel="time", unit="s", assumed=True)
    return None


def sensors_block(
    *,
    sensor: str,
    file: str,
    fmt: str,
    options: dict[str, object],
    columns: Sequence[ColumnFound],
    positional: bool,
    own_time: bool,
) -> str:
    """The ``sensors:`` YAML text. ``own_time``: the format carries its time (tdms, mcap)."""
    key = "position" if positional else "column"
    lines = ["sensors:", f"  {sensor}:", f"    file: {yaml_scalar(file)}", f"    format: {fmt}"]
    lines += [f"    {name}: {yaml_scalar(value)}" for name, value in options.items()]
    time = None if own_time else guess_time(columns, positional=positional)
    if not own_time:
        if time is None:
            lines.append("    # no time column found: give time: {column: NAME, unit: s}"
                         " or time: {rate_hz: RATE}")  # fmt: skip
        else:
            note = f"  # {ASSUMED} s" if time.assumed else ""
            spread, repeats = "", time.column.repeats
            if repeats > COARSE_STAMPS * time.column.rows:  # the stamps are coarser than the rate
                spread = f", resolution: {time.column.step:.6g}"
                note += (
                    f"  # {repeats} rows share their time stamp with the row before: resolution"
                    " spreads them over the stamp's step"
                )
            elif repeats:  # a few repeated rows: a logger's glitch
                lines.append(
                    f"    duplicates: first  # {repeats} rows repeat the time stamp before them: "
                    "first keeps the first of each (drop: only rows repeated whole)"
                )
            lines.append(
                f"    time: {{{key}: {yaml_scalar(_locator(time.column, positional))}, "
                f"unit: {yaml_scalar(time.unit)}{spread}}}{note}"
            )
            if not time.column.increasing and not repeats:
                lines.append("    # this time does not increase everywhere (see the time stamps"
                             " above): the session will not load as it is")  # fmt: skip
    taken: dict[str, str] = {}
    live, comments = [], []
    for c in columns:
        if time is not None and c is time.column:
            continue
        where = f"{key}: {yaml_scalar(_locator(c, positional))}"
        span = f"{c.minimum:.6g} .. {c.maximum:.6g}"
        if not np.isfinite(c.minimum):
            comments.append(f"      # {key} {yaml_scalar(_locator(c, positional))}: no values")
            continue
        found = None if positional else guess_channel(c.locator, c.unit)
        if found is None:
            stated = f" [{c.unit}]" if c.unit else ""
            comments.append(f"      # CHANNEL: {{{where}, unit: UNIT}}  # {span}{stated}")
            continue
        channel, unit, assumed = found
        if channel in taken:
            comments.append(
                f"      # {channel}: {{{where}, unit: {yaml_scalar(unit)}}}  # {span}; "
                f"{channel} is taken by {taken[channel]}"
            )
            continue
        taken[channel] = _locator(c, positional)
        note = f"  # {ASSUMED} {unit}" if assumed else ""
        live.append(f"      {channel}: {{{where}, unit: {yaml_scalar(unit)}}}{note}")
    lines.append(
        "    channels:"
        if live
        else "    # channels:  (give each its channel, as calib models "
        "names them, and unit, then uncomment)"
    )
    lines += live + comments
    return "\n".join(lines)


def _locator(column: ColumnFound, positional: bool) -> str | int:
    return int(column.locator) if positional else column.locator


def yaml_scalar(value: object) -> str:
    """A YAML flow scalar: numbers and booleans bare, text double-quoted when it needs it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    text = str(value)
    plain = text.replace("_", "").replace("-", "").replace(".", "").replace("/", "")
    if plain.isalnum() and text.isascii() and not _looks_special(text):
        return text
    return json.dumps(text, ensure_ascii=False)


def _looks_special(text: str) -> bool:
    """Plain text YAML 1.2 would read as something else (a number, a boolean, null)."""
    lowered = text.lower()
    if lowered in ("true", "false", "null", "yes", "no", "on", "off", "~"):
        return True
    try:
        float(text)
    except ValueError:
        return False
    return True
