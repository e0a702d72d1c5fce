"""Real clips no one here rendered (SOURCES.md §1.2 and §4)."""

from __future__ import annotations

import warnings

import cv2
import numpy as np
import pytest
import yaml

from vision.cam_angle import Unwrapper, direction_angle
from vision.config import TrackConfig
from vision.errors import MarkerKindError, TrackingWarning
from vision.fiducial_tracking import FiducialTracker
from vision.fiducials import fiducial_angle
from vision.pipeline import track_video
from vision.video import iter_frames

# SOURCES.md §4.2: the tag was found in all 272 frames and its corner-0->1 angle, unwrapped,
# runs from -79 to +1636 degrees (y down, i.e. clockwise positive: our angle's mirror).
APRILTAG_FRAMES = 272
APRILTAG_SPAN_DEG = 1636.0 + 79.0
# Our angle (mean of four edges, contour-refined corners) and the single edge of SOURCES.md
# differ per frame by the edges' disagreement, ~1.5 deg median on this oblique view; 5 deg
# bounds the span's difference.
SPAN_TOLERANCE_DEG = 5.0
# Rotation is at most ~16 deg per frame (measured); a wrong unwrap would jump by ~360 deg.
MAX_STEP_DEG = 45.0
# Two implementations on the same frames (ours: mean of four edges; a plain detector +
# np.unwrap on edge 0->1): one edge departs from the four-edge mean by about the edges' std,
# i.e. 2 sigma of ours; 5 of those bounds every frame (measured max 4.05, RMS 3.8 deg).
AGREEMENT_SIGMAS = 5.0
# The paroj ArUco sheet (SOURCES.md §4.1): six markers of the original ArUco dictionary.
SHEET_IDS = (101, 601, 701, 801, 901, 1001)
# Issue 13's target: the sheet tracked on >= 95 % of the frames in which any of its markers is
# visible (143 of 145 by a plain detector; measured 143 of 143).
SHEET_TRACKED_FRACTION = 0.95
# The fused sheet against marker 101 alone (second implementation: `fiducial_angle` of a plain
# detector's corners): the view is very oblique, so their difference varies with the
# perspective; within 3 combined sigma of its median on every frame (measured max 1.33).
SHEET_AGREEMENT_SIGMAS = 3.0
# The still image turned by np.rot90 (exact quarter turns, counter-clockwise as seen), two
# markers painted over after the first view: measured 0.0006 deg from 90 per turn.
QUARTER_TURN_DEG = 0.01
# The sheet's angle (that of marker 101) against 101's corners from the original ArUco library
# (expected.yml): corners agree to 0.12 px RMS on ~90 px sides, ~0.05 deg on the mean of four
# edges; measured 0.007 deg.
REFERENCE_ANGLE_DEG = 0.1
# The Tracker export's angle column (the repo's calc_angle.py) equals atan2 unwrapped minus pi;
# the two computations agree to float rounding.
WHEEL_EXACT_RAD = 1e-9


