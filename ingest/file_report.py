"""``calib inspect FILE`` of one raw file: what was found in it and its ``sensors:`` entry.

The format and reading options are guessed (`ingest.file_sniffing`), every numeric column is
read with the format's own reader, and the report lists each column with its unit, rows and
range, the time column's span and rate, and a ``sensors:`` block for session.yaml
(`ingest.manifest_snippet`) that reads the file as the report did. Only reads.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ingest.errors import DataFormatError, IngestError
from ingest.file_sniffing import FileGuess, read_guessed, sniff_file
from ingest.manifest_snippet import (
    ColumnFound,
    column_found,
    guess_time,
    sensors_block,
    yaml_scalar,
)
from ingest.readers.base import RawFile
from ingest.timestamps import check_timestamps
from ingest.units import normalize_unit, to_si

SENSOR_NAMES = {
    "csv": "logger", "tsv": "logger", "graphtec-gl": "graphtec", "mts": "mts", "lvm": "labview",
    "fluke": "fluke", "xlsx": "workbook", "tdms": "daq", "mcap": "bag", "video": "camera",
}  # fmt: skip
"""The sensor's key in the printed block (any name will do; two sensors need two)."""
PASTE_NOTE = (
    "sensors: entry for session.yaml (check the channel names and units; "
    "calib models lists the channels a device uses):"
)


def file_report(path: Path, file_text: str) -> str:
    """The report of one raw file; ``file_text`` is the path as the block should name it.

    Raises
    ------
    DataFormatError
        If the file cannot be read, or no reader takes it (one line).
    """
    guess = sniff_file(path)
    if guess.format == "video":
        return _video_report(guess, file_text)
    raw, dropped = read_columns(guess)
    found = [
        column_found(name, raw.units.get(name, ""), np.asarray(raw.columns[name]))
        for name in guess.columns
        if name in raw.columns
    ]
    options = dict(guess.options)
    lines = [f"file {path}", f"format {guess.format} ({guess.reason})"]
    if guess.sheets:
        lines.append(f"sheets: {', '.join(guess.sheets)} (the first is read; sheet: NAME picks)")
    lines += ["", *column_table(found)]
    lines += [f"  (not read: {name}: {problem})" for name, problem in dropped]
    time = guess_time(found, positional=guess.positional)
    if time is not None:
        lines += [
            "",
            time_line(time.column, time.unit, np.asarray(raw.columns[time.column.locator])),
        ]
    lines += ["", PASTE_NOTE]
    lines.append(
        sensors_block(
            sensor=SENSOR_NAMES[guess.format],
            file=file_text,
            fmt=guess.format,
            options=options,
            columns=found,
            positional=guess.positional,
            own_time=False,
        )
    )
    return "\n".join(lines)


def read_columns(guess: FileGuess) -> tuple[RawFile, list[tuple[str, str]]]:
    """Every column of the guess that its reader reads as numbers, and those it refused.

    A column the reader refuses (text in it, a names-row cell over no data) is left out and
    the rest read again, naming the column and the reader's reason.
    """
    wanted = list(guess.columns)
    dropped: list[tuple[str, str]] = []
    while wanted:
        try:
            return read_guessed(guess, wanted), dropped
        except DataFormatError as error:
            if error.field not in wanted:
                raise
            wanted.remove(error.field)
            dropped.append((error.field, error.problem))
    raise DataFormatError(guess.path, f"no numeric column found ({guess.reason})")


def column_table(found: Sequence[ColumnFound]) -> list[str]:
    lines = [f"{'column':<32} {'unit':<8} {'rows':>8} {'min':>12} {'max':>12}"]
    lines += [
        f"{c.locator:<32} {c.unit or '-':<8} {c.rows:>8} {c.minimum:>12.6g} {c.maximum:>12.6g}"
        for c in found
    ]
    return lines


def time_line(column: ColumnFound, unit: str, values: np.ndarray) -> str:
    """The time column's span [s], median rate and time-stamp problems."""
    try:
        seconds = to_si(values, normalize_unit(unit) or unit, "s", what=column.locator)
    except IngestError:
        seconds = values
    report = check_timestamps(seconds)
    finite = seconds[np.isfinite(seconds)]
    problems = "ok" if report.ok else report.summary()
    return (
        f"time '{column.locator}' [{unit}]: {finite.min():.6g} .. {finite.max():.6g} s, "
        f"{report.rate_hz:.4g} Hz (median step), {report.n_samples} stamps, time stamps {problems}"
    )


