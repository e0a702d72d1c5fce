"""Tracking options and the per-frame result of a tracked video."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vision.errors import TrackConfigError
from vision.geometry import PlaneMapping

MARKER_KINDS = ("shapes", "aruco")
# Marker sizes [px] tried on a frame when the size is not given: about 1.4x apart, so every
# size is within the 0.5x..2x band that one setting accepts.
AUTO_MARKER_SIZES = (6.0, 9.0, 13.0, 19.0, 27.0, 38.0, 54.0, 76.0, 108.0)


@dataclass(frozen=True, kw_only=True)
class TrackConfig:
    """How to track a video.

    Parameters
    ----------
    markers : "shapes" (circle and cross on the cam, a square per follower) or "aruco"
        (ArUco or AprilTag fiducials of ``dictionary``).
    dictionary : cv2.aruco dictionary name for ``markers="aruco"``, e.g. "DICT_APRILTAG_16h5".
    cam_id : fiducial id on the cam, or several ids on one rigid body (a board, a sheet) fused
        into one pose (`vision.fiducial_body`); None takes the lowest id in the first frame
        with fiducials.
    datum_ids : two fiducial ids whose centres define the datum line; None uses the image x axis.
    marker_size_px : drawn marker side [px]; None finds it on the first frame with markers.
    roi : (x, y, width, height) [px] searched; None is the whole frame.
    gate_px : association gate [px]; None is one marker size (tracking.GATE_SIZES).
    max_misses : frames a marker may be missing before it is searched for in the whole ROI.
    mapping : undistortion and plane homography applied to marker positions.
    """

    markers: str = "shapes"
    dictionary: str = "DICT_4X4_50"
    cam_id: int | tuple[int, ...] | None = None
    datum_ids: tuple[int, int] | None = None
    marker_size_px: float | None = None
    roi: tuple[int, int, int, int] | None = None
    gate_px: float | None = None
    max_misses: int = 5
    mapping: PlaneMapping = field(default_factory=PlaneMapping)

    def __post_init__(self) -> None:
        if self.markers not in MARKER_KINDS:
            raise TrackConfigError(
                f"markers must be one of {', '.join(MARKER_KINDS)}, found '{self.markers}'"
            )
        if self.roi is not None and (len(self.roi) != 4 or min(self.roi[2:]) <= 0):
            raise TrackConfigError(
                f"roi must be (x, y, width, height) with width, height > 0, found {self.roi}"
            )
        if self.marker_size_px is not None and self.marker_size_px <= 0:
            raise TrackConfigError(f"marker_size_px must be positive, found {self.marker_size_px}")
        if self.max_misses < 0:
            raise TrackConfigError(f"max_misses must be >= 0, found {self.max_misses}")
        ids = self.cam_ids or ()
        if self.cam_id is not None and not ids:
            raise TrackConfigError("cam_id must list at least one id, found none")
        if any(isinstance(i, bool) or not isinstance(i, int | np.integer) or i < 0 for i in ids):
            raise TrackConfigError(f"cam_id must be ids >= 0, found {self.cam_id}")
        if len(set(ids)) != len(ids):
            raise TrackConfigError(f"cam_id lists an id twice: {self.cam_id}")
        shared = set(ids) & set(self.datum_ids or ())
        if shared:
            raise TrackConfigError(f"id {min(shared)} is both a cam id and a datum id")

    @property
    def cam_ids(self) -> tuple[int, ...] | None:
        """The cam's fiducial ids as a tuple (one or more), or None to take the first seen."""
        if self.cam_id is None:
            return None
        return (self.cam_id,) if np.ndim(self.cam_id) == 0 else tuple(self.cam_id)


@dataclass(frozen=True, kw_only=True)
class TrackCounts:
    """Frame counts of a tracked video: the one source of every count that is reported."""

    frames: int  # decoded frames
    tracked: int  # frames with an angle
    untracked: int  # frames without one (gaps, repeated frames included)
    gaps: int  # runs of untracked frames
    duplicated: int  # repeated frames (untracked)
    dropped: int  # frames a constant-rate clip skipped (0 for a variable-rate clip)
    variable_rate: bool

    def describe(self) -> str:
        """One line, e.g. ``tracked 121 of 145 frames (83.4 %), 11 gaps (24 frames untracked), ...``."""
        percent = 100.0 * self.tracked / self.frames if self.frames else 0.0
        text = (
            f"tracked {self.tracked} of {self.frames} frames ({percent:.1f} %), "
            f"{self.gaps} gaps ({self.untracked} frames untracked), {self.duplicated} duplicated, "
            f"{self.dropped} dropped"
        )
        return text + (", variable frame rate" if self.variable_rate else "")


@dataclass(frozen=True, kw_only=True)
class TrackResult:
    """Per-frame cam angle of one video; gaps have NaN angle and sigma and zero confidence.

    ``positions`` holds the marker centroids [px] per frame and identity (NaN when missing),
    in the order of ``names``. ``dropped_before`` counts frames a constant-rate clip skipped
    before each frame (zeros when ``variable_rate``: its frames are at their own stamps);
    ``duplicate`` flags repeated frames (never counted as measurements). ``warnings`` are the
    messages the tracker warned with (a variable frame rate, untracked frames).
    """

    path: str
    fps: float
    time: np.ndarray  # [s]
    angle: np.ndarray  # [rad]
    # sigma: 1-sigma of the angle; for drawn shapes propagated from each centroid's noise model
    # (vision.blob_measure) and the datum line's uncertainty (vision.cam_angle.DatumEstimator)
    sigma: np.ndarray  # [rad]
    # confidence: probability that the markers' identities, hence the angle, are right; for
    # drawn shapes the product of the cam markers' shape-class posteriors, of no rival
    # candidate near the prediction, and of their ink areas and the cam line's length agreeing
    # with the running values (vision.shape_step.ShapeStep._confidence); >= 0.9 on clean frames
    confidence: np.ndarray  # [1]
    duplicate: np.ndarray  # bool
    dropped_before: np.ndarray  # int
    names: tuple[str, ...]
    positions: np.ndarray  # (frames, markers, 2) [px]
    variable_rate: bool = False
    warnings: tuple[str, ...] = ()

    @property
    def tracked(self) -> np.ndarray:
        """Frames with a valid angle."""
        return np.isfinite(self.angle)

    @property
    def fraction_tracked(self) -> float:
        return float(self.tracked.mean()) if self.angle.size else 0.0

    @property
    def gaps(self) -> list[tuple[int, int]]:
        """(first, last) frame index of each run of untracked frames."""
        bad = ~self.tracked
        edges = np.flatnonzero(np.diff(np.r_[0, bad.astype(np.int8), 0]))
        return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2], strict=True)]

    @property
    def counts(self) -> TrackCounts:
        tracked = int(np.count_nonzero(self.tracked))
        return TrackCounts(
            frames=int(self.time.size),
            tracked=tracked,
            untracked=int(self.time.size) - tracked,
            gaps=len(self.gaps),
            duplicated=int(np.count_nonzero(self.duplicate)),
            dropped=int(np.sum(self.dropped_before)),
            variable_rate=self.variable_rate,
        )

    def summary(self) -> str:
        """``PATH: tracked ... frames ...``: the counts in one line (`TrackCounts.describe`)."""
        return f"{self.path}: {self.counts.describe()}"
