"""MCAP files through ``mcap`` (+ ``mcap-ros2-support``): numeric fields of chosen topics.

A column is located as ``TOPIC:FIELD``, where FIELD is a dotted path into the decoded message
with ``[i]`` for array elements, e.g. ``/test_topic:int32_value`` or ``/imu:linear.x``.
JSON channels (``message_encoding: json``) and ROS 2 CDR channels (``cdr`` with a ``ros2msg``
schema) are decoded; chunked or not, compressed (zstd, lz4) or not, indexed or not: the
``mcap`` reader handles the layout. Each column keeps its topic's log times [s from ``start``],
where ``start`` is the earliest log time of the columns read (UTC). Images are left to vision.
"""

from __future__ import annotations

import datetime as dt
import json
import re
import struct
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from mcap.decoder import DecoderFactory as _DecoderFactory
from mcap.exceptions import DecoderNotFoundError, McapError
from mcap.reader import make_reader
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory

from ingest.errors import DataFormatError
from ingest.readers.base import RawFile, frozen, refuse_empty

SUPPORTED_ENCODINGS = ("json", "cdr")
_STEP = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


class JsonDecoderFactory(_DecoderFactory):
    """Decodes ``json`` channels (any schema encoding) with the standard library."""

    def decoder_for(
        self, message_encoding: str, schema: Schema | None
    ) -> Callable[[bytes], Any] | None:
        return json.loads if message_encoding == "json" else None


def split_locator(locator: str) -> tuple[str, str]:
    """``"/topic:a.b[0]"`` -> ``("/topic", "a.b[0]")``."""
    topic, sep, field = locator.rpartition(":")
    if not sep or not topic or not field:
        raise ValueError(f"expected TOPIC:FIELD, found '{locator}'")
    return topic, field


def field_value(message: Any, field: str) -> Any:
    """Follow a dotted ``field`` path (``a.b[2].c``) into a decoded message."""
    value = message
    for name, index in _STEP.findall(field):
        if name:
            value = value[name] if isinstance(value, dict) else getattr(value, name)
        else:
            value = value[int(index)]
    return value


def read_mcap(path: str | Path, columns: Sequence[str]) -> RawFile:
    """Read ``TOPIC:FIELD`` columns from an MCAP file.

    Raises
    ------
    DataFormatError
        Naming the file and column: corrupt or truncated file, unknown topic, message
        encoding other than json or cdr, missing or non-numeric field.
    """
    path_text = str(path)
    refuse_empty(path_text, "an MCAP file (magic bytes, header, records)")
    wanted: dict[str, list[tuple[str, str]]] = {}
    for locator in columns:
        try:
            topic, field = split_locator(locator)
        except ValueError as error:
            raise DataFormatError(path_text, str(error), field=locator) from None
        wanted.setdefault(topic, []).append((locator, field))
    stamps: dict[str, list[int]] = {c: [] for c in columns}
    samples: dict[str, list[float]] = {c: [] for c in columns}
    try:
        with open(path, "rb") as stream:
            reader = make_reader(
                stream, decoder_factories=[JsonDecoderFactory(), Ros2DecoderFactory()]
            )
            _check_topics(reader, wanted, path_text)
            for _, channel, message, decoded in reader.iter_decoded_messages(topics=list(wanted)):
                for locator, field in wanted[channel.topic]:
                    samples[locator].append(_number(decoded, field, path_text, locator=locator))
                    stamps[locator].append(message.log_time)
    except DataFormatError:
        raise
    except DecoderNotFoundError as error:
        raise DataFormatError(
            path_text,
            f"cannot decode: {str(error).split(', schema')[0]}; expected one of: "
            f"{', '.join(SUPPORTED_ENCODINGS)}",
        ) from None
    except (McapError, struct.error, EOFError, ValueError) as error:
        reason = str(error) or type(error).__name__  # some carry no message
        raise DataFormatError(path_text, f"not a readable MCAP file: {reason}") from None
    return _raw(path_text, columns, stamps, samples=samples)


def _check_topics(reader: Any, wanted: dict, path: str) -> None:
    summary = reader.get_summary()
    if summary is None:
        return  # an unindexed file: topics are checked after reading
    topics = {c.topic: c for c in summary.channels.values()}
    for topic, fields in wanted.items():
        if topic not in topics:
            raise DataFormatError(
                path, f"no such topic; topics: {', '.join(sorted(topics))}", field=fields[0][0]
            )
        encoding = topics[topic].message_encoding
        if encoding not in SUPPORTED_ENCODINGS:
            raise DataFormatError(
                path,
                f"topic '{topic}' has message encoding '{encoding}'; expected one of: "
                f"{', '.join(SUPPORTED_ENCODINGS)}",
                field=fields[0][0],
            )


def _number(decoded: Any, field: str, path: str, *, locator: str) -> float:
    try:
        value = field_value(decoded, field)
    except (AttributeError, KeyError, IndexError, TypeError):
        raise DataFormatError(path, "message has no such field", field=locator) from None
    if value is None:
        return float("nan")  # JSON null: a missing sample
    if isinstance(value, bool | int | float):
        return float(value)
    raise DataFormatError(
        path, f"expected a numeric field, found {type(value).__name__}", field=locator
    )


def _raw(path: str, columns: Sequence[str], stamps: dict, *, samples: dict) -> RawFile:
    empty = [c for c in columns if not stamps[c]]
    if empty:
        raise DataFormatError(path, "topic has no messages", field=empty[0])
    t0 = min(min(stamps[c]) for c in columns)
    values = {c: frozen(samples[c]) for c in columns}
    # Subtract in integer nanoseconds first: float64 keeps ~0.3 us of a 1.6e18 ns epoch time.
    times = {c: frozen((np.array(stamps[c], dtype=np.int64) - t0) / 1e9) for c in columns}
    start = dt.datetime.fromtimestamp(t0 // 1_000_000_000, tz=dt.UTC).replace(
        microsecond=(t0 % 1_000_000_000) // 1000
    )
    return RawFile(
        path=path,
        columns=values,
        lines=None,
        units={},
        times=times,
        start=start,
        meta={"t0_ns": t0},
    )
