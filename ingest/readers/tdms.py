"""NI TDMS files through npTDMS: waveform time axes, DAQmx scaling, properties.

A column is located as ``GROUP/CHANNEL``; a group or channel name may itself hold ``/`` (DAQmx
digital inputs are named ``"07/09/2012 06:58:23 PM - Digital Input - All Data"``): the text is
split where it gives a group and channel of the file, and a split that two ways would fit is
named by the pair ``(group, channel)`` instead (``column: {group, channel}``). Each channel's time axis comes from its waveform
properties, ``wf_start_offset + i * wf_increment`` [s]; ``wf_start_time`` (absolute, UTC) is the
file's ``start`` unless it is LabVIEW's zero time (1904-01-01), which means "relative". Values
are scaled by npTDMS as the file's scaling properties say (DAQmx raw data, linear scales);
the unit is ``unit_string``.
"""

from __future__ import annotations

import datetime as dt
import logging
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from nptdms import TdmsFile

from ingest.errors import DataFormatError
from ingest.readers.base import RawFile, frozen, refuse_empty

LABVIEW_EPOCH = np.datetime64("1904-01-01T00:00:00")
EXPECTED = "a TDMS file with groups of channels"


def read_tdms(
    path: str | Path,
    columns: Sequence[str],
    *,
    channels: Mapping[str, tuple[str, str]] | None = None,
) -> RawFile:
    """Read the named ``GROUP/CHANNEL`` columns of a TDMS file, each with its own time axis.

    ``channels`` maps a column to its ``(group, channel)`` pair where the caller named it so;
    the other columns are split at the ``/`` that names a group and channel of the file.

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
        pair = (channels or {}).get(column)
        if pair is None:
            channel = _channel(tdms, column, path_text)
        else:
            channel = _pair(tdms, pair, column, path_text)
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
    """The channel ``GROUP/CHANNEL`` names, split at whichever ``/`` gives one of the file."""
    groups = {g.name: g for g in tdms.groups()}
    if not groups:
        raise DataFormatError(path, f"the file holds no groups; expected {EXPECTED}", field=column)
    splits = [
        (column[:i], column[i + 1 :]) for i, mark in enumerate(column) if mark == "/"
    ]  # every way to read the text as GROUP/CHANNEL
    known = [(g, c) for g, c in splits if g in groups and c]
    found = [(g, c) for g, c in known if c in {ch.name for ch in groups[g].channels()}]
    if len(found) > 1:
        ways = " or ".join(f"{{group: '{g}', channel: '{c}'}}" for g, c in found)
        raise DataFormatError(
            path, f"names more than one channel; give column: {ways}", field=column
        )
    if found:
        return groups[found[0][0]][found[0][1]]
    if known:
        return _pair(tdms, known[0], column, path)  # the group exists: say which channels it has
    listed = ", ".join(f"'{name}'" for name in groups) or "none (the file holds no groups)"
    raise DataFormatError(path, f"expected GROUP/CHANNEL with a group of: {listed}", field=column)


def _pair(tdms: TdmsFile, pair: tuple[str, str], column: str, path: str):
    """The channel of a (group, channel) pair, or an error listing what the file holds."""
    group_name, channel_name = pair
    groups = {g.name: g for g in tdms.groups()}
    if group_name not in groups:
        listed = ", ".join(f"'{name}'" for name in groups) or "none"
        raise DataFormatError(path, f"no group '{group_name}'; groups: {listed}", field=column)
    names = [c.name for c in groups[group_name].channels()]
    if channel_name not in names:
        raise DataFormatError(
            path,
            f"group '{group_name}' has no such channel; channels: {', '.join(names)}",
            field=column,
        )
    return groups[group_name][channel_name]
