"""Drawn-marker detection: shape classes and sub-pixel centroids (fiducials: test_fiducials.py)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from support.render import _composite, _rotated, marker_polygons

from vision.errors import TrackConfigError
from vision.markers import detect_shapes

# Centroid error of a 14-18 px marker drawn with coverage at 32x, no noise: the render is exact
# to ~0.02 px there (its error halves with each doubling of the supersampling, measured), so
# this bounds the detector's own error.
CENTROID_TOLERANCE_PX = 0.05
TRUTH_SUPERSAMPLE = 32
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


def test_detections_carry_a_sigma_and_a_contrast() -> None:
    found = detect_shapes(_canvas("cross", (32.0, 32.0)), SIZE)
    assert found[0].sigma_px > 0 and found[0].contrast == pytest.approx(180.0, rel=0.05)
