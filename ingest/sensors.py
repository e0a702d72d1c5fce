"""One manifest sensor -> Traces in SI units: time base, unit check, calibration, bridge, tare.

Numerics on the arrays a reader returned (`ingest.readers`); the file is read once.
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ingest.bridge import bridge_to_strain, fit_calibration, strain_to_curvature
from ingest.channels import CHANNELS
from ingest.errors import DataFormatError
from ingest.manifest import ChannelSpec, Sensor
from ingest.readers import read_sensor_file
from ingest.readers.base import RawFile
from ingest.recording import Provenance, Trace, is_valid_time
from ingest.sensor_schema import DATETIME
from ingest.tare import tare_at_extreme, tare_window
from ingest.units import same_quantity_and_scale, to_si, to_si_difference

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
    columns = [spec.column for spec in sensor.channels.values()]
    if sensor.time is not None and sensor.time.column is not None:
        columns.insert(0, sensor.time.column)
    raw = read_sensor_file(path, sensor, list(dict.fromkeys(columns)))
    times: dict[str, np.ndarray] = {}
    sigmas: dict[str, float] = {}
    shared_time = None  # a tabular file's time column is converted and checked once
    for channel, spec in sensor.channels.items():
        what = f"sensors.{name}.channels.{channel}"
        _check_file_unit(raw, spec, what)
        if shared_time is None or raw.times:
            shared_time = _time_of(name, sensor, raw, column=spec.column)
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
    return SensorData(traces=traces, sigmas=sigmas, quality=quality, raw=raw)


def _si_values(name: str, sensor: Sensor, channel: str, *, raw: RawFile) -> np.ndarray:
    spec = sensor.channels[channel]
    column = raw.column(spec.column)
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
            field=spec.column,
        )
    flags = raw.flags.get(spec.column)
    quality = {
        "missing": n_missing,
        "flagged": int(np.count_nonzero(flags)) if flags is not None else 0,
    }
    if n_missing:
        time, values = time[~missing], values[~missing]
        time.flags.writeable = values.flags.writeable = False  # new, held by this Trace only
    provenance = Provenance(raw.path, sha, f"column '{spec.column}'")
    return Trace(
        channel=channel,
        unit=CHANNELS[channel].unit,
        time=time,
        values=values,
        provenance=provenance,
    ), quality


def _time_of(name: str, sensor: Sensor, raw: RawFile, *, column: str) -> np.ndarray:
    """Time [s] of every row of ``column``: its own axis, the time column, or index / rate."""
    if sensor.time is None:
        return raw.times[column]
    if sensor.time.rate_hz is not None:
        return np.arange(raw.column(column).size, dtype=np.float64) / sensor.time.rate_hz
    time = raw.column(sensor.time.column)
    if sensor.time.unit not in ("s", DATETIME):  # a clock time was read as seconds already
        time = to_si(time, sensor.time.unit, "s", what=f"sensors.{name}.time")
    check_time(time, raw, sensor.time.column)
    return time


def check_time(time: np.ndarray, raw: RawFile, field: str) -> None:
    """Times must be finite, strictly increasing and of a lab session's scale; the error names
    the file line."""
    if is_valid_time(time):
        _check_time_scale(time, raw, field)
        return
    bad = ~np.isfinite(time)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise DataFormatError(
            raw.path,
            "time is missing or not finite; expected a number",
            line=raw.line_of(i),
            field=field,
        )
    steps = np.diff(time)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        previous = f" (line {raw.line_of(i - 1)})" if raw.lines is not None else ""
        repeated = (
            "; the time stamp repeats: if the file rounds time more coarsely than it samples, "
            "give time: {rate_hz: ...} instead"
            if time[i] == time[i - 1]
            else ""
        )
        raise DataFormatError(
            raw.path,
            f"time must be strictly increasing; found {float(time[i])!r} s after "
            f"{float(time[i - 1])!r} s{previous}{repeated}",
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
    found = raw.units.get(spec.column)
    if found and not same_quantity_and_scale(found, spec.unit):
        raise DataFormatError(
            raw.path,
            f"the file gives unit '{found}' but {what}.unit is "
            f"'{spec.unit}'; expected them to agree",
            field=spec.column,
        )


def _sigma_si(spec: ChannelSpec, channel: str, what: str) -> float | None:
    """The manifest's 1-sigma noise converted like the values (a difference: no offset)."""
    if spec.sigma is None:
        return None
    if spec.bridge is not None:
        return abs(float(_bridge(np.array([1.0]), spec, channel, what=what)[0])) * spec.sigma
    if spec.calibration is not None or spec.scale is not None:
        return abs(_calibration(spec)[0]) * spec.sigma
    return float(to_si_difference(spec.sigma, spec.unit, CHANNELS[channel].unit, what=what))


def _calibration(spec: ChannelSpec) -> tuple[float, float]:
    """``scale, offset`` of the manifest's scale, or fitted to its known-weight points."""
    if spec.calibration is not None:
        points = np.array(spec.calibration, dtype=np.float64)
        return fit_calibration(points[:, 0], points[:, 1])
    return float(spec.scale), float(spec.offset or 0.0)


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
        # The sensor's calibration goes straight to SI: value = scale * raw + offset.
        scale, offset = _calibration(spec)
        values = scale * raw
        values += offset  # in place: one new array, not two
        return values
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
            raw.path, f"tare of '{channel}': {error}", field=spec.column
        ) from None
