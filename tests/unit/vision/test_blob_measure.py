"""A blob on its own local background: unbiased centroid on sloped or lit surfaces, true sigma."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from support.render import _composite, _rotated, marker_polygons

from vision.blob_measure import measure_blob
from vision.markers import _outer_contours, ink_mask

SIZE = 20.0
SIDE = 72
TRUTH_SUPERSAMPLE = 16  # the render's coverage is exact to ~0.02 px at 16x (support.render)
# Centroid error allowed on a noise-free 20 px marker on a sloping or unevenly lit surface:
# the render's own 0.02 px plus the digitisation of the shape; a darkness-weighted centroid
# is off by 0.1-0.3 px on these surfaces (measured), so 0.05 px tells the two apart.
CENTROID_TOLERANCE_PX = 0.05
# Noise model: RMS of error / sigma over N_PATCHES noisy patches. Its sampling error is
# ~1/sqrt(2 N) (5 % at N = 200); 0.7..1.5 is the range for a true sigma.
N_PATCHES = 200
Z_RMS_RANGE = (0.7, 1.5)
WITHIN_2_SIGMA_MIN = 0.9


def _patch(kind: str, centre, angle: float, *, surface, light=None) -> np.ndarray:
    image = surface.astype(np.float32).copy()
    polys = [
        (_rotated(p, angle, np.asarray(centre)), f) for p, f in marker_polygons(kind, SIZE, False)
    ]
    _composite(image, polys, 40.0, TRUTH_SUPERSAMPLE)
    if light is not None:
        image *= light
    return image


def _measure(image: np.ndarray):
    gray = np.clip(image + 0.5, 0, 255).astype(np.uint8)
    contours = _outer_contours(ink_mask(gray, SIZE))
    contour = max(contours, key=cv2.contourArea)
    return measure_blob(gray, contour, cv2.boundingRect(contour))


def _darkness_weighted(image: np.ndarray, background: float) -> np.ndarray:
    """The plain estimate this module replaces: weights background - I over the whole patch."""
    weight = np.maximum(background - image, 0.0)
    weight[weight < 15.0] = 0.0
    m = cv2.moments(weight.astype(np.float32))
    return np.array([m["m10"] / m["m00"], m["m01"] / m["m00"]])


@pytest.mark.parametrize("kind", ["circle", "cross", "square"])
def test_centroid_is_unbiased_on_a_sloping_surface(kind, rng) -> None:
    yy, xx = np.mgrid[0:SIDE, 0:SIDE].astype(np.float32)
    surface = 150.0 + 0.5 * (xx - SIDE / 2) + 0.3 * (yy - SIDE / 2)  # a shaded table
    centre = SIDE / 2 + rng.uniform(-0.5, 0.5, 2)
    image = _patch(kind, centre, rng.uniform(0, np.pi), surface=surface)
    blob = _measure(image)
    assert np.hypot(blob.x - centre[0], blob.y - centre[1]) < CENTROID_TOLERANCE_PX
    plain = _darkness_weighted(image, 150.0)
    assert np.hypot(*(plain - centre)) > 2 * CENTROID_TOLERANCE_PX  # the bias this removes


def test_centroid_is_unbiased_under_a_light_gradient(rng) -> None:
    yy, xx = np.mgrid[0:SIDE, 0:SIDE].astype(np.float32)
    light = 1.0 + 0.3 * (xx - SIDE / 2) / SIDE  # +-15 % across the patch: ink and table alike
    centre = SIDE / 2 + rng.uniform(-0.5, 0.5, 2)
    image = _patch("square", centre, 0.4, surface=np.full((SIDE, SIDE), 170.0), light=light)
    blob = _measure(image)
    assert np.hypot(blob.x - centre[0], blob.y - centre[1]) < CENTROID_TOLERANCE_PX


def test_sigma_describes_the_centroid_error_under_noise_and_texture(rng) -> None:
    z = []
    for k in range(N_PATCHES):
        kind = ("circle", "cross", "square")[k % 3]
        texture = cv2.GaussianBlur(rng.standard_normal((SIDE, SIDE)).astype(np.float32), (0, 0), 3)
        surface = 140.0 + 6.0 * texture / texture.std()  # a mottled table
        centre = SIDE / 2 + rng.uniform(-0.5, 0.5, 2)
        image = _patch(kind, centre, rng.uniform(0, np.pi), surface=surface)
        image = cv2.GaussianBlur(image, (0, 0), 0.8) + rng.normal(0, 5.0, image.shape)
        blob = _measure(image)
        z.extend([(blob.x - centre[0]) / blob.sigma_px, (blob.y - centre[1]) / blob.sigma_px])
    z = np.array(z)
    assert Z_RMS_RANGE[0] < np.sqrt(np.mean(z**2)) < Z_RMS_RANGE[1]
    assert np.mean(np.abs(z) < 2.0) >= WITHIN_2_SIGMA_MIN


def test_a_blob_no_darker_than_its_surround_is_none() -> None:
    image = np.full((40, 40), 120, np.uint8)
    image[15:25, 15:25] = 200  # a light patch: no ink
    contour = np.array([[15, 15], [24, 15], [24, 24], [15, 24]], np.int32).reshape(-1, 1, 2)
    assert measure_blob(image, contour, (15, 15, 10, 10)) is None


@pytest.mark.parametrize("kind", ["circle", "cross", "square"])
def test_contrast_floor_only_cuts_short_the_blobs_below_it(kind, rng) -> None:
    """Below the floor a blob comes back unfinished, with a contrast no lower than the finished
    one's (an upper bound); at or under its contrast the floor changes nothing."""
    yy, xx = np.mgrid[0:SIDE, 0:SIDE].astype(np.float32)
    surface = 150.0 + 0.5 * (xx - SIDE / 2) + 0.3 * (yy - SIDE / 2)
    image = _patch(
        kind, SIDE / 2 + rng.uniform(-0.5, 0.5, 2), rng.uniform(0, np.pi), surface=surface
    )
    image += rng.normal(0.0, 3.0, image.shape)
    gray = np.clip(image + 0.5, 0, 255).astype(np.uint8)
    contour = max(_outer_contours(ink_mask(gray, SIZE)), key=cv2.contourArea)
    box = cv2.boundingRect(contour)
    full = measure_blob(gray, contour, box)
    same = measure_blob(gray, contour, box, contrast_floor=(0.5 * full.contrast, 1.0))
    assert (same.x, same.y, same.sigma_px, same.contrast) == (
        full.x,
        full.y,
        full.sigma_px,
        full.contrast,
    )
    cut = measure_blob(gray, contour, box, contrast_floor=(10.0 * full.contrast, 0.0))
    assert np.isnan(cut.x) and np.isnan(cut.sigma_px)
    assert full.contrast <= cut.contrast < 10.0 * full.contrast
    np.testing.assert_array_equal(cut.contour, full.contour)
    cut_by_noise = measure_blob(gray, contour, box, contrast_floor=(0.0, 1e6))
    assert np.isnan(cut_by_noise.x)
