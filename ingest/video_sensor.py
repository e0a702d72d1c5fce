"""A ``format: video`` sensor -> the ``angle`` Trace tracked from the video's markers.

The tracker (`vision.pipeline.track_video`) gives the cam angle [rad] and its 1-sigma per frame
on the container's time stamps; frames it could not track (gaps, repeated frames) are dropped,
not filled, and counted in the quality summary (`vision.config.TrackCounts`, the one source of
the counts that ``calib track`` and ``calib inspect`` print). The sensor's ``zero``, ``sign``
and ``offset`` are then applied (`ingest.video_convention`). `angle_trace` makes the Trace of
the tracked frames: vision returns its own arrays and types, and ingest turns them into a Trace.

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
from ingest.video_convention import apply_convention, zero_at_time, zero_over_window

if TYPE_CHECKING:
    from vision.config import TrackConfig, TrackResult


def track_config(sensor: Sensor) -> TrackConfig:
    """The tracker settings a ``format: video`` sensor asks for (markers, dictionary, cam ids)."""
    from vision.config import TrackConfig

    options: dict = {} if sensor.dictionary is None else {"dictionary": sensor.dictionary}
    if sensor.cam_id is not None:
        ids = sensor.cam_id
        options["cam_id"] = ids if isinstance(ids, int) else tuple(ids)
    return TrackConfig(markers=sensor.markers or "shapes", **options)  # shapes: the default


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
        ``traces["angle"]`` holds the tracked frames only, in the sensor's convention
        (``zero``, ``sign``, ``offset``); ``raw`` keeps the tracker's angle. ``quality["angle"]``
        holds the tracker's counts: frames, tracked, fraction_tracked, gaps, missing (untracked
        frames), duplicated, dropped, their one-line ``summary``, and the tracker's warning
        text when some frames are gaps. With a
        ``trigger``, ``raw.meta["trigger_s"]`` is its light's switch-on time on the video's
        clock (`vision.trigger`), for ``sync: auto``.

    Raises
    ------
    DataFormatError
        Naming the file when it cannot be read as a video, holds no markers of the asked
        kind, or fewer than 2 tracked frames; naming ``zero`` when its time or window holds no
        tracked frame.

    Warns
    -----
    vision.errors.TrackingWarning
        From the tracker, when some frames could not be tracked (the video still loads).
    """
    from vision.errors import VisionError
    from vision.pipeline import track_video
    from vision.trigger import trigger_time

    if sensor.format != VIDEO:
        raise DataFormatError(
            path, f"sensor '{name}' has format '{sensor.format}'; expected '{VIDEO}' to track it"
        )
    markers = sensor.markers or "shapes"
    try:
        result = track_video(path, track_config(sensor))
        trigger_s = (
            None if sensor.trigger is None else trigger_time(path, tuple(sensor.trigger.roi))
        )
    except VisionError as error:
        raise DataFormatError(path, _without_path(str(error), path)) from None
    counts = result.counts
    if counts.tracked < 2:
        raise DataFormatError(
            path,
            f"expected at least 2 tracked frames for channel '{VIDEO_CHANNEL}', "
            f"found {counts.tracked}",
        )
    angle, convention = _in_convention(sensor, result, path)
    sha = sha if isinstance(sha, str) else sha()
    locator = f"cam angle (markers {markers}{convention})"
    trace = angle_trace(result, Provenance(str(path), sha, locator), angle=angle)
    quality: dict[str, int | float | str] = {
        "frames": counts.frames,
        "tracked": counts.tracked,
        "fraction_tracked": result.fraction_tracked,
        "gaps": counts.gaps,
        "missing": counts.untracked,
        "duplicated": counts.duplicated,
        "dropped": counts.dropped,
        "summary": counts.describe(),
    }
    if counts.untracked:
        quality["warning"] = result.summary()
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


def _in_convention(sensor: Sensor, result: TrackResult, path: Path) -> tuple[np.ndarray, str]:
    """The tracked angle after ``zero``, ``sign`` and ``offset``, and a note of what was done."""
    if sensor.zero is None and sensor.sign is None and sensor.offset is None:
        return result.angle, ""
    reference, notes = 0.0, []
    zero = sensor.zero
    if zero is not None:
        try:
            if zero.time is not None:
                reference = zero_at_time(result.time, result.angle, zero.time)
                notes.append(f"zero at {zero.time:g} s")
            else:
                t0, t1 = zero.window
                reference = zero_over_window(result.time, result.angle, (t0, t1))
                notes.append(f"zero over [{t0:g}, {t1:g}] s")
        except ValueError as error:
            raise DataFormatError(path, f"zero: {error}") from None
    sign = 1 if sensor.sign is None else sensor.sign
    offset = 0.0 if sensor.offset is None else sensor.offset
    if sensor.sign is not None:
        notes.append(f"sign {sign:+d}")
    if sensor.offset is not None:
        notes.append(f"offset {offset:g} deg")
    angle = apply_convention(result.angle, reference=reference, sign=sign, offset_deg=offset)
    return angle, "; " + ", ".join(notes)


def angle_trace(
    result: TrackResult, provenance: Provenance, *, angle: np.ndarray | None = None
) -> Trace:
    """The tracked frames of ``result`` as an ``angle`` Trace with sigma; gap frames are left out.

    ``angle`` replaces the tracker's angle [rad] per frame (the sensor's convention applied).
    """
    keep = result.tracked
    values = result.angle if angle is None else np.asarray(angle)
    return Trace(
        channel="angle",
        unit="rad",
        time=result.time[keep],
        values=values[keep],
        provenance=provenance,
        sigma=result.sigma[keep],
    )


def _without_path(message: str, path: Path) -> str:
    """A vision message without its leading ``FILE: `` (DataFormatError names the file)."""
    for prefix in (f"{path}: ", f"{Path(path).resolve()}: "):
        if message.startswith(prefix):
            return message[len(prefix) :]
    return message
