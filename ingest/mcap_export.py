"""Write a Recording to MCAP (JSON channels, one topic per channel) and read it back losslessly.

Each Trace becomes the topic ``/smacal/<channel>`` with a JSON-schema channel (schema
``smacal.Sample``) whose messages are ``{"t": seconds, "value": v}`` (plus ``"sigma"`` when the
Trace has one); ``log_time`` is ``start_ns + round(t * 1e9)`` so Foxglove/Lichtblick and
PlotJuggler plot it on a time axis, while ``t`` keeps the exact float64 time (JSON floats
round-trip exactly in Python). NaN is written as ``null``. The channel metadata holds the unit
and provenance.

Each input of the protocol (the session's ``inputs_protocols``: steps, a protocol file or a
recorded channel) becomes the topic ``/smacal/protocol/<input>`` (schema
``smacal.ProtocolPoint``): one message ``{"t": seconds, "value": v}`` per break point or
sample, with channel metadata ``input``, ``kind``, ``unit``, ``interpolation`` (``hold``: each
value holds until the next point; ``linear``) and ``source``.

Metadata records hold the session id, the Recording's meta (JSON) and the raw files' hashes.
The file is written to a temporary name next to the target and renamed when complete, so no
half-written file is left.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from ingest.atomic_file import atomic_output
from ingest.errors import DataFormatError
from ingest.recording import Provenance, Recording, Trace

if TYPE_CHECKING:
    from ingest.session import ProtocolData

PROFILE = "smacal"
TOPIC_PREFIX = "/smacal/"
SESSION_METADATA = "smacal.session"
INPUTS_METADATA = "smacal.inputs"
PROTOCOL_PREFIX = "/smacal/protocol/"
SCHEMA_NAME = "smacal.Sample"
PROTOCOL_SCHEMA_NAME = "smacal.ProtocolPoint"
_TIME = {"type": "number", "description": "time since session start [s]"}
SAMPLE_SCHEMA = {
    "type": "object",
    "properties": {
        "t": _TIME,
        "value": {"type": ["number", "null"], "description": "the channel's unit"},
        "sigma": {"type": "number", "description": "1-sigma, the channel's unit (optional)"},
    },
    "required": ["t", "value"],
}
PROTOCOL_SCHEMA = {
    "type": "object",
    "properties": {
        "t": _TIME,
        "value": {"type": "number", "description": "the input's unit (channel metadata)"},
    },
    "required": ["t", "value"],
}


def _number(x: float) -> float | None:
    return None if math.isnan(x) else float(x)


def write_recording_mcap(
    recording: Recording,
    path: str | Path,
    *,
    start_ns: int = 0,
    protocol: Mapping[str, ProtocolData] | None = None,
) -> Path:
    """Write ``recording`` and the ``protocol`` inputs (name -> data) to ``path``
    (zstd-compressed, chunked, indexed); return the path.

    The target appears only once complete (temporary file, then ``os.replace``).
    """
    target = Path(path)
    with atomic_output(target, suffix=".part") as temporary, open(temporary, "wb") as stream:
        writer = Writer(stream, compression=CompressionType.ZSTD)
        writer.start(profile=PROFILE, library="smacal ingest.mcap_export")
        if recording.traces:
            schema = writer.register_schema(
                SCHEMA_NAME, "jsonschema", json.dumps(SAMPLE_SCHEMA).encode()
            )
            for trace in recording.traces.values():
                _write_trace(writer, schema, trace, start_ns=start_ns)
        if protocol:
            schema = writer.register_schema(
                PROTOCOL_SCHEMA_NAME, "jsonschema", json.dumps(PROTOCOL_SCHEMA).encode()
            )
            for name, data in protocol.items():
                _write_input(writer, schema, name, data, start_ns=start_ns)
        writer.add_metadata(
            SESSION_METADATA,
            {
                "session": recording.session,
                "meta_json": json.dumps(dict(recording.meta), default=_jsonable),
            },
        )
        inputs = recording.meta.get("inputs", [])
        writer.add_metadata(INPUTS_METADATA, {i["path"]: i["sha256"] for i in inputs})
        writer.finish()
    return target


def _write_trace(writer: Writer, schema_id: int, trace: Trace, *, start_ns: int) -> None:
    metadata = {"channel": trace.channel, "unit": trace.unit, **trace.provenance.to_dict()}
    channel_id = writer.register_channel(TOPIC_PREFIX + trace.channel, "json", schema_id, metadata)
    sigma = trace.sigma
    for i, (t, v) in enumerate(zip(trace.time.tolist(), trace.values.tolist(), strict=True)):
        sample = {"t": t, "value": _number(v)}
        if sigma is not None:
            sample["sigma"] = float(sigma[i])
        stamp = start_ns + round(t * 1e9)
        writer.add_message(channel_id, stamp, json.dumps(sample).encode(), stamp, sequence=i)


def _write_input(
    writer: Writer, schema_id: int, name: str, data: ProtocolData, *, start_ns: int
) -> None:
    metadata = {"input": name, "kind": data.kind, "unit": data.unit,
                "interpolation": data.interpolation, "source": data.source}  # fmt: skip
    channel_id = writer.register_channel(PROTOCOL_PREFIX + name, "json", schema_id, metadata)
    for i, (t, v) in enumerate(zip(data.time.tolist(), data.values.tolist(), strict=True)):
        stamp = start_ns + round(t * 1e9)
        payload = json.dumps({"t": t, "value": v}).encode()
        writer.add_message(channel_id, stamp, payload, stamp, sequence=i)


def _jsonable(value: object) -> object:
    if isinstance(value, np.ndarray | tuple):
        return list(value)
    if hasattr(value, "items"):
        return dict(value)
    raise TypeError(f"metadata value of type {type(value).__name__} is not JSON")


def read_recording_mcap(path: str | Path) -> Recording:
    """Read a Recording written by `write_recording_mcap`.

    Raises
    ------
    DataFormatError
        If the file is not a readable MCAP file or was not written by smacal.
    """
    path_text = str(path)
    try:
        with open(path, "rb") as stream:
            reader = make_reader(stream)
            if reader.get_header().profile != PROFILE:
                raise DataFormatError(
                    path_text,
                    f"MCAP profile is '{reader.get_header().profile}'"
                    f"; expected '{PROFILE}' (a file written by calib ingest)",
                )
            session_meta = next(
                (m.metadata for m in reader.iter_metadata() if m.name == SESSION_METADATA), None
            )
            channels, payloads = {}, {}
            # file order (no time-ordered merge of the chunks): each trace is sorted by time below
            for _, channel, message in reader.iter_messages(log_time_order=False):
                if channel.topic.startswith(PROTOCOL_PREFIX):
                    continue  # the inputs: read_protocol_mcap
                rows = payloads.get(channel.id)
                if rows is None:
                    rows = payloads[channel.id] = []
                    channels[channel.id] = channel
                rows.append(message.data)
            samples = {
                cid: (dict(channels[cid].metadata), json.loads(b"[" + b",".join(rows) + b"]"))
                for cid, rows in payloads.items()
            }  # one JSON parse per channel instead of one per message
    except DataFormatError:
        raise
    except (McapError, OSError, ValueError, EOFError) as error:
        raise DataFormatError(path_text, f"not a readable MCAP file: {error}") from None
    if session_meta is None:
        raise DataFormatError(path_text, f"no '{SESSION_METADATA}' metadata record")
    traces = {}
    for channel_meta, rows in samples.values():
        traces[channel_meta["channel"]] = _trace(channel_meta, rows)
    return Recording(session_meta["session"], traces, json.loads(session_meta["meta_json"]))


def _trace(meta: dict, rows: list[dict]) -> Trace:
    time = np.array([r["t"] for r in rows], dtype=np.float64)
    order = np.argsort(time, kind="stable")
    values = np.array([np.nan if r["value"] is None else r["value"] for r in rows])[order]
    sigma = np.array([r["sigma"] for r in rows])[order] if rows and "sigma" in rows[0] else None
    time = time[order]
    provenance = Provenance(meta["path"], meta["sha256"], meta["locator"])
    return Trace(
        channel=meta["channel"],
        unit=meta["unit"],
        time=time,
        values=values,
        provenance=provenance,
        sigma=sigma,
    )


def read_protocol_mcap(path: str | Path) -> dict[str, ProtocolData]:
    """The protocol inputs (name -> data) of a file written by `write_recording_mcap`.

    Raises
    ------
    DataFormatError
        If the file is not a readable MCAP file.
    """
    from ingest.session import ProtocolData

    points: dict[str, tuple[dict, list[bytes]]] = {}
    try:
        with open(path, "rb") as stream:
            reader = make_reader(stream)
            for _, channel, message in reader.iter_messages(log_time_order=False):
                if channel.topic.startswith(PROTOCOL_PREFIX):
                    entry = points.setdefault(channel.topic, (dict(channel.metadata), []))
                    entry[1].append(message.data)
    except (McapError, OSError, ValueError, EOFError) as error:
        raise DataFormatError(str(path), f"not a readable MCAP file: {error}") from None
    inputs = {}
    for meta, rows in points.values():
        samples = sorted(json.loads(b"[" + b",".join(rows) + b"]"), key=lambda r: r["t"])
        inputs[meta["input"]] = ProtocolData(
            kind=meta["kind"],
            unit=meta["unit"],
            time=np.array([r["t"] for r in samples], dtype=np.float64),
            values=np.array([r["value"] for r in samples], dtype=np.float64),
            interpolation=meta["interpolation"],
            source=meta["source"],
        )
    return inputs


def ingest_to_mcap(session: str | Path, out: str | Path) -> Path:
    """``calib ingest SESSION --out REC.mcap``: load the session and write its Recording and
    protocol inputs.

    Nothing is written when the session fails to load (the error is raised first), and a
    failed write leaves no file behind.

    Raises
    ------
    ManifestError, DataFormatError
        One line naming the file and the key or line, as `ingest.session.load_session`.
    """
    from ingest.session import load_session  # the session reads files; this module writes them

    loaded = load_session(session)
    return write_recording_mcap(loaded.recording, out, protocol=loaded.inputs_protocols)
