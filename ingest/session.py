"""Session folder (``session.yaml`` + raw files) -> Recording, protocol and input hashes.

Reads every sensor file named by the manifest, converts its columns to the channel SI units,
adds the manifest's sync offsets and checks the time stamps. The raw files are only read.
This module never imports ``models`` or ``calib`` (ingest sits below both).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Literal

import numpy as np

from ingest.csv_file import Table, read_table_columns
from ingest.errors import DataFormatError, ManifestError, TraceError
from ingest.hashing import InputFile, sha256_file
from ingest.manifest import (
    MANIFEST_NAME,
    PROTOCOL_KINDS,
    Manifest,
    ProtocolSpec,
    load_manifest,
    load_protocol_spec,
    protocol_forms,
)
from ingest.recording import Recording, Trace
from ingest.sensor_schema import VIDEO
from ingest.sensors import MAX_SESSION_TIME_S, SensorData, read_sensor
from ingest.sync import sync_offsets
from ingest.units import to_si
from ingest.video_sensor import read_video_sensor


def _frozen(values: np.ndarray) -> np.ndarray:
    array = np.array(values, dtype=np.float64)
    array.flags.writeable = False
    return array


@dataclass(frozen=True, kw_only=True)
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
        # load_session and the protocol readers build these from checked specs; a direct caller
        # that passes inconsistent data gets a TraceError (an IngestError) naming the source
        if self.kind not in PROTOCOL_KINDS:
            raise TraceError(
                f"{self.source}: protocol kind '{self.kind}': expected one of "
                f"{', '.join(PROTOCOL_KINDS)}"
            )
        if PROTOCOL_KINDS[self.kind] != self.unit:
            raise TraceError(
                f"{self.source}: protocol '{self.kind}': expected unit "
                f"'{PROTOCOL_KINDS[self.kind]}', found '{self.unit}'"
            )
        time, values = _frozen(self.time), _frozen(self.values)
        if time.ndim != 1 or time.shape != values.shape or time.size == 0:
            raise TraceError(
                f"{self.source}: protocol '{self.kind}': expected time and values "
                f"1-D of one length > 0, found shapes {time.shape} and "
                f"{values.shape}"
            )
        object.__setattr__(self, "time", time)
        object.__setattr__(self, "values", values)


@dataclass(frozen=True, kw_only=True)
class Session:
    """A loaded session: the manifest, the Recording in SI units, the protocol and the inputs.

    ``inputs`` lists the manifest first, then every raw file read, each once. ``sigmas`` maps
    a channel to its 1-sigma noise [channel unit] where the manifest gave one.
    ``protocol`` is the device input of the single form (steps, a file, or a recorded
    channel) and None for the multi-input form ``{inputs: {NAME: ...}}``; ``inputs_protocols``
    maps every input name to its data (the single form under the name of its kind).
    """

    folder: Path
    manifest_path: Path
    manifest: Manifest
    recording: Recording
    protocol: ProtocolData | None
    inputs: tuple[InputFile, ...]
    sigmas: Mapping[str, float]
    inputs_protocols: Mapping[str, ProtocolData] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "sigmas", MappingProxyType(dict(self.sigmas)))
        object.__setattr__(self, "inputs_protocols", MappingProxyType(dict(self.inputs_protocols)))


class _Hashes:
    """Collects the inputs in order of first use, hashing each file once.

    `start` hashes in a worker thread (hashlib releases the GIL), so a large raw file is hashed
    while its reader parses it; `add` waits for the digest.
    """

    def __init__(self, pool: ThreadPoolExecutor | None = None) -> None:
        self.files: dict[str, Future[str] | str] = {}
        self.pool = pool

    def start(self, path: Path) -> Callable[[], str]:
        key = str(path)
        if key not in self.files:
            self.files[key] = (
                self.pool.submit(sha256_file, path) if self.pool else sha256_file(path)
            )
        entry = self.files[key]
        return entry.result if isinstance(entry, Future) else lambda: entry

    def add(self, path: Path) -> str:
        return self.start(path)()

    def inputs(self) -> tuple[InputFile, ...]:
        return tuple(
            InputFile(path, sha.result() if isinstance(sha, Future) else sha)
            for path, sha in self.files.items()
        )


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
    read: dict[str, SensorData] = {}
    with ThreadPoolExecutor(max_workers=1) as pool:
        hashes = _Hashes(pool)
        hashes.add(manifest_path)
        for name, sensor in manifest.sensors.items():
            path = (folder / sensor.file).resolve()
            reader = read_video_sensor if sensor.format == VIDEO else read_sensor
            read[name] = reader(name, sensor, path, sha=hashes.start(path))
        hashes.pool = None  # protocol files are hashed in this thread
    step_inputs = {
        key: _protocol_data(spec, manifest_path, key, hashes=hashes)
        for key, spec in protocol_forms(manifest.protocol, "protocol")
        if spec.channel is None
    }
    offsets = sync_offsets(manifest, read, step_inputs)
    traces: dict[str, Trace] = {}
    sigmas: dict[str, float] = {}
    quality: dict[str, dict[str, int | float | str]] = {}
    for name, data in read.items():
        offset = offsets[name]
        traces.update({c: t.shifted(offset) if offset else t for c, t in data.traces.items()})
        sigmas.update(data.sigmas)
        quality.update(data.quality)
    recorded = traces  # a recorded input keeps its whole history, as a protocol does
    if manifest.window is not None:
        traces = {c: _windowed(t, manifest.window, manifest_path) for c, t in traces.items()}
    named = {}
    for key, spec in protocol_forms(manifest.protocol, "protocol"):
        data = step_inputs.get(key) or _recorded_input(
            spec.channel, recorded, manifest_path, key=key
        )
        named[key.rpartition(".")[2] if "inputs." in key else data.kind] = data
    protocol = None if manifest.protocol.inputs is not None else next(iter(named.values()))
    inputs = hashes.inputs()
    meta = {
        "device": manifest.device,
        "ambient_c": manifest.ambient_c,
        "geometry": copy.deepcopy(manifest.geometry),
        "description": manifest.description,
        "manifest": str(manifest_path),
        "inputs": [{"path": f.path, "sha256": f.sha256} for f in inputs],
        "quality": quality,
        "sync_s": offsets,
        **({"window_s": list(manifest.window)} if manifest.window is not None else {}),
        "starts": {n: d.raw.start.isoformat() for n, d in read.items() if d.raw.start is not None},
    }
    recording = Recording(manifest.session, traces, meta)
    return Session(
        folder=folder,
        manifest_path=manifest_path,
        manifest=manifest,
        recording=recording,
        protocol=protocol,
        inputs=inputs,
        sigmas=sigmas,
        inputs_protocols=named,
    )


def _windowed(trace: Trace, window: list[float], manifest_path: Path) -> Trace:
    """The samples of ``trace`` with t_start <= t <= t_end (session time, after sync)."""
    start, end = window
    inside = (trace.time >= start) & (trace.time <= end)
    n_inside = int(np.count_nonzero(inside))
    if n_inside == trace.time.size:
        return trace
    if n_inside < 2:
        raise ManifestError(
            manifest_path,
            "window",
            f"[{start:g}, {end:g}] s keeps {n_inside} samples of channel '{trace.channel}', "
            f"whose time runs {trace.time[0]:.6g}..{trace.time[-1]:.6g} s after sync; "
            "expected at least 2",
        )
    return Trace(
        channel=trace.channel,
        unit=trace.unit,
        time=_frozen(trace.time[inside]),
        values=_frozen(trace.values[inside]),
        provenance=trace.provenance,
        sigma=None if trace.sigma is None else _frozen(trace.sigma[inside]),
    )


def _recorded_input(
    channel: str, traces: Mapping[str, Trace], manifest_path: Path, *, key: str
) -> ProtocolData:
    """An input measured by a sensor (e.g. the temperature history of an isobaric test)."""
    trace = traces[channel]
    if channel not in PROTOCOL_KINDS:
        raise ManifestError(
            manifest_path,
            f"{key}.channel",
            f"a recorded input must be one of: {', '.join(PROTOCOL_KINDS)}",
        )
    source = f"{manifest_path}: {key}.channel ({trace.provenance.path}, {trace.provenance.locator})"
    return ProtocolData(
        kind=channel,
        unit=trace.unit,
        time=trace.time,
        values=trace.values,
        interpolation="linear",
        source=source,
    )


def load_protocol_inputs(path: str | Path) -> dict[str, ProtocolData]:
    """Read a standalone protocol YAML of either form: ``{NAME: data}`` for ``inputs:``, or
    ``{kind: data}`` for a single input.

    Raises
    ------
    ManifestError, DataFormatError
        As `load_protocol_file`.
    """
    yaml_path = Path(path).resolve()
    return protocol_inputs(load_protocol_spec(yaml_path), yaml_path)


def protocol_inputs(spec: ProtocolSpec, yaml_path: str | Path) -> dict[str, ProtocolData]:
    """The inputs of an already checked protocol spec with no recorded channel (files relative
    to ``yaml_path``), keyed as `load_protocol_inputs` keys them."""
    yaml_path = Path(yaml_path).resolve()
    hashes = _Hashes()
    out = {}
    for key, single in protocol_forms(spec):
        data = _protocol_data(single, yaml_path, key, hashes=hashes)
        out[key.rpartition(".")[2] if key else data.kind] = data
    return out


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
    if spec.inputs is not None:
        raise ManifestError(
            yaml_path, "inputs", "several inputs; read them with load_protocol_inputs"
        )
    return _protocol_data(spec, yaml_path, "", hashes=_Hashes())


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
    far = np.abs(time) > MAX_SESSION_TIME_S  # a fit would simulate every second up to it
    if np.any(far):
        i = int(np.argmax(far))
        raise DataFormatError(
            table.path,
            f"time reaches {float(time[i]):.6g} s; expected seconds since the start of the "
            f"session, at most {MAX_SESSION_TIME_S:g} s (116 days): another unit or a clock?",
            line=int(table.lines[i]),
            field=field,
        )


def _protocol_data(
    spec: ProtocolSpec, yaml_path: Path, key: str, *, hashes: _Hashes
) -> ProtocolData:
    """Turn a checked protocol spec into SI arrays; a file form is read and hashed."""
    si_unit = PROTOCOL_KINDS[spec.kind]
    prefix = f"{key}." if key else ""
    if spec.steps is not None:
        steps = np.array(spec.steps, dtype=np.float64)
        values = to_si(steps[:, 1], spec.unit, si_unit, what=f"{prefix}unit")
        source = f"{yaml_path}: {prefix}steps"
        return ProtocolData(
            kind=spec.kind,
            unit=si_unit,
            time=steps[:, 0],
            values=values,
            interpolation="hold",
            source=source,
        )
    path = (yaml_path.parent / spec.file).resolve()
    hashes.add(path)
    table = read_table_columns(
        path, [spec.time.column, spec.column], delimiter=spec.delimiter or ","
    )
    time = to_si(table[spec.time.column], spec.time.unit, "s", what=f"{prefix}time.unit")
    _check_time(time, table, spec.time.column)
    values = to_si(table[spec.column], spec.unit, si_unit, what=f"{prefix}unit")
    present = ~np.isnan(values)
    if np.any(np.isinf(values)):  # inf would reach the model as an input
        i = int(np.argmax(np.isinf(values)))
        raise DataFormatError(
            path,
            f"found {float(values[i])!r}; expected a finite number",
            line=int(table.lines[i]),
            field=spec.column,
        )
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
    return ProtocolData(
        kind=spec.kind,
        unit=si_unit,
        time=time[present],
        values=values[present],
        interpolation="linear",
        source=source,
    )
