"""A ``format: video`` sensor -> the ``angle`` Trace tracked from the video's markers.

The tracker (`vision.pipeline.track_video`) gives the cam angle [rad] and its 1-sigma per frame
on the container's time stamps; frames it could not track (gaps, repeated frames) are dropped,
not filled, and counted in the quality summary. `angle_trace` makes the Trace of the tracked
frames: vision returns its own arrays and types, and ingest turns them into a Trace.

``vision`` is imported inside `read_video_sensor`, for import cost only (ingest may import
vision; there is no cycle): its tracker pulls in scipy.optimize and cv2, about 0.7 s, which
would double ``import ingest.session`` (0.8 s lazy, 1.5 s at module level: median of 10 runs on
the development machine), paid by every session and by ``calib inspect`` and ``calib ingest``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ingest.errors import DataFormatError
from ingest.readers.base import RawFile, frozen
from ingest.recording import Provenance, Trace
from ingest.sensor_schema import VIDEO, VIDEO_CHANNEL, Sensor
from ingest.sensors import SensorData

if TYPE_CHECKING:
    from vision.config import TrackResult


def read_video_sensor(
    name: str, sensor: Sensor, path: Path, *, sha: str | Callable[[], str]
) -> SensorData:
    """Track a video sensor's markers and return its ``angle`` Trace with per-sample sigma.

    Parameters
    ----------
    name : the sensor's name in the manifest.
    sensor : its checked entry, of format video.
    path : the video file.
    sha : the file's SHA-256, or a callable that waits for it (hashed in another thread).

    Returns
    -------
    SensorData
        ``traces["angle"]`` holds the tracked frames only; ``quality["angle"]`` the tracker's
        summary: frames, tracked, fraction_tracked, gaps, missing (untracked frames),
        duplicated, dropped, and the tracker's warning text when some frames are gaps. With a
        ``trigger``, ``raw.meta["trigger_s"]`` is its light's switch-on time on the video's
        clock (`vision.trigger`), for ``sync: auto``.

    Raises
    ------
    DataFormatError
        Naming the file when it cannot be read as a video, holds no markers of the asked
        kind, or fewer than 2 tracked frames.

    Warns
    -----
    vision.errors.TrackingWarning
        From the tracker, when some frames could not be tracked (the video still loads).
    """
    from vision.config import TrackConfig
    from vision.errors import VisionError
    from vision.pipeline import track_video
    from vision.trigger import trigger_time

    if sensor.format != VIDEO:
        raise DataFormatError(
            path, f"sensor '{name}' has format '{sensor.format}'; expected '{VIDEO}' to track it"
        )
    markers = sensor.markers or "shapes"
    try:
        options = {"dictionary": sensor.dictionary} if sensor.dictionary is not None else {}
        result = track_video(path, TrackConfig(markers=markers, **options))
        trigger_s = (
            None if sensor.trigger is None else trigger_time(path, tuple(sensor.trigger.roi))
        )
    except VisionError as error:
        raise DataFormatError(path, _without_path(str(error), path)) from None
    n_tracked = int(np.count_nonzero(result.tracked))
    if n_tracked < 2:
        raise DataFormatError(
            path,
            f"expected at least 2 tracked frames for channel '{VIDEO_CHANNEL}', found {n_tracked}",
        )
    sha = sha if isinstance(sha, str) else sha()
    provenance = Provenance(str(path), sha, f"cam angle (markers {markers})")
    trace = angle_trace(result, provenance)
    quality: dict[str, int | float | str] = {
        "frames": int(result.time.size),
        "tracked": n_tracked,
        "fraction_tracked": result.fraction_tracked,
        "gaps": len(result.gaps),
        "missing": int(result.time.size) - n_tracked,
        "duplicated": int(np.count_nonzero(result.duplicate)),
        "dropped": int(np.sum(result.dropped_before)),
    }
    if n_tracked < result.time.size and result.warnings:
        quality["warning"] = result.warnings[-1]
    raw = RawFile(
        path=str(path),
        columns={VIDEO_CHANNEL: frozen(result.angle)},
        times={VIDEO_CHANNEL: frozen(result.time)},
        meta={"fps": float(result.fps), "markers": markers, "names": list(result.names)}
        | ({} if trigger_s is None else {"trigger_s": trigger_s}),
    )
    return SensorData(
        traces={VIDEO_CHANNEL: trace}, sigmas={}, quality={VIDEO_CHANNEL: quality}, raw=raw
    )


def angle_trace(result: TrackResult, provenance: Provenance) -> Trace:
    """The tracked frames of ``result`` as an ``angle`` Trace with sigma; gap frames are left out."""
    keep = result.tracked
    return Trace(
        channel="angle",
        unit="rad",
        time=result.time[keep],
        values=result.angle[keep],
        provenance=provenance,
        sigma=result.sigma[keep],
    )


def _without_path(message: str, path: Path) -> str:
    """A vision message without its leading ``FILE: `` (DataFormatError names the file)."""
    for prefix in (f"{path}: ", f"{Path(path).resolve()}: "):
        if message.startswith(prefix):
            return message[len(prefix) :]
    return message
