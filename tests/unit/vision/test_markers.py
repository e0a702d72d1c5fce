"""Marker detection: shape classes, sub-pixel centroids, fiducial corners and in-plane angle."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import yaml
from support.render import _composite, _rotated, marker_polygons

from vision.errors import TrackConfigError
from vision.markers import (
    detect_fiducials,
    detect_shapes,
    fiducial_angle,
    make_fiducial_detector,
)

# Centroid error of a 14-18 px marker drawn with coverage at 32x, no noise: the render is exact
# to ~0.02 px there (its error halves with each doubling of the supersampling, measured), so
# this bounds the detector's own error.
CENTROID_TOLERANCE_PX = 0.05
TRUTH_SUPERSAMPLE = 32
# Corners against the original ArUco library (expected.yml of paroj_aruco): OpenCV's contour
# refinement differs by 0.12 px RMS, 0.46 px at worst (measured); the corner-window method by 1 px.
CORNER_RMS_TOLERANCE_PX = 0.2
CORNER_MAX_TOLERANCE_PX = 0.6
SIZE = 14.0


def _canvas(kind: str, centre, angle: float = 0.3, outlined: bool = False) -> np.ndarray:
    image = np.full((64, 64), 210.0, np.float32)
    polys = [
        (_rotated(p, angle, np.asarray(centre)), f)
        for p, f in marker_polygons(kind, SIZE, outlined)
    ]
    _composite(image, polys, 30.0, TRUTH_SUPERSAMPLE)
    return np.clip(image + 0.5, 0, 255).astype(np.uint8)


@pytest.mark.parametrize("outlined", [False, True])
@pytest.mark.parametrize("kind", ["circle", "cross", "square"])
def test_each_shape_is_classified_with_a_subpixel_centroid(kind, outlined, rng) -> None:
    size = SIZE if not outlined else 18.0
    for _ in range(5):
        centre = 32.0 + rng.uniform(-0.5, 0.5, 2)
        image = np.full((64, 64), 210.0, np.float32)
        polys = [
            (_rotated(p, rng.uniform(0, np.pi), centre), f)
            for p, f in marker_polygons(kind, size, outlined)
        ]
        _composite(image, polys, 30.0, TRUTH_SUPERSAMPLE)
        found = detect_shapes(np.clip(image + 0.5, 0, 255).astype(np.uint8), size)
        assert [d.kind for d in found] == [kind]
        assert np.hypot(found[0].x - centre[0], found[0].y - centre[1]) < CENTROID_TOLERANCE_PX


def test_offset_gives_frame_coordinates() -> None:
    image = _canvas("circle", (30.25, 33.5))
    found = detect_shapes(image[10:60, 5:60], SIZE, offset=(5.0, 10.0))
    assert found[0].x == pytest.approx(30.25, abs=CENTROID_TOLERANCE_PX)
    assert found[0].y == pytest.approx(33.5, abs=CENTROID_TOLERANCE_PX)


def test_a_marker_cut_by_the_border_is_ignored() -> None:
    image = _canvas("square", (32.0, 32.0))
    assert detect_shapes(image[:, :34], SIZE) == []  # half a square would bias the centroid


def test_other_blobs_are_not_markers() -> None:
    image = np.full((64, 96), 210, np.uint8)
    cv2.rectangle(image, (10, 20), (50, 30), 30, -1)  # a bar, aspect 4
    cv2.circle(image, (75, 32), 2, 30, -1)  # a speck, far below the marker size
    assert detect_shapes(image, SIZE) == []


def test_marker_size_must_be_positive() -> None:
    with pytest.raises(TrackConfigError, match="marker_size must be positive"):
        detect_shapes(np.zeros((8, 8), np.uint8), 0.0)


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


# The issue's follower squares: 20 px, filled, on a mottled table (+-18 grey levels around
# 110), blur 0.8 px, noise 5; the old rules called a fifth of them crosses. Each is drawn with
# its own mottle, orientation and noise; all must be squares.
ISSUE_SQUARES = 30


def test_noisy_edged_squares_on_a_mottled_table_are_squares(rng) -> None:
    for _ in range(ISSUE_SQUARES):
        mottle = cv2.GaussianBlur(rng.standard_normal((64, 64)).astype(np.float32), (0, 0), 6)
        image = 110.0 + 7.0 * mottle / mottle.std()
        centre = 32.0 + rng.uniform(-0.5, 0.5, 2)
        polys = [
            (_rotated(p, rng.uniform(0, np.pi), centre), f)
            for p, f in marker_polygons("square", 20.0, False)
        ]
        _composite(image, polys, 30.0)
        image = cv2.GaussianBlur(image, (0, 0), 0.8) + rng.normal(0.0, 5.0, image.shape)
        found = detect_shapes(np.clip(image + 0.5, 0, 255).astype(np.uint8), 20.0)
        assert [d.kind for d in found] == ["square"]


def test_a_square_on_a_follower_darker_than_the_table_is_found() -> None:
    # the table 152, the follower body 131, the ink 50 (a corpus clip the first threshold
    # took as one blob with the body)
    image = np.full((120, 140), 152.0, np.float32)
    image[25:95, 30:110] = 131.0
    polys = [
        (_rotated(p, 0.2, np.array([70.0, 60.0])), f)
        for p, f in marker_polygons("square", 28.0, False)
    ]
    _composite(image, polys, 50.0)
    found = detect_shapes(np.clip(image + 0.5, 0, 255).astype(np.uint8), 28.0)
    assert [d.kind for d in found] == ["square"]
    assert np.hypot(found[0].x - 70.0, found[0].y - 60.0) < CENTROID_TOLERANCE_PX


def test_detections_carry_a_sigma_and_a_contrast() -> None:
    found = detect_shapes(_canvas("cross", (32.0, 32.0)), SIZE)
    assert found[0].sigma_px > 0 and found[0].contrast == pytest.approx(180.0, rel=0.05)
