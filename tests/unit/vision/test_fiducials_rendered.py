"""The fiducial path on generated clips: a turning ArUco tag, and a tag against datum tags."""

from __future__ import annotations

import warnings

import cv2
import numpy as np
import pytest
from support.render import Degradations, Scene, render_fiducial_video, smooth_angle_history
from support.render_sheet import render_sheet_video

from vision.config import TrackConfig
from vision.errors import MarkerKindError, TrackingWarning
from vision.fiducial_angle import FiducialAngleEstimator
from vision.pipeline import track_video
from vision.video import VideoWriter

# A 56 px tag (4 x 14 px modules) at 320x240: contour-refined corners give the in-plane angle to
# ~0.1 deg RMS, 0.32 deg at worst (measured, noise 3 and JPEG); 2x for other noise draws.
FIDUCIAL_RMS_DEG = 0.2
FIDUCIAL_MAX_DEG = 0.7
# Quarter turns by np.rot90 are exact; the corners' sub-pixel fit leaves ~0.01 deg.
QUARTER_TURN_DEG = 0.1


def test_turning_tag_follows_the_rendered_history(tmp_path, rng) -> None:
    scene = Scene()
    history = smooth_angle_history(45, scene.fps, 0.8)
    truth = render_fiducial_video(
        tmp_path / "tag.mp4", history, scene, Degradations(noise_sigma=3.0, jpeg_quality=80), rng
    )
    result = track_video(truth.path, TrackConfig(markers="aruco", dictionary="DICT_4X4_50"))
    assert result.fraction_tracked == 1.0
    err = result.angle - truth.angle
    err -= 2 * np.pi * np.round(np.median(err) / (2 * np.pi))
    assert np.degrees(np.sqrt(np.mean(err**2))) < FIDUCIAL_RMS_DEG
    assert np.degrees(np.max(np.abs(err))) < FIDUCIAL_MAX_DEG
    assert np.all(result.sigma > 0)


def _three_tags(quarter_turns: int) -> np.ndarray:
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50)
    image = np.full((240, 320), 255, np.uint8)
    for marker_id, (x, y) in ((1, (30, 150)), (2, (230, 150))):  # the datum tags
        image[y : y + 60, x : x + 60] = cv2.aruco.generateImageMarker(dictionary, marker_id, 60)
    cam = np.rot90(cv2.aruco.generateImageMarker(dictionary, 5, 60), quarter_turns)
    image[30:90, 130:190] = cam  # np.rot90 turns counter-clockwise as seen
    return cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)


def test_tag_angle_against_the_datum_tags(tmp_path, rng) -> None:
    path = tmp_path / "three.avi"
    with VideoWriter(path, 10.0, (320, 240), codec="MJPG") as writer:
        for k in range(4):
            noisy = _three_tags(k).astype(float) + rng.normal(0, 2.0, (240, 320, 3))
            writer.write(np.clip(noisy, 0, 255).astype(np.uint8))
    result = track_video(path, TrackConfig(markers="aruco", cam_id=5, datum_ids=(1, 2)))
    assert result.names == ("cam", "datum_0", "datum_1")
    np.testing.assert_allclose(
        np.degrees(result.angle), [0.0, 90.0, 180.0, 270.0], atol=QUARTER_TURN_DEG
    )


def test_datum_direction_is_subtracted() -> None:
    estimator = FiducialAngleEstimator()
    # datum from (0, 0) to (10, -10): 45 degrees as seen; a tag at 60 degrees is 15 above it
    angle, sigma = estimator.update(
        0.0, np.radians(60.0), 1e-3, (np.array([0.0, 0.0]), np.array([10.0, -10.0]))
    )
    assert np.degrees(angle) == pytest.approx(15.0)
    assert sigma > 1e-3


def test_wrong_dictionary_names_the_one_found(tmp_path, rng) -> None:
    scene = Scene()
    truth = render_fiducial_video(
        tmp_path / "tag.mp4", np.zeros(3), scene, Degradations(noise_sigma=2.0), rng
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TrackingWarning)
        with pytest.raises(
            MarkerKindError,
            match=r"expected fiducials of DICT_6X6_250, found "
            r"fiducials of DICT_4X4_50 \(ids \[7\]\)",
        ):
            track_video(truth.path, TrackConfig(markers="aruco", dictionary="DICT_6X6_250"))


# The fused sheet on the same 320x240 clips as one tag (42 px tags): 0.065 deg RMS and 0.32 deg
# at worst measured (seed 0), against 0.10 deg RMS for tag 1 alone; the one-tag bounds hold.
SHEET_RMS_DEG = FIDUCIAL_RMS_DEG
SHEET_MAX_DEG = FIDUCIAL_MAX_DEG
# Sigma from the fit residual (floored at pixel quantisation) is conservative here: 98 % of
# the errors within 2 sigma measured; 90 % is the coverage target.
WITHIN_TWO_SIGMA = 0.9
# Which tags are covered, 10 frames each: all seen, the reference hidden, one left, a pair...
COVERED = [(), (1,), (1, 2, 3), (2, 4), (1, 2, 4), ()]


def test_a_sheet_of_tags_is_tracked_from_whichever_tags_are_in_view(tmp_path, rng) -> None:
    scene = Scene()
    covered = [frozenset(c) for c in COVERED for _ in range(10)]
    history = smooth_angle_history(len(covered), scene.fps, 0.6)
    truth = render_sheet_video(
        tmp_path / "sheet.mp4",
        history,
        covered,
        scene,
        Degradations(noise_sigma=3.0, jpeg_quality=80),
        rng,
    )
    sheet = track_video(truth.path, TrackConfig(markers="aruco", cam_id=(1, 2, 3, 4)))
    assert sheet.fraction_tracked == 1.0
    err = sheet.angle - truth.angle  # tag 1 is the reference: no offset to remove
    assert np.degrees(np.sqrt(np.mean(err**2))) < SHEET_RMS_DEG
    assert np.degrees(np.max(np.abs(err))) < SHEET_MAX_DEG
    assert np.mean(np.abs(err) < 2.0 * sheet.sigma) >= WITHIN_TWO_SIGMA
    with pytest.warns(TrackingWarning, match=r"tracked 30 of 60 frames"):
        alone = track_video(truth.path, TrackConfig(markers="aruco", cam_id=1))
    np.testing.assert_array_equal(alone.tracked, [1 not in c for c in covered])
