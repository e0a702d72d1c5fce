"""One manifest sensor -> Traces in SI units: time base, unit check, calibration, bridge, tare.

Numerics on the arrays a reader returned (`ingest.readers`); the file is read once.
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ingest.bridge import bridge_to_strain, strain_to_curvature
from ingest.calibration import CalibrationCurve, fit_calibration_curve, linear_calibration
from ingest.channels import CHANNELS
from ingest.errors import DataFormatError
from ingest.manifest import ChannelSpec, Sensor
from ingest.readers import read_sensor_file
from ingest.readers.base import RawFile
from ingest.recording import Provenance, Trace, is_valid_time
from ingest.row_selection import keep_rows, n_rows, repeated_rows
from ingest.sensor_schema import DATETIME
from ingest.tare import tare_at_extreme, tare_window
from ingest.timestamps import spread_rounded
from ingest.units import conversion_problem, same_quantity_and_scale, to_si, to_si_difference

# no SMA lab session lasts 116 days; a larger time is another unit, a clock, or a corrupt row
MAX_SESSION_TIME_S = 1e7
EPOCH_2000_S, EPOCH_2100_S = 946_684_800.0, 4_102_444_800.0  # Unix times of 2000-01-01, 2100-01-01


@dataclass(frozen=True, kw_only=True)
class SensorData:
    """What one sensor gave: Traces (on the file's own time), sigmas, flags, the raw file."""

    traces: dict[str, Trace]
    sigmas: dict[str, float]
    quality: dict[str, dict[str, int | float | str]]
    raw: RawFile


def read_sensor(
    name: str, sensor: Sensor, path: Path, *, sha: str | Callable[[], str]
) -> SensorData:
    """Read one sensor file and convert its channels; NaN samples are dropped, and counted.

    Channels are converted one at a time, each released once its Trace holds a copy, so the
    peak memory stays near the raw columns plus the Traces. ``sha`` is the file's SHA-256, or
    a callable that waits for it (hashed in another thread while the file is parsed).
    """
    raw = read_sensor_file(path, sensor, sensor.locators)
    raw, rows = _chosen_rows(name, sensor, raw)
    times: dict[str, np.ndarray] = {}
    sigmas: dict[str, float] = {}
    shared_time = None  # a tabular file's time column is converted and checked once
    for channel, spec in sensor.channels.items():
        what = f"sensors.{name}.channels.{channel}"
        _check_file_unit(raw, spec, what)
        if shared_time is None or raw.times:
            shared_time = _time_of(name, sensor, raw, column=spec.locator, rows=rows)
        times[channel] = shared_time
        sigma = _sigma_si(spec, channel, what)
        if sigma is not None:
            sigmas[channel] = sigma
    sha = sha if isinstance(sha, str) else sha()
    traces, quality = {}, {}
    for channel, spec in sensor.channels.items():
        values = _si_values(name, sensor, channel, raw=raw)
        if spec.tare is not None:
            values = values - _tare_value(
                name, sensor, channel, times=times, values=values, raw=raw
            )
        traces[channel], quality[channel] = _trace(
            channel, spec, times[channel], values=values, raw=raw, sha=sha
        )
        if sensor.duplicates is not None:
            quality[channel]["duplicated rows dropped"] = rows.n_dropped
    return SensorData(traces=traces, sigmas=sigmas, quality=quality, raw=raw)


def _si_values(name: str, sensor: Sensor, channel: str, *, raw: RawFile) -> np.ndarray:
    spec = sensor.channels[channel]
    column = raw.column(spec.locator)
    values = _to_si(column, spec, channel, what=f"sensors.{name}.channels.{channel}")
    if values is not column:
        values.flags.writeable = False  # a new array only this channel holds: its Trace keeps it
    return values


def _trace(
    channel: str, spec: ChannelSpec, time: np.ndarray, *, values: np.ndarray, raw: RawFile, sha: str
) -> tuple[Trace, dict[str, int]]:
    """The Trace of one channel (missing samples dropped, not filled) and its quality counts."""
    infinite = np.isinf(values)
    if np.any(infinite):  # inf passes NaN checks and reaches the optimiser: say where it is
        i = int(np.argmax(infinite))
        raise DataFormatError(
            raw.path,
            f"found {float(values[i])!r}; expected a finite number (an empty cell marks a missing one)",
            line=raw.line_of(i),
            field=spec.column,
        )
    missing = np.isnan(values)
    n_missing = int(np.count_nonzero(missing))
    if values.size - n_missing < 2:
        raise DataFormatError(
            raw.path,
            f"expected at least 2 values for channel '{channel}', found {values.size - n_missing}",
            field=spec.locator,
        )
    flags = raw.flags.get(spec.locator)
    quality = {
        "missing": n_missing,
        "flagged": int(np.count_nonzero(flags)) if flags is not None else 0,
        **calibration_note(spec, channel, raw.column(spec.locator)),
    }
    if n_missing:
        time, values = time[~missing], values[~missing]
        time.flags.writeable = values.flags.writeable = False  # new, held by this Trace only
    if spec.variable is not None:
        locator = f"variable '{spec.locator}'"
    else:
        locator = spec.locator if spec.position is not None else f"column '{spec.locator}'"
    if "calibration" in quality:
        locator += f", calibration {quality['calibration']}"
    provenance = Provenance(raw.path, sha, locator)
    return Trace(
        channel=channel,
        unit=CHANNELS[channel].unit,
        time=time,
        values=values,
        provenance=provenance,
    ), quality


@dataclass(frozen=True, kw_only=True)
class _Rows:
    """The rows kept of a table, for messages: the 1-based data-row number (as ``rows:``
    counts) of each, and the repeats dropped. ``numbers`` None means rows 1, 2, ... (no array
    is made for a table read whole)."""

    numbers: np.ndarray | None = None
    n_dropped: int = 0

    def number(self, index: int) -> int:
        """The data-row number of kept row ``index`` (negative counts from the end)."""
        return int(self.numbers[index]) if self.numbers is not None else index + 1

    def last(self, n_kept: int) -> int:
        return self.number(-1) if self.numbers is not None else n_kept


def _chosen_rows(name: str, sensor: Sensor, raw: RawFile) -> tuple[RawFile, _Rows]:
    """The rows ``rows:`` keeps, without the repeats ``duplicates:`` removes."""
    if raw.times or (sensor.rows is None and sensor.duplicates is None):
        return raw, _Rows()
    total = n_rows(raw)
    numbers = np.arange(1, total + 1)
    if sensor.rows is not None:
        first, last = sensor.rows
        if last > total:
            raise DataFormatError(
                raw.path,
                f"sensors.{name}.rows is [{first}, {last}] but the file has {total} data rows",
            )
        raw, numbers = keep_rows(raw, slice(first - 1, last)), numbers[first - 1 : last]
    if sensor.duplicates is None:
        return raw, _Rows(numbers=numbers)
    compared = sensor.locators if sensor.duplicates == "drop" else [sensor.time.locator]
    repeats = repeated_rows([raw.columns[c] for c in compared])
    n_dropped = int(np.count_nonzero(repeats))
    if n_dropped:
        raw, numbers = keep_rows(raw, ~repeats), numbers[~repeats]
    return raw, _Rows(numbers=numbers, n_dropped=n_dropped)


def _time_of(name: str, sensor: Sensor, raw: RawFile, *, column: str, rows: _Rows) -> np.ndarray:
    """Time [s] of every row of ``column``: its own axis, the time column, or index / rate."""
    if sensor.time is None:
        return raw.times[column]
    if sensor.time.rate_hz is not None:
        return np.arange(raw.column(column).size, dtype=np.float64) / sensor.time.rate_hz
    locator = sensor.time.locator
    stamps = raw.column(locator)
    time = stamps
    if sensor.time.resolution is not None:
        try:
            time = spread_rounded(stamps, sensor.time.resolution)
        except ValueError as error:
            problem, row = error.args
            raise DataFormatError(
                raw.path,
                f"{problem} (sensors.{name}.time.resolution)",
                line=raw.line_of(row),
                field=locator,
            ) from None
    if sensor.time.unit not in ("s", DATETIME):  # a clock time was read as seconds already
        time = to_si(time, sensor.time.unit, "s", what=f"sensors.{name}.time")
    check_time(time, raw, locator, hints=_TimeHints(sensor=sensor, stamps=stamps, rows=rows))
    return time


@dataclass(frozen=True, kw_only=True)
class _TimeHints:
    """What a time error can suggest: the sensor's columns, its stamps as read and the rows
    kept (numbered as ``rows:`` counts)."""

    sensor: Sensor
    stamps: np.ndarray
    rows: _Rows

    def repeated(self, raw: RawFile, i: int) -> str:
        """Why stamp ``i`` equals stamp ``i - 1``, and the keys that read such a file."""
        differ = [
            c for c in self.sensor.locators if not repeated_rows([raw.columns[c][i - 1 : i + 1]])[1]
        ]
        if not differ:
            return "; the row repeats the one before it in every column read: give duplicates: drop"
        steps = np.diff(self.stamps[np.isfinite(self.stamps)])
        smallest = float(np.min(steps[steps > 0])) if np.any(steps > 0) else None
        found = f" (its smallest step is {smallest:.6g})" if smallest is not None else ""
        return (
            f"; the time stamp repeats with other values in field '{differ[0]}'. If the file "
            "rounds time more coarsely than it samples, the true times within a rounding step "
            "cannot be recovered: give time: {..., resolution: STEP} with the step in the "
            f"column's unit{found} to spread the samples evenly over each step; if the logger "
            "wrote a second row for one time, give duplicates: first"
        )

    def first_row_empty(self) -> str:
        """A first data row without a time: a units row or a lone value under the header."""
        if self.sensor.format == "xlsx":
            keys = "units_row: true, or skip it with skip_rows: N"
        else:
            keys = "units_row: true"
        return (
            "; if the row under the column names holds units or other values (an area), read "
            f"it with {keys}"
        )

    def backwards(self, i: int) -> str:
        """A time that goes back: a second test appended, to be read with ``rows:``."""
        rows = self.rows
        first, before, after = rows.number(0), rows.number(i - 1), rows.number(i)
        return (
            f"; the time goes back at data row {after}: if a second test was appended, read "
            f"one test at a time with rows: [{first}, {before}] (or rows: [{after}, "
            f"{rows.last(self.stamps.size)}] for the next)"
        )


def check_time(
    time: np.ndarray, raw: RawFile, field: str, *, hints: _TimeHints | None = None
) -> None:
    """Times must be finite, strictly increasing and of a lab session's scale; the error names
    the file line and, with ``hints``, the manifest key that reads such a file."""
    if is_valid_time(time):
        _check_time_scale(time, raw, field)
        return
    bad = ~np.isfinite(time)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise DataFormatError(
            raw.path,
            "time is missing or not finite; expected a number"
            + (hints.first_row_empty() if hints is not None and i == 0 else ""),
            line=raw.line_of(i),
            field=field,
        )
    steps = np.diff(time)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        previous = f" (line {raw.line_of(i - 1)})" if raw.lines is not None else ""
        hint = ""
        if hints is not None:
            hint = hints.repeated(raw, i) if time[i] == time[i - 1] else hints.backwards(i)
        raise DataFormatError(
            raw.path,
            f"time must be strictly increasing; found {float(time[i])!r} s after "
            f"{float(time[i - 1])!r} s{previous}{hint}",
            line=raw.line_of(i),
            field=field,
        )


def _check_time_scale(time: np.ndarray, raw: RawFile, field: str) -> None:
    """Refuse a time beyond MAX_SESSION_TIME_S: another unit, a clock, or one corrupt jump (a
    fit would simulate every second of it)."""
    far = np.abs(time) > MAX_SESSION_TIME_S
    if not np.any(far):
        return
    i = int(np.argmax(far))
    limit = f"at most {MAX_SESSION_TIME_S:g} s (116 days)"
    if i > 0:
        previous = f" (line {raw.line_of(i - 1)})" if raw.lines is not None else ""
        problem = (
            f"time jumps to {float(time[i]):.6g} s after {float(time[i - 1]):.6g} s{previous}; "
            f"expected seconds since the start of the session, {limit}: a corrupt row or a "
            "clock reset?"
        )
    else:
        problem = (
            f"time starts at {float(time[0]):.6g} s{_as_epoch(float(time[0]))}; expected seconds "
            f"since the start of the session, {limit}: a clock or epoch time, or another unit "
            "(time: {unit: ms} or {unit: ns})?"
        )
    raise DataFormatError(
        raw.path,
        problem,
        line=raw.line_of(i),
        field=field,
    )


def _as_epoch(value: float) -> str:
    """What VALUE reads as when it is a Unix time in s, ms, us or ns of 2000-2100, else ''."""
    for unit, per_s in (("s", 1.0), ("ms", 1e3), ("us", 1e6), ("ns", 1e9)):
        if EPOCH_2000_S <= value / per_s <= EPOCH_2100_S:
            when = dt.datetime.fromtimestamp(value / per_s, dt.UTC)
            return f" (as {unit} since 1970: {when:%Y-%m-%d %H:%M:%S} UTC)"
    return ""


def _check_file_unit(raw: RawFile, spec: ChannelSpec, what: str) -> None:
    found = raw.units.get(spec.locator)
    if found and not same_quantity_and_scale(found, spec.unit):
        raise DataFormatError(
            raw.path,
            f"the file gives unit '{found}' but {what}.unit is "
            f"'{spec.unit}'; expected them to agree",
            field=spec.locator,
        )


def _sigma_si(spec: ChannelSpec, channel: str, what: str) -> float | None:
    """The manifest's 1-sigma noise converted like the values (a difference: no offset)."""
    if spec.sigma is None:
        return None
    if spec.bridge is not None:
        return abs(float(_bridge(np.array([1.0]), spec, channel, what=what)[0])) * spec.sigma
    si_unit = CHANNELS[channel].unit
    if spec.calibration is not None or spec.scale is not None:
        sigma = abs(_calibration(spec).mean_slope) * spec.sigma
        unit = calibrated_unit(spec, channel)
        return float(to_si_difference(sigma, unit, si_unit, what=what))
    return float(to_si_difference(spec.sigma, spec.unit, si_unit, what=what))


def _calibration(spec: ChannelSpec) -> CalibrationCurve:
    """The manifest's ``scale``/``offset``, or the polynomial fitted to its known points."""
    if spec.calibration is not None:
        points = np.array(spec.calibration.points, dtype=np.float64)
        return fit_calibration_curve(points[:, 0], points[:, 1], degree=spec.calibration.degree)
    return linear_calibration(float(spec.scale), float(spec.offset or 0.0))


def calibrated_unit(spec: ChannelSpec, channel: str) -> str:
    """The unit a channel's scale, offset or calibration gives: the declared unit when it
    measures the channel's quantity (mm for a displacement), else the channel's SI unit (a
    force calibrated from volts or counts gives N)."""
    si_unit = CHANNELS[channel].unit
    return spec.unit if conversion_problem(spec.unit, si_unit) is None else si_unit


def calibration_note(spec: ChannelSpec, channel: str, raw: np.ndarray) -> dict[str, int | str]:
    """What a fit to known points says about itself, for the channel's quality record:
    degree, points, residual RMS (in the calibrated unit) and the raw readings beyond the
    points' range (extrapolated). Empty for a given scale or no calibration."""
    if spec.calibration is None:
        return {}
    curve = _calibration(spec)
    unit = calibrated_unit(spec, channel)
    low, high = curve.raw_range
    exact = " (exact: as many points as coefficients)" if curve.n_points == curve.degree + 1 else ""
    return {
        "calibration": f"degree {curve.degree} fit to {curve.n_points} points (raw {low:.6g} to "
        f"{high:.6g} {spec.unit}), residual RMS {curve.residual_rms:.4g} {unit}{exact}",
        "beyond calibration range": curve.count_outside(raw),
    }


def _bridge(raw: np.ndarray, spec: ChannelSpec, channel: str, *, what: str) -> np.ndarray:
    b = spec.bridge
    volts = raw * to_si(1.0, spec.unit, "V", what=what)
    strain = bridge_to_strain(
        volts, bridge=b.type, gauge_factor=b.gauge_factor, excitation_v=b.excitation_v, gain=b.gain
    )
    return strain_to_curvature(strain, b.distance_m) if channel == "curvature" else strain


def _to_si(raw: np.ndarray, spec: ChannelSpec, channel: str, *, what: str) -> np.ndarray:
    """Values in the channel's SI unit: bridge, calibration, or the unit table."""
    si_unit = CHANNELS[channel].unit
    if spec.bridge is not None:
        return _bridge(raw, spec, channel, what=what)
    if spec.scale is not None or spec.calibration is not None:
        # value = p(raw) in the unit of `calibrated_unit`, then to SI by the unit table
        values = _calibration(spec)(raw)
        unit = calibrated_unit(spec, channel)
        return values if unit == si_unit else to_si(values, unit, si_unit, what=what)
    if spec.unit == si_unit:
        return raw  # already SI: no copy (the Trace copies it once)
    return to_si(raw, spec.unit, si_unit, what=what)


def _tare_value(
    name: str, sensor: Sensor, channel: str, *, times: dict, values: np.ndarray, raw: RawFile
) -> float:
    """The reference value subtracted by the channel's ``tare`` (on the file's own time)."""
    spec = sensor.channels[channel]
    tare = spec.tare
    try:
        if tare.window is not None:
            start_s, end_s = tare.window
            return tare_window(times[channel], values, start_s=start_s, end_s=end_s)
        reference = _si_values(name, sensor, tare.of, raw=raw)
        return tare_at_extreme(
            times[channel], values, times[tare.of], ref_values=reference, which=tare.at
        )
    except ValueError as error:
        raise DataFormatError(
            raw.path, f"tare of '{channel}': {error}", field=spec.locator
        ) from None
