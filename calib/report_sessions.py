"""What a report reads back from the session folders: the applied inputs and the flagged samples.

fit.json keeps the fitted samples only; the figures also show the protocol that drove the device
and the recorded samples the cleaning flagged (left out of the fit). Both are read from the
session folder named in the result, and only when its files still hash as they did at the fit,
so a report never shows data the fit did not see. A video session is not loaded again (that
would track its video once more, besides calib.report_video): its figures go without inputs, and
each video shows its tracking counts and a few overlay frames (calib.report_video).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from calib.report_video import video_views
from calib.result import FitResult
from ingest.errors import IngestError
from ingest.manifest import load_manifest
from ingest.session import load_session
from reports import document as doc

VIDEO_FORMAT = "video"


@dataclass(frozen=True)
class SessionExtras:
    """A session's inputs and flagged samples by channel, or why they are not shown."""

    inputs: tuple[doc.InputSeries, ...] = ()
    flagged: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    note: str = ""
    videos: tuple[doc.VideoView, ...] = ()  # the tracking counts and overlay frames of each video


def _flagged(
    raw_time: np.ndarray, raw_values: np.ndarray, kept_time: np.ndarray
) -> tuple[np.ndarray, np.ndarray] | None:
    """The recorded samples not among the fitted ones (None when the fitted times are not a
    subset of the recorded ones, e.g. after resampling)."""
    kept = np.isin(raw_time, kept_time)
    if int(kept.sum()) != np.asarray(kept_time).size:
        return None
    left_out = ~kept & np.isfinite(raw_values)
    return raw_time[left_out], raw_values[left_out]


def read_session_extras(result: FitResult, session: str) -> SessionExtras:
    """The inputs and flagged samples of ``session``, read from its folder (see module doc)."""
    path = result.sessions.get(session, {}).get("path")
    if not path:
        return SessionExtras(note="inputs not shown: the result names no session folder")
    try:
        manifest_path = Path(path) / "session.yaml"
        manifest = load_manifest(manifest_path)
        if any(s.format == VIDEO_FORMAT for s in manifest.sensors.values()):
            return SessionExtras(
                note="inputs not shown: video sessions are not loaded again",
                videos=video_views(result, manifest, manifest_path.parent),
            )
        loaded = load_session(path)
    except (IngestError, OSError) as error:
        return SessionExtras(note=f"inputs not shown: {path} could not be read ({error})")
    recorded = {i.path: i.sha256 for i in result.inputs}
    changed = [i.path for i in loaded.inputs if recorded.get(i.path, i.sha256) != i.sha256]
    if changed:
        return SessionExtras(note=f"inputs not shown: {changed[0]} changed since the fit")
    inputs = tuple(
        doc.InputSeries(
            name=name,
            unit=p.unit,
            time=np.asarray(p.time),
            values=np.asarray(p.values),
            interpolation=p.interpolation,
        )
        for name, p in loaded.inputs_protocols.items()
    )
    flagged = {}
    for channel, series in result.series.get(session, {}).items():
        if channel not in loaded.recording.channels:
            continue
        trace = loaded.recording[channel]
        found = _flagged(np.asarray(trace.time), np.asarray(trace.values), series.time)
        if found is not None:
            flagged[channel] = found
    return SessionExtras(inputs=inputs, flagged=flagged)


def read_extras(result: FitResult) -> dict[str, SessionExtras]:
    """``read_session_extras`` of every session of ``result``."""
    return {s: read_session_extras(result, s) for s in result.sessions}
