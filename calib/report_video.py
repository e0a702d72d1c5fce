"""A video session in the report: the tracker's counts and a few overlay frames.

For each ``format: video`` sensor of a session, the video is tracked again with the sensor's
settings (as ``ingest.video_sensor`` tracks it at the fit: fit.json keeps neither the counts nor
the marker positions), and only when the file still hashes as at the fit, so the report never
shows a video the fit did not see. The counts line is ``vision.config.TrackCounts.describe``,
the line ``calib track`` and ``calib inspect`` print. The first, middle and last tracked frames
are drawn with ``vision.overlay_video.draw_tracked_frame`` (markers, cam and datum lines, angle),
shrunk to at most OVERLAY_WIDTH_PX wide and JPEG-encoded for the page (reports embeds them as
data URIs). Tracking again costs what it cost at the fit (about a second for a minute of
320x240 video); the frames are decoded once more, up to the last one shown.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import cv2
import numpy as np

from calib.result import FitResult
from ingest.hashing import sha256_file
from ingest.manifest import Manifest
from ingest.sensor_schema import VIDEO, Sensor
from ingest.video_sensor import track_config
from reports import document as doc
from vision.config import TrackResult
from vision.errors import TrackingWarning, VisionError
from vision.overlay_video import draw_tracked_frame
from vision.pipeline import track_video
from vision.video import iter_frames

#: Widest overlay frame [px] on the page: the frames sit three in a row in a ~1050 px column,
#: and a 480 px JPEG of a bench video is ~20-40 kB, so the report stays small to mail.
OVERLAY_WIDTH_PX = 480

#: JPEG quality of the overlay frames: text and thin lines stay legible, ~4x smaller than PNG.
JPEG_QUALITY = 80

#: How many tracked frames are shown: the first, the middle and the last.
OVERLAY_FRAMES = 3


def shown_frames(tracked: np.ndarray, count: int = OVERLAY_FRAMES) -> list[int]:
    """Indices of ``count`` tracked frames spread from the first to the last tracked one."""
    indices = np.flatnonzero(tracked)
    if indices.size == 0:
        return []
    picks = np.linspace(0, indices.size - 1, min(count, indices.size)).round().astype(int)
    return [int(indices[k]) for k in dict.fromkeys(picks.tolist())]


def encode_frame(image: np.ndarray, width: int = OVERLAY_WIDTH_PX) -> tuple[bytes, int, int]:
    """``image`` (BGR) shrunk to at most ``width`` px wide (area averaging) as JPEG bytes, and
    its width and height [px]."""
    h, w = image.shape[:2]
    if w > width:
        image = cv2.resize(image, (width, round(h * width / w)), interpolation=cv2.INTER_AREA)
    ok, data = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
    if not ok:
        raise ValueError("OpenCV could not encode an overlay frame as JPEG")
    return data.tobytes(), image.shape[1], image.shape[0]


def overlay_frames(path: Path, result: TrackResult, indices: list[int]) -> list[doc.VideoFrame]:
    """The frames ``indices`` of ``path`` with the tracking drawn on them, in frame order."""
    wanted, frames = set(indices), []
    last = max(indices, default=-1)
    for frame in iter_frames(path):
        k = frame.index
        if k in wanted:
            drawn = draw_tracked_frame(frame.image, result, k)
            data, width, height = encode_frame(drawn)
            frames.append(
                doc.VideoFrame(
                    index=k,
                    time=float(result.time[k]),
                    angle=float(result.angle[k]),
                    image=data,
                    mime="image/jpeg",
                    width=width,
                    height=height,
                )
            )
        if k >= last:
            break
    return frames


def video_view(name: str, sensor: Sensor, path: Path, recorded: dict[str, str]) -> doc.VideoView:
    """One video sensor: its counts line and overlay frames, or why they are not shown."""
    if str(path) not in recorded:
        return doc.VideoView(sensor=name, file=str(path), note="the fit did not record this video")
    try:
        if sha256_file(path) != recorded[str(path)]:
            return doc.VideoView(sensor=name, file=str(path), note="changed since the fit")
        with warnings.catch_warnings():  # the fit warned of the untracked frames already
            warnings.simplefilter("ignore", TrackingWarning)
            result = track_video(path, track_config(sensor))
        frames = overlay_frames(path, result, shown_frames(result.tracked))
    except (OSError, VisionError, ValueError) as error:
        return doc.VideoView(sensor=name, file=str(path), note=f"could not be read again ({error})")
    return doc.VideoView(
        sensor=name,
        file=str(path),
        counts=result.counts.describe(),
        fraction_tracked=result.fraction_tracked,
        frames=tuple(frames),
    )


def video_views(result: FitResult, manifest: Manifest, folder: Path) -> tuple[doc.VideoView, ...]:
    """The view of every video sensor of a session (``folder`` holds its manifest)."""
    recorded = {i.path: i.sha256 for i in result.inputs}
    return tuple(
        video_view(name, sensor, (folder / sensor.file).resolve(), recorded)
        for name, sensor in manifest.sensors.items()
        if sensor.format == VIDEO
    )
