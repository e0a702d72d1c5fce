"""Per-frame tracking of ArUco/AprilTag fiducials: identity from the decoded id.

The cam is one fiducial, or several on one rigid body fused into one pose
(`vision.fiducial_body.RigidBody`): a frame is then a gap only when none of the body's markers
is found. After a tag is found it is searched only in a window around its last position; the
whole region of interest is searched again when the cam (or a datum tag) is missed in the
windows, and every ``max_misses`` frames while some marker of the body is out of view, so a
marker that comes back is found again.
"""

from __future__ import annotations

import cv2
import numpy as np

from vision.config import TrackConfig
from vision.fiducial_angle import FiducialAngleEstimator
from vision.fiducial_body import RigidBody
from vision.fiducials import detect_fiducials, fiducial_angle, make_fiducial_detector
from vision.markers import Detection

# Half-width of a search window in tag sides, plus the last frame-to-frame motion: a tag turned
# by 45 degrees reaches 0.71 sides from its centre, and the detector needs a quiet zone.
WINDOW_SIDES = 1.3


class FiducialTracker:
    """Cam angle per frame from the cam fiducial(s) (and optional datum fiducials)."""

    def __init__(self, config: TrackConfig, roi: tuple[int, int, int, int]) -> None:
        self.config, self.roi = config, roi
        self.detector = make_fiducial_detector(config.dictionary)
        self.cam_ids: tuple[int, ...] | None = config.cam_ids
        self.datum_ids: tuple[int, ...] = tuple(config.datum_ids or ())
        self.names = ("cam",) if not self.datum_ids else ("cam", "datum_0", "datum_1")
        self.body = RigidBody(self.cam_ids) if self.cam_ids and len(self.cam_ids) > 1 else None
        self.last: dict[int, Detection] = {}
        self.motion: dict[int, float] = {}
        self.misses: dict[int, int] = {}
        self.since_full = 0  # frames since the whole ROI was last searched
        self.estimator = FiducialAngleEstimator()

    def _ids(self) -> tuple[int, ...]:
        return (self.cam_ids or ()) + self.datum_ids

    def _in_view(self, marker_id: int) -> bool:
        return marker_id in self.last and self.misses.get(marker_id, 0) <= self.config.max_misses

    def _search_all(self) -> bool:
        if self.cam_ids is None or not any(self._in_view(i) for i in self.cam_ids):
            return True
        if not all(self._in_view(i) for i in self.datum_ids):
            return True
        # a body marker out of view: look for it again now and then
        hidden = any(self.misses.get(i, 1) > 0 or i not in self.last for i in self.cam_ids)
        return hidden and self.since_full >= self.config.max_misses

    def _complete(self, by_id: dict[int, Detection]) -> bool:
        """Whether the frame can be measured: a cam marker and every datum tag found."""
        cam = self.cam_ids is not None and any(i in by_id for i in self.cam_ids)
        return cam and all(i in by_id for i in self.datum_ids)

    def _detect(self, image: np.ndarray) -> dict[int, Detection]:
        everywhere = self._search_all()
        by_id = self._detect_once(image, everywhere)
        if not everywhere and not self._complete(by_id):
            # a miss in the windows: look once in the whole ROI before calling it a gap
            everywhere, by_id = True, self._detect_once(image, True)
        self.since_full = 0 if everywhere else self.since_full + 1
        return by_id

    def _detect_once(self, image: np.ndarray, everywhere: bool) -> dict[int, Detection]:
        rx, ry, rw, rh = self.roi
        if everywhere:
            gray = cv2.cvtColor(image[ry : ry + rh, rx : rx + rw], cv2.COLOR_BGR2GRAY)
            found = detect_fiducials(gray, self.detector, (rx, ry))
        else:
            found = []
            for marker_id in (i for i in self._ids() if self._in_view(i)):
                det = self.last[marker_id]
                half = (
                    WINDOW_SIDES * det.size * (1 + self.misses[marker_id]) + self.motion[marker_id]
                )
                x0, y0 = max(int(det.x - half), rx), max(int(det.y - half), ry)
                x1 = min(int(det.x + half) + 1, rx + rw)
                y1 = min(int(det.y + half) + 1, ry + rh)
                if x1 - x0 < 8 or y1 - y0 < 8:
                    continue
                gray = cv2.cvtColor(image[y0:y1, x0:x1], cv2.COLOR_BGR2GRAY)
                found.extend(
                    d
                    for d in detect_fiducials(gray, self.detector, (x0, y0))
                    if d.marker_id == marker_id
                )
        by_id: dict[int, Detection] = {}
        for det in found:  # a repeated id keeps the larger tag
            if det.marker_id not in by_id or det.area > by_id[det.marker_id].area:
                by_id[det.marker_id] = det
        return by_id

    def _remember(self, by_id: dict[int, Detection]) -> None:
        for marker_id in self._ids():
            det = by_id.get(marker_id)
            if det is None:
                self.misses[marker_id] = self.misses.get(marker_id, 0) + 1
                continue
            old = self.last.get(marker_id)
            self.motion[marker_id] = (
                0.0 if old is None else float(np.hypot(det.x - old.x, det.y - old.y))
            )
            self.last[marker_id], self.misses[marker_id] = det, 0

    def _cam_angle(self, by_id: dict[int, Detection]) -> tuple[float, float] | None:
        """In-plane angle of the cam [rad] and its 1-sigma, or None when it cannot be measured."""
        mapping = self.config.mapping
        if self.body is None:
            det = by_id.get(self.cam_ids[0])
            return None if det is None else fiducial_angle(mapping.to_plane(det.corners))
        seen = {i: mapping.to_plane(by_id[i].corners) for i in self.cam_ids if i in by_id}
        pose = self.body.update(seen)
        return None if pose is None else (pose.angle, pose.sigma)

    def _cam_position(self, by_id: dict[int, Detection]) -> list[float]:
        """The first listed cam marker's centre [px], or the centre of those in view."""
        seen = [by_id[i] for i in self.cam_ids if i in by_id]
        if not seen:
            return [np.nan, np.nan]
        if seen[0].marker_id == self.cam_ids[0]:
            return [seen[0].x, seen[0].y]
        return [float(np.mean([d.x for d in seen])), float(np.mean([d.y for d in seen]))]

    def __call__(self, time: float, image: np.ndarray) -> tuple[float, float, float, np.ndarray]:
        by_id = self._detect(image)
        if self.cam_ids is None:
            candidates = sorted(i for i in by_id if i not in self.datum_ids)
            if not candidates:
                return np.nan, np.nan, 0.0, np.full((len(self.names), 2), np.nan)
            self.cam_ids = (candidates[0],)
        self._remember(by_id)
        datum = [by_id.get(i) for i in self.datum_ids]
        positions = np.array(
            [self._cam_position(by_id)]
            + [[d.x, d.y] if d is not None else [np.nan, np.nan] for d in datum]
        )
        if any(d is None for d in datum):
            return np.nan, np.nan, 0.0, positions
        measured = self._cam_angle(by_id)
        if measured is None:
            return np.nan, np.nan, 0.0, positions
        ends = None
        if self.datum_ids:
            plane = self.config.mapping.to_plane(positions[1:])
            ends = (plane[0], plane[1])
        angle, sigma = self.estimator.update(time, *measured, ends)
        return angle, sigma, 1.0, positions
