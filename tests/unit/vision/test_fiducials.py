"""Fiducial detection: corners against the original ArUco library, and the in-plane angle."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import yaml
from support.render import _rotated

from vision.errors import TrackConfigError
from vision.fiducials import detect_fiducials, fiducial_angle, make_fiducial_detector

# Corners against the original ArUco library (expected.yml of paroj_aruco): OpenCV's contour
# refinement differs by 0.12 px RMS, 0.46 px at worst (measured); the corner-window method by 1 px.
CORNER_RMS_TOLERANCE_PX = 0.2
CORNER_MAX_TOLERANCE_PX = 0.6


def test_unknown_dictionary_is_named() -> None:
    with pytest.raises(TrackConfigError, match="unknown marker dictionary 'DICT_NOPE'"):
        make_fiducial_detector("DICT_NOPE")


@pytest.mark.parametrize("degrees", [0.0, 37.0, 90.0, 179.0, -120.0])
def test_fiducial_angle_is_counter_clockwise_as_seen(degrees: float) -> None:
    theta = np.radians(degrees)
    # OpenCV corner order (top-left, top-right, bottom-right, bottom-left) of an upright square,
    # turned by theta counter-clockwise as seen (y down)
    local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float) * 20.0
    corners = _rotated(local, theta, np.array([100.0, 100.0]))
    angle, sigma = fiducial_angle(corners)
    assert np.angle(np.exp(1j * (angle - theta))) == pytest.approx(0.0, abs=1e-12)
    assert sigma > 0


def test_aruco_corners_match_the_reference_file(aruco_single) -> None:
    image = cv2.imread(str(aruco_single / "image-test.png"), cv2.IMREAD_GRAYSCALE)
    text = (aruco_single / "expected.yml").read_text().split("\n", 1)[1]  # drop "%YAML:1.0"
    expected = {m["id"]: np.array(m["corners"]) for m in yaml.safe_load(text)["Markers"]}
    found = detect_fiducials(image, make_fiducial_detector("DICT_ARUCO_ORIGINAL"))
    assert sorted(d.marker_id for d in found) == sorted(expected) == [101, 601, 701, 801, 901, 1001]
    diff = np.concatenate([d.corners - expected[d.marker_id] for d in found])
    assert np.sqrt(np.mean(diff**2)) < CORNER_RMS_TOLERANCE_PX
    assert np.abs(diff).max() < CORNER_MAX_TOLERANCE_PX
