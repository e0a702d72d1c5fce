"""Per-frame tracking of ArUco/AprilTag fiducials: identity from the decoded id.

After a tag is found it is searched only in a window around its last position; the whole
region of interest is searched again when a needed tag has been missing too long.
"""

from __future__ import annotations

import cv2
import numpy as np

from vision.cam_angle import FiducialAngleEstimator
from vision.config import TrackConfig
from vision.markers import Detection, detect_fiducials, fiducial_angle, make_fiducial_detector

# Half-width of a search window in tag sides, plus the last frame-to-frame motion: a tag turned
# by 45 degrees reaches 0.71 sides from its centre, and the detector needs a quiet zone.
WINDOW_SIDES = 1.3


class FiducialTracker:
    """Cam angle per frame from the cam fiducial (and optional datum fiducials)."""

    def __init__(self, config: TrackConfig, roi: tuple[int, int, int, int]) -> None:
        self.config, self.roi = config, roi
        self.detector = make_fiducial_detector(config.dictionary)
        self.cam_id = config.cam_id
        self.wanted: tuple[int, ...] = () if config.datum_ids is None else tuple(config.datum_ids)
        self.names = ("cam",) if config.datum_ids is None else ("cam", "datum_0", "datum_1")
        self.last: dict[int, Detection] = {}
        self.motion: dict[int, float] = {}
        self.misses: dict[int, int] = {}
        self.estimator = FiducialAngleEstimator()

    def _ids(self) -> tuple[int, ...]:
        return ((self.cam_id,) if self.cam_id is not None else ()) + self.wanted

    def _search_all(self) -> bool:
        ids = self._ids()
        if self.cam_id is None or any(i not in self.last for i in ids):
            return True
        return any(self.misses.get(i, 0) > self.config.max_misses for i in ids)

    def _detect(self, image: np.ndarray) -> dict[int, Detection]:
        by_id = self._detect_once(image, self._search_all())
        if any(i not in by_id for i in self._ids()) and not self._search_all():
            # a miss in the windows: look once in the whole ROI before calling it a gap
            by_id = self._detect_once(image, True)
        return by_id

    def _detect_once(self, image: np.ndarray, everywhere: bool) -> dict[int, Detection]:
        rx, ry, rw, rh = self.roi
        if everywhere:
            gray = cv2.cvtColor(image[ry : ry + rh, rx : rx + rw], cv2.COLOR_BGR2GRAY)
            found = detect_fiducials(gray, self.detector, (rx, ry))
        else:
            found = []
            for marker_id in self._ids():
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

    def __call__(self, time: float, image: np.ndarray) -> tuple[float, float, float, np.ndarray]:
        by_id = self._detect(image)
        if self.cam_id is None:
            candidates = sorted(i for i in by_id if i not in self.wanted)
            if not candidates:
                return np.nan, np.nan, 0.0, np.full((len(self.names), 2), np.nan)
            self.cam_id = candidates[0]
        self._remember(by_id)
        dets = [by_id.get(i) for i in self._ids()]
        positions = np.array([[d.x, d.y] if d is not None else [np.nan, np.nan] for d in dets])
        if any(d is None for d in dets):
            return np.nan, np.nan, 0.0, positions
        mapping = self.config.mapping
        tag_angle, tag_sigma = fiducial_angle(mapping.to_plane(dets[0].corners))
        datum = None
        if self.wanted:
            ends = mapping.to_plane(positions[1:])
            datum = (ends[0], ends[1])
        angle, sigma = self.estimator.update(time, tag_angle, tag_sigma, datum)
        return angle, sigma, 1.0, positions
