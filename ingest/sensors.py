"""One manifest sensor -> Traces in SI units: time base, unit check, calibration, bridge, tare.

Numerics on the arrays a reader returned (`ingest.readers`); the file is read once.
"""

from __future__ import annotations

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
from ingest.sensor_schema import DATETIME
from ingest.tare import tare_at_extreme, tare_window
from ingest.units import conversion_problem, same_quantity_and_scale, to_si, to_si_difference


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
        **calibration_note(spec, channel, raw.column(spec.column)),
    }
    if n_missing:
        time, values = time[~missing], values[~missing]
        time.flags.writeable = values.flags.writeable = False  # new, held by this Trace only
    where = "variable" if spec.variable is not None else "column"
    locator = f"{where} '{spec.column}'"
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
    """Times must be finite and strictly increasing; the error names the file line."""
    if is_valid_time(time):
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
            raw.path, f"tare of '{channel}': {error}", field=spec.column
        ) from None
