"""Session folder (``session.yaml`` + raw files) -> Recording, protocol and input hashes.

Reads every sensor file named by the manifest, converts its columns to the channel SI units,
adds the manifest's sync offsets and checks the time stamps. The raw files are only read.
This module never imports ``models`` or ``calib`` (ingest sits below both).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Literal

import numpy as np

from ingest.channels import CHANNELS
from ingest.csv_file import Table, read_table_columns
from ingest.errors import DataFormatError, ManifestError
from ingest.hashing import sha256_file
from ingest.manifest import (
    PROTOCOL_KINDS,
    Manifest,
    ProtocolSpec,
    Sensor,
    load_manifest,
    load_protocol_spec,
)
from ingest.recording import Provenance, Recording, Trace
from ingest.units import to_si, to_si_difference

MANIFEST_NAME = "session.yaml"


@dataclass(frozen=True)
class InputFile:
    """One file a result depends on: its resolved absolute path and SHA-256."""

    path: str
    sha256: str


def _frozen(values: np.ndarray) -> np.ndarray:
    array = np.array(values, dtype=np.float64)
    array.flags.writeable = False
    return array


@dataclass(frozen=True)
class ProtocolData:
    """The device input as arrays in SI units.

    Parameters
    ----------
    kind : one of ``ingest.manifest.PROTOCOL_KINDS`` (current, voltage, duty, ...).
    unit : the SI unit of ``kind`` (``"A"`` for current).
    time : break points or sample times [s], strictly increasing.
    values : value at each time, in ``unit``.
    interpolation : ``"hold"`` for steps (each value holds until the next time), ``"linear"``
        for a sampled file.
    source : where it came from, e.g. ``"/abs/session.yaml: protocol.steps"``.
    """

    kind: str
    unit: str
    time: np.ndarray
    values: np.ndarray
    interpolation: Literal["hold", "linear"]
    source: str

    def __post_init__(self) -> None:
        if PROTOCOL_KINDS.get(self.kind) != self.unit:
            raise ValueError(
                f"protocol '{self.kind}': unit must be "
                f"'{PROTOCOL_KINDS.get(self.kind)}', found '{self.unit}'"
            )
        time, values = _frozen(self.time), _frozen(self.values)
        if time.ndim != 1 or time.shape != values.shape or time.size == 0:
            raise ValueError(f"protocol '{self.kind}': time and values must be 1-D, equal length")
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "values", values)


@dataclass(frozen=True)
class Session:
    """A loaded session: the manifest, the Recording in SI units, the protocol and the inputs.

    ``inputs`` lists the manifest first, then every raw file read, each once. ``sigmas`` maps
    a channel to its 1-sigma noise [channel unit] where the manifest gave one.
    """

    folder: Path
    manifest_path: Path
    manifest: Manifest
    recording: Recording
    protocol: ProtocolData
    inputs: tuple[InputFile, ...]
    sigmas: Mapping[str, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "sigmas", MappingProxyType(dict(self.sigmas)))


class _Hashes:
    """Collects the inputs in order of first use, hashing each file once."""

    def __init__(self) -> None:
        self.files: dict[str, str] = {}

    def add(self, path: Path) -> str:
        key = str(path)
        if key not in self.files:
            self.files[key] = sha256_file(path)
        return self.files[key]

    def inputs(self) -> tuple[InputFile, ...]:
        return tuple(InputFile(path, sha) for path, sha in self.files.items())


def load_session(folder_or_manifest: str | Path) -> Session:
    """Load a session from its folder (holding ``session.yaml``) or from the manifest's path.

    Raises
    ------
    ManifestError
        If the manifest is missing or invalid (names the file and the dotted key).
    DataFormatError
        If a raw file cannot be read as declared (names the file, and the line where known).
    """
    manifest_path = _manifest_path(Path(folder_or_manifest))
    manifest = load_manifest(manifest_path)
    folder = manifest_path.parent
    hashes = _Hashes()
    hashes.add(manifest_path)
    traces: dict[str, Trace] = {}
    sigmas: dict[str, float] = {}
    for name, sensor in manifest.sensors.items():
        offset = manifest.sync.get(name, 0.0)
        sensor_traces, sensor_sigmas = _read_sensor(name, sensor, folder, offset, hashes)
        traces.update(sensor_traces)
        sigmas.update(sensor_sigmas)
    protocol = _protocol_data(manifest.protocol, manifest_path, "protocol", hashes)
    inputs = hashes.inputs()
    meta = {
        "device": manifest.device,
        "ambient_c": manifest.ambient_c,
        "geometry": copy.deepcopy(manifest.geometry),
        "description": manifest.description,
        "manifest": str(manifest_path),
        "inputs": [{"path": f.path, "sha256": f.sha256} for f in inputs],
    }
    recording = Recording(manifest.session, traces, meta)
    return Session(folder, manifest_path, manifest, recording, protocol, inputs, sigmas)


def load_protocol_file(path: str | Path) -> ProtocolData:
    """Read a standalone protocol YAML (steps or a file column; files relative to the YAML).

    Raises
    ------
    ManifestError
        If the YAML is invalid (names the YAML file and the key).
    DataFormatError
        If the protocol's data file cannot be read (names that file and the line).
    """
    yaml_path = Path(path).resolve()
    spec = load_protocol_spec(yaml_path)
    return _protocol_data(spec, yaml_path, "", _Hashes())


def _manifest_path(path: Path) -> Path:
    """The manifest of a folder, or the given YAML file, as a resolved absolute path."""
    path = path.resolve()
    if path.is_dir():
        candidate = path / MANIFEST_NAME
        if not candidate.is_file():
            raise ManifestError(path, None, f"no {MANIFEST_NAME} in this folder")
        return candidate
    if not path.is_file():
        raise ManifestError(path, None, "session folder or manifest not found")
    return path


def _read_sensor(
    name: str, sensor: Sensor, folder: Path, sync_s: float, hashes: _Hashes
) -> tuple[dict[str, Trace], dict[str, float]]:
    """Read one sensor file and return its Traces and channel sigmas, in SI units."""
    path = (folder / sensor.file).resolve()
    sha = hashes.add(path)
    columns = [spec.column for spec in sensor.channels.values()]
    if sensor.time.column is not None:
        columns.insert(0, sensor.time.column)
    table = read_table_columns(
        path,
        columns,
        delimiter=sensor.delimiter,
        decimal=sensor.decimal,
        header_rows=sensor.header_rows,
        units_row=sensor.units_row,
        encoding=sensor.encoding,
        na_values=sensor.na_values,
        comment=sensor.comment,
    )
    time = _sensor_time(name, sensor, table) + sync_s
    _check_time(time, table, sensor.time.column or f"rate {sensor.time.rate_hz} Hz")
    traces: dict[str, Trace] = {}
    sigmas: dict[str, float] = {}
    for channel, spec in sensor.channels.items():
        what = f"sensors.{name}.channels.{channel}"
        si_unit = CHANNELS[channel].unit
        raw = table[spec.column]
        if spec.scale is not None:
            # The sensor's calibration goes straight to SI: value = scale * raw + offset.
            values = spec.scale * raw + (spec.offset or 0.0)
        else:
            values = to_si(raw, spec.unit, si_unit, what=what)
        if spec.sigma is not None:
            sigmas[channel] = (
                abs(spec.scale) * spec.sigma
                if spec.scale is not None
                else float(to_si_difference(spec.sigma, spec.unit, si_unit, what=what))
            )
        present = ~np.isnan(values)  # missing tokens: the sample is dropped, not filled
        if np.count_nonzero(present) < 2:
            raise DataFormatError(
                path,
                f"expected at least 2 values for channel '{channel}', found "
                f"{np.count_nonzero(present)}",
                field=spec.column,
            )
        provenance = Provenance(str(path), sha, f"column '{spec.column}'")
        traces[channel] = Trace(channel, si_unit, time[present], values[present], provenance)
    return traces, sigmas


def _sensor_time(name: str, sensor: Sensor, table: Table) -> np.ndarray:
    """Time of every row [s]: the time column converted, or row index / rate."""
    if sensor.time.rate_hz is not None:
        return np.arange(len(table), dtype=np.float64) / sensor.time.rate_hz
    return to_si(table[sensor.time.column], sensor.time.unit, "s", what=f"sensors.{name}.time")


def _check_time(time: np.ndarray, table: Table, field: str) -> None:
    """Times must be finite and strictly increasing; the error names the file line."""
    bad = ~np.isfinite(time)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise DataFormatError(
            table.path,
            "time is missing or not finite; expected a number",
            line=int(table.lines[i]),
            field=field,
        )
    steps = np.diff(time)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        raise DataFormatError(
            table.path,
            f"time must be strictly increasing; found {float(time[i])!r} s after "
            f"{float(time[i - 1])!r} s "
            f"(line {int(table.lines[i - 1])})",
            line=int(table.lines[i]),
            field=field,
        )


def _protocol_data(spec: ProtocolSpec, yaml_path: Path, key: str, hashes: _Hashes) -> ProtocolData:
    """Turn a checked protocol spec into SI arrays; a file form is read and hashed."""
    si_unit = PROTOCOL_KINDS[spec.kind]
    prefix = f"{key}." if key else ""
    if spec.steps is not None:
        steps = np.array(spec.steps, dtype=np.float64)
        values = to_si(steps[:, 1], spec.unit, si_unit, what=f"{prefix}unit")
        source = f"{yaml_path}: {prefix}steps"
        return ProtocolData(spec.kind, si_unit, steps[:, 0], values, "hold", source)
    path = (yaml_path.parent / spec.file).resolve()
    hashes.add(path)
    table = read_table_columns(
        path, [spec.time.column, spec.column], delimiter=spec.delimiter or ","
    )
    time = to_si(table[spec.time.column], spec.time.unit, "s", what=f"{prefix}time.unit")
    _check_time(time, table, spec.time.column)
    values = to_si(table[spec.column], spec.unit, si_unit, what=f"{prefix}unit")
    present = ~np.isnan(values)
    if np.count_nonzero(present) < 2:
        raise DataFormatError(path, "expected at least 2 protocol values", field=spec.column)
    if spec.kind == "duty" and np.any((values[present] < 0.0) | (values[present] > 1.0)):
        i = int(np.argmax((values < 0.0) | (values > 1.0)))
        raise DataFormatError(
            path,
            f"duty must be within 0..1, found {float(values[i])!r}",
            line=int(table.lines[i]),
            field=spec.column,
        )
    source = f"{path}: column '{spec.column}'"
    return ProtocolData(spec.kind, si_unit, time[present], values[present], "linear", source)
