"""NI TDMS files through npTDMS: waveform time axes, DAQmx scaling, properties.

A column is located as ``GROUP/CHANNEL``. Each channel's time axis comes from its waveform
properties, ``wf_start_offset + i * wf_increment`` [s]; ``wf_start_time`` (absolute, UTC) is the
file's ``start`` unless it is LabVIEW's zero time (1904-01-01), which means "relative". Values
are scaled by npTDMS as the file's scaling properties say (DAQmx raw data, linear scales);
the unit is ``unit_string``.
"""

from __future__ import annotations

import datetime as dt
import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from nptdms import TdmsFile

from ingest.errors import DataFormatError
from ingest.readers.base import RawFile, frozen, refuse_empty

LABVIEW_EPOCH = np.datetime64("1904-01-01T00:00:00")
EXPECTED = "a TDMS file with groups of channels"


def read_tdms(path: str | Path, columns: Sequence[str]) -> RawFile:
    """Read the named ``GROUP/CHANNEL`` columns of a TDMS file, each with its own time axis.

    Raises
    ------
    DataFormatError
        Naming the file and column: not a TDMS file, unknown group or channel, no waveform
        timing, or channels whose start times differ.
    """
    path_text = str(path)
    refuse_empty(path_text, EXPECTED)
    reader_log = logging.getLogger("nptdms.reader")
    level = reader_log.level
    # npTDMS logs a warning before it raises on a bad header; the raised error says it all.
    reader_log.setLevel(logging.ERROR)
    try:
        tdms = TdmsFile.read(path)
    except (ValueError, OSError, KeyError, EOFError) as error:
        raise DataFormatError(path_text, f"not a readable TDMS file: {error}") from None
    finally:
        reader_log.setLevel(level)
    values, times, units = {}, {}, {}
    starts = set()
    for column in columns:
        channel = _channel(tdms, column, path_text)
        props = channel.properties
        if "wf_increment" not in props:
            raise DataFormatError(
                path_text, "channel has no wf_increment; expected waveform timing", field=column
            )
        data = np.asarray(channel[:], dtype=np.float64)
        values[column] = frozen(data)
        offset = float(props.get("wf_start_offset", 0.0))
        times[column] = frozen(offset + np.arange(data.size) * float(props["wf_increment"]))
        units[column] = str(props.get("unit_string", ""))
        start = props.get("wf_start_time")
        if start is not None and np.datetime64(start) != LABVIEW_EPOCH:
            starts.add(np.datetime64(start, "us"))
    if len(starts) > 1:
        raise DataFormatError(path_text, f"channels start at different times: {sorted(starts)}")
    start = starts.pop().astype(dt.datetime) if starts else None
    meta = {k: str(v) for k, v in tdms.properties.items()}
    return RawFile(
        path=path_text, columns=values, lines=None, units=units, times=times, start=start, meta=meta
    )


def _channel(tdms: TdmsFile, column: str, path: str):
    group_name, _, channel_name = column.partition("/")
    groups = {g.name: g for g in tdms.groups()}
    if not groups:
        raise DataFormatError(path, f"the file holds no groups; expected {EXPECTED}", field=column)
    if group_name not in groups or not channel_name:
        raise DataFormatError(
            path, f"expected GROUP/CHANNEL with a group of: {', '.join(groups)}", field=column
        )
    names = [c.name for c in groups[group_name].channels()]
    if channel_name not in names:
        raise DataFormatError(
            path,
            f"group '{group_name}' has no such channel; channels: {', '.join(names)}",
            field=column,
        )
    return groups[group_name][channel_name]
