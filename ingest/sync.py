"""Per-sensor time offsets from the manifest's ``sync``: seconds, ``start_time`` or ``auto``.

``start_time`` uses the absolute start each file records (two loggers started at different
clock times), shared by every sensor marked so. ``auto`` cross-correlates the sensor's
recording of a protocol channel (e.g. the supply current) with that protocol; for a video with
a ``trigger`` light it puts the light's switch-on at the protocol's first step.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ingest.align import offsets_from_starts, xcorr_offset
from ingest.errors import DataFormatError
from ingest.manifest import Manifest


def sync_offsets(manifest: Manifest, read: Mapping, protocols: Mapping) -> dict[str, float]:
    """Offset [s] to add to each sensor's time; sensors missing from ``sync`` get 0.

    ``read`` maps sensor name -> `ingest.sensors.SensorData`; ``protocols`` maps the dotted
    protocol key -> `ingest.session.ProtocolData` of the step and file inputs.
    """
    offsets = {name: 0.0 for name in manifest.sensors}
    by_start = [name for name, mode in manifest.sync.items() if mode == "start_time"]
    starts = {}
    for name in by_start:
        start = read[name].raw.start
        if start is None:
            raise DataFormatError(
                read[name].raw.path,
                f"sync.{name} is start_time, but the file "
                "records no start time; give the offset in s",
            )
        starts[name] = start
    offsets.update(offsets_from_starts(starts))
    for name, mode in manifest.sync.items():
        if isinstance(mode, float | int):
            offsets[name] = float(mode)
        elif mode == "auto":
            offsets[name] = _auto(name, read[name], protocols)
    return offsets


def _auto(name: str, data, protocols: Mapping) -> float:
    trigger_s = data.raw.meta.get("trigger_s")
    if trigger_s is not None:  # a video's trigger light switches on with the first step
        return _first_step_time(name, data, protocols) - trigger_s
    for protocol in protocols.values():
        trace = data.traces.get(protocol.kind)
        if trace is None:
            continue
        dt_s = float(np.median(np.diff(trace.time)))
        grid = np.arange(min(protocol.time[0], trace.time[0]), trace.time[-1] + dt_s, dt_s)
        if protocol.interpolation == "hold":
            index = np.clip(np.searchsorted(protocol.time, grid, side="right") - 1, 0, None)
            ref = protocol.values[index]
        else:
            ref = np.interp(grid, protocol.time, protocol.values)
        return xcorr_offset(
            trace.time,
            trace.values,
            grid,
            ref_values=ref,
            dt_s=dt_s,
            max_lag_s=0.5 * trace.duration,
        )
    raise DataFormatError(
        data.raw.path, f"sync.{name} is auto, but the sensor records no protocol channel"
    )


def _first_step_time(name: str, data, protocols: Mapping) -> float:
    """The earliest time [s] at which a protocol leaves its initial value."""
    times = [
        float(p.time[np.argmax(p.values != p.values[0])])
        for p in protocols.values()
        if np.any(p.values != p.values[0])
    ]
    if not times:
        raise DataFormatError(
            data.raw.path,
            f"sync.{name} is auto by its trigger light, but "
            "the protocol never changes, so nothing switches the light",
        )
    return min(times)