def _video_report(guess: FileGuess, file_text: str) -> str:
    from vision.errors import VisionError
    from vision.video import probe_video

    try:
        info = probe_video(guess.path)
    except VisionError as error:
        raise DataFormatError(guess.path, str(error).split(": ", 1)[-1]) from None
    frames = "?" if info.frame_count is None else str(info.frame_count)
    return "\n".join(
        [
            f"file {guess.path}",
            f"format video ({guess.reason})",
            "",
            f"{info.width} x {info.height} px, {info.fps:.4g} frames/s (nominal), {frames} frames",
            "the angle channel is tracked from its markers (calib track VIDEO shows it)",
            "",
            PASTE_NOTE,
            "sensors:",
            f"  {SENSOR_NAMES['video']}:",
            f"    file: {yaml_scalar(file_text)}",
            "    format: video",
            "    markers: shapes  # or markers: aruco with dictionary: DICT_...",
        ]
    )


def tdms_block(path: Path, file_text: str) -> list[str]:
    """The ``sensors:`` entry of a TDMS file: its waveform channels as ``GROUP/CHANNEL``.

    Channels without waveform timing (``wf_increment``), and groups whose name holds a ``/``
    (which ``GROUP/CHANNEL`` cannot name), are listed as comments.
    """
    from nptdms import TdmsFile

    try:
        tdms = TdmsFile.read(path)
    except (ValueError, OSError, KeyError, EOFError) as error:
        raise DataFormatError(path, f"not a readable TDMS file: {error}") from None
    found, notes = [], []
    for group in tdms.groups():
        for channel in group.channels():
            locator = f"{group.name}/{channel.name}"
            if "/" in group.name:
                notes.append(f"      # {locator}: a group name with '/' cannot be named here")
                continue
            if "wf_increment" not in channel.properties:
                notes.append(f"      # {locator}: no waveform timing (wf_increment)")
                continue
            values = np.asarray(channel[:], dtype=np.float64)
            unit = str(channel.properties.get("unit_string", "") or "")
            found.append(column_found(locator, unit, values))
    block = sensors_block(sensor=SENSOR_NAMES["tdms"], file=file_text, fmt="tdms", options={},
                          columns=found, positional=False, own_time=True)  # fmt: skip
    return ["", PASTE_NOTE, block, *notes]


MCAP_FIELDS_SHOWN = 40  # numeric fields put in the block, at most (a wide message has hundreds)


def mcap_block(path: Path, file_text: str) -> list[str]:
    """The ``sensors:`` entry of an MCAP file: the numeric fields of its JSON and CDR topics
    (found in each topic's first message) as ``TOPIC:FIELD``."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory as Ros2DecoderFactory

    from ingest.readers.mcap_file import SUPPORTED_ENCODINGS, JsonDecoderFactory, read_mcap

    fields: list[str] = []
    try:
        with open(path, "rb") as stream:
            factories = [JsonDecoderFactory(), Ros2DecoderFactory()]
            reader = make_reader(stream, decoder_factories=factories)
            summary = reader.get_summary()
            for channel in summary.channels.values() if summary else []:
                if channel.message_encoding not in SUPPORTED_ENCODINGS:
                    continue
                first = next(iter(reader.iter_decoded_messages(topics=[channel.topic])), None)
                if first is not None:
                    fields += [f"{channel.topic}:{f}" for f in numeric_fields(first[3])]
    except Exception as error:  # the mcap package raises several unrelated types on bad bytes
        raise DataFormatError(path, f"cannot decode a message: {error}") from None
    fields = fields[:MCAP_FIELDS_SHOWN]
    if not fields:
        return ["", "no numeric field in a json or cdr topic: nothing for a sensors: entry"]
    raw = read_mcap(path, fields)
    found = [column_found(f, "", np.asarray(raw.columns[f])) for f in fields]
    block = sensors_block(sensor=SENSOR_NAMES["mcap"], file=file_text, fmt="mcap", options={},
                          columns=found, positional=False, own_time=True)  # fmt: skip
    return ["", PASTE_NOTE, block]


def numeric_fields(message: object, prefix: str = "", depth: int = 0) -> list[str]:
    """Dotted paths (``a.b[0]``) of the numbers in a decoded message; arrays by their first
    three elements."""
    if isinstance(message, bool | int | float):
        return [prefix] if prefix else []
    if depth > 4:
        return []
    if isinstance(message, dict):
        items = message.items()
    elif isinstance(message, list | tuple):
        return [
            f
            for i, v in enumerate(message[:3])
            for f in numeric_fields(v, f"{prefix}[{i}]", depth + 1)
        ]
    elif hasattr(message, "__slots__"):
        items = ((name, getattr(message, name)) for name in message.__slots__)
    else:
        return []
    return [
        f
        for name, value in items
        for f in numeric_fields(value, f"{prefix}.{name}" if prefix else str(name), depth + 1)
    ]