@pytest.fixture
def apriltag_tracked(apriltag_video):
    """The AprilTag clip's TrackResult and the TrackingWarnings it gave."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", TrackingWarning)
        result = track_video(
            apriltag_video, TrackConfig(markers="aruco", dictionary="DICT_APRILTAG_16h5")
        )
    return result, [str(w.message) for w in caught if w.category is TrackingWarning]


@pytest.fixture
def apriltag_result(apriltag_tracked):
    return apriltag_tracked[0]


def test_apriltag_is_tracked_in_every_frame_and_continuously(apriltag_result) -> None:
    result = apriltag_result
    assert result.time.size == APRILTAG_FRAMES and result.fraction_tracked == 1.0
    degrees = np.degrees(result.angle)
    assert np.ptp(degrees) == pytest.approx(APRILTAG_SPAN_DEG, abs=SPAN_TOLERANCE_DEG)
    assert degrees[-1] < degrees[0]  # clockwise as seen: negative in our convention
    assert np.max(np.abs(np.diff(degrees))) < MAX_STEP_DEG
    assert np.all(result.sigma > 0) and np.all(np.isfinite(result.sigma))


def test_apriltag_clip_is_variable_rate_with_one_warning(apriltag_tracked) -> None:
    result, messages = apriltag_tracked
    # the phone wrote a variable-rate file: 30 ms steps with some of 60 and 90 ms and a few of
    # 13, 18, 42 and 47 ms (OpenCV's stamps, to the ms), which no constant-rate clip can have
    assert result.variable_rate and result.dropped_before.sum() == 0
    assert result.counts.describe().endswith("0 dropped, variable frame rate")
    assert len(messages) == 1
    assert "variable frame rate: steps of 13 to 90 ms (median 30 ms)" in messages[0]
    assert "none is counted as dropped" in messages[0]


def test_apriltag_agrees_with_a_plain_detector(apriltag_result, apriltag_video) -> None:
    detector = cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_16h5)
    )
    plain = []
    for frame in iter_frames(apriltag_video):
        corners, ids, _ = detector.detectMarkers(cv2.cvtColor(frame.image, cv2.COLOR_BGR2GRAY))
        quad = corners[list(ids.ravel()).index(23)].reshape(4, 2)
        plain.append(direction_angle(quad[0], quad[1]))
    plain = np.unwrap(plain)
    diff = apriltag_result.angle - plain
    offset = np.median(diff)
    assert abs(offset) < np.radians(MAX_STEP_DEG)  # same turn count from the first frame on
    assert np.all(np.abs(diff - offset) < AGREEMENT_SIGMAS * 2.0 * apriltag_result.sigma)


def test_apriltag_clip_with_shapes_asked_names_the_fiducials(apriltag_video) -> None:
    with pytest.raises(
        MarkerKindError,
        match=r"expected drawn shapes, found fiducials of "
        r"DICT_APRILTAG_16h5 \(ids \[23\]\) \(tracked",
    ):
        track_video(apriltag_video, TrackConfig(markers="shapes"))


def test_aruco_video_frames_with_the_marker(aruco_single) -> None:
    with pytest.warns(TrackingWarning, match=r"tracked \d+ of 145 frames"):
        result = track_video(
            aruco_single / "video.avi",
            TrackConfig(markers="aruco", dictionary="DICT_ARUCO_ORIGINAL", cam_id=101),
        )
    # SOURCES.md §4.1: markers appear in 143 of 145 frames; id 101 is in fewer (it leaves the
    # view), and each untracked frame is a flagged gap
    assert 0.5 < result.fraction_tracked <= 143 / 145
    assert np.all(result.confidence[~result.tracked] == 0.0)
    gaps = result.gaps
    assert sum(b - a + 1 for a, b in gaps) == np.count_nonzero(~result.tracked)


def test_wheel_track_angle_matches_the_exported_column(wheel_track) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        table = np.loadtxt(wheel_track, skiprows=2)  # line 1 point name, line 2 "t y x angle"
    t, y, x, exported = table.T
    unwrapper = Unwrapper()
    # Tracker's y axis points up, ours down: flip y so counter-clockwise as seen stays positive
    ours = np.array(
        [
            unwrapper.update(tt, direction_angle([0.0, 0.0], [xx, -yy]))
            for tt, xx, yy in zip(t, x, y, strict=True)
        ]
    )
    assert np.ptp(exported) / (2 * np.pi) > 40  # 44 turns: many wraps
    np.testing.assert_allclose(ours - exported, -np.pi, atol=WHEEL_EXACT_RAD)


def _plain_sheet_detections(video) -> list[dict[int, np.ndarray]]:
    """Sheet markers per frame by OpenCV's detector with its default parameters."""
    detector = cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_ARUCO_ORIGINAL)
    )
    frames = []
    for frame in iter_frames(video):
        corners, ids, _ = detector.detectMarkers(cv2.cvtColor(frame.image, cv2.COLOR_BGR2GRAY))
        ids = [] if ids is None else ids.ravel().tolist()
        frames.append(
            {i: c.reshape(4, 2) for i, c in zip(ids, corners, strict=True) if i in SHEET_IDS}
        )
    return frames


def test_aruco_sheet_is_tracked_wherever_one_of_its_markers_is_seen(aruco_single) -> None:
    video = aruco_single / "video.avi"
    with pytest.warns(TrackingWarning, match=r"tracked \d+ of 145 frames"):
        sheet = track_video(
            video, TrackConfig(markers="aruco", dictionary="DICT_ARUCO_ORIGINAL", cam_id=SHEET_IDS)
        )
    plain = _plain_sheet_detections(video)
    visible = np.array([bool(found) for found in plain])
    assert visible.sum() == 143  # SOURCES.md §4.1: markers appear in 143 of 145 frames
    assert np.mean(sheet.tracked[visible]) >= SHEET_TRACKED_FRACTION
    assert not np.any(sheet.tracked[~visible])
    single = np.array([fiducial_angle(f[101]) if 101 in f else (np.nan, np.nan) for f in plain])
    both = sheet.tracked & np.isfinite(single[:, 0])
    diff = sheet.angle[both] - np.unwrap(single[both, 0])
    diff -= 2 * np.pi * np.round(np.median(diff) / (2 * np.pi))
    combined = np.hypot(sheet.sigma[both], single[both, 1])
    assert np.all(np.abs(diff - np.median(diff)) < SHEET_AGREEMENT_SIGMAS * combined)


def test_still_sheet_turned_by_quarter_turns_with_markers_covered(aruco_single) -> None:
    image = cv2.imread(str(aruco_single / "image-test.png"))
    text = (aruco_single / "expected.yml").read_text().split("\n", 1)[1]  # drop "%YAML:1.0"
    expected = {m["id"]: np.array(m["corners"]) for m in yaml.safe_load(text)["Markers"]}
    canvas = np.full((640, 640, 3), 255, np.uint8)  # square, so every quarter turn fits
    canvas[80:560] = image
    config = TrackConfig(markers="aruco", dictionary="DICT_ARUCO_ORIGINAL", cam_id=SHEET_IDS)
    tracker = FiducialTracker(config, (0, 0, 640, 640))
    angles = []
    for turns in range(4):
        view = canvas.copy()
        for marker_id in (101, 601) if turns else ():  # the reference marker and one more
            corners = np.round(expected[marker_id] + (0, 80)).astype(np.int32)
            cv2.fillPoly(view, [corners], (255, 255, 255))
        angle, sigma, _, _ = tracker(0.1 * turns, np.ascontiguousarray(np.rot90(view, turns)))
        assert sigma > 0
        angles.append(np.degrees(angle))
    np.testing.assert_allclose(np.diff(angles), 90.0, atol=QUARTER_TURN_DEG)
    reference = np.degrees(fiducial_angle(expected[101])[0])
    assert angles[0] == pytest.approx(reference, abs=REFERENCE_ANGLE_DEG)
