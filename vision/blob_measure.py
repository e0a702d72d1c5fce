"""One dark blob measured against its own local background: contrast, centroid, its noise, shape.

A marker is seen as ink (dark) on a surface whose grey level varies across the frame (uneven
light, a mottled or textured table, the cam's edge nearby). The background under the marker is
modelled as a plane fitted, with outliers rejected, to a ring of pixels just outside it; the
blob's darkness below that plane, clipped to its own contrast, is its ink coverage. From it:

* the centroid, weighted by coverage (a plain darkness-weighted centroid on a sloping
  background is pulled towards the darker side: 0.2 px for a 20 px marker on a slope of
  0.36 grey levels per pixel, which the plane removes);
* the centroid's 1-sigma, propagated from the ring's residual scatter (pixel noise plus the
  texture the plane does not follow) through the weights of the unsaturated pixels;
* the shape: the coverage thresholded at one half, i.e. at the marker's own edge, whatever the
  contrast and the light.

Pure numerics on an image array.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vision.blob_kernel import NO_BLOB, UNFINISHED, measure_core

# Pixels [px] around the thresholded blob that still carry its blurred edge (blur sigma up to
# 1.5 px reaches ~2 px) and so enter the centroid.
EDGE_PAD = 2
# Width [px] of the background ring beyond EDGE_PAD.
RING = 3
# Residuals beyond this many robust sigmas are other things in the ring (a neighbour, the cam's
# edge, a hand) and are left out of the background plane.
RING_CLIP = 3.0
# A ring this small cannot give a background plane (3 parameters and a scatter).
RING_MIN_PIXELS = 12
# Floor of the ring scatter [grey levels]: 8-bit quantisation alone gives 1/sqrt(12).
NOISE_FLOOR = 0.5
# The ink's level is taken from the blob's core: the pixels darker than this fraction of its
# 90th-percentile darkness (the flat interior of a filled marker, the line of an outline).
CORE_FRACTION = 0.8

# Largest neighbour correlation of the noise taken at face value (the gain is then 19 per axis).
RHO_MAX = 0.9
# Centroid error [px, per axis] left on noise-free patches of benchmarks/shape_patches.py
# (0.012-0.02 px RMS measured: the render's own coverage error and the shapes' digitisation).
SIGMA_FLOOR_PX = 0.02
# Coverage levels tried for the marker's edge, and the least area, relative to the candidate
# blob's, of an unbroken shape (thresholds of 0.5 and of the candidate differ by < 30 %).
SHAPE_LEVELS = (0.5, 0.25)  # the first is vision.blob_kernel's shape
SHAPE_AREA_MIN = 0.6
_CLOSE = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))


def _ellipse_rows(radius: int) -> np.ndarray:
    """Half-width of each row of OpenCV's elliptic structuring element of that radius (-1: an
    empty row), the form vision.blob_kernel.dilate takes."""
    element = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1,) * 2)
    return np.array([row.sum() // 2 if row.any() else -1 for row in element], dtype=np.int64)


_NEAR_ROWS, _OUTER_ROWS = _ellipse_rows(EDGE_PAD), _ellipse_rows(EDGE_PAD + RING)


@dataclass(frozen=True, kw_only=True)
class Blob:
    """A blob measured on its local background (coordinates of the image given) [px]."""

    x: float  # coverage-weighted centroid [px]
    y: float  # [px]
    sigma_px: float  # 1-sigma of the centroid along any one direction [px], noise model
    contrast: float  # background - ink at the centroid [grey levels]
    noise: float  # scatter of the background ring about its plane [grey levels]
    ink_area: float  # sum of the ink coverage [px^2]
    contour: np.ndarray  # outer contour of the half-coverage shape, image coordinates


def _shape_contour(
    half_shape: np.ndarray,
    coverage: np.ndarray,
    outer: np.ndarray,
    candidate_area: float,
    offset: tuple[int, int],
) -> np.ndarray | None:
    """Outer contour of the marker at half coverage (its true edge), in image coordinates.

    ``half_shape`` is the pixels of ``outer`` at half coverage or more, closed by the 3 x 3
    cross (uint8, vision.blob_kernel.close_cross). A thin, faint outline can fall below half
    coverage along its sides and break into pieces; then a quarter of the coverage is tried,
    and last the candidate's own contour (None) is left to the caller.
    """
    for level in SHAPE_LEVELS:
        if level == 0.5:
            shape = half_shape
        else:  # bridge the 1 px gaps of a thin line running diagonally
            shape = ((coverage >= level) & outer).astype(np.uint8)
            shape = cv2.morphologyEx(shape, cv2.MORPH_CLOSE, _CLOSE)
        contours, _ = cv2.findContours(
            shape, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE, offset=offset
        )
        if contours:
            best = max(contours, key=cv2.contourArea)
            if cv2.contourArea(best) >= SHAPE_AREA_MIN * candidate_area:
                return best
    return None


def measure_blob(
    gray: np.ndarray,
    contour: np.ndarray,
    box: tuple[int, int, int, int],
    *,
    contrast_floor: tuple[float, float] = (0.0, 0.0),
) -> Blob | None:
    """Measure the blob bounded by ``contour`` (its bounding box ``box``) in ``gray``.

    Returns None when the ring is too small (the blob fills its image) or the blob is not
    darker than its background. ``contrast_floor`` = (grey levels, times the ring's noise):
    a blob whose contrast cannot reach the larger of the two anywhere in its patch (the
    background plane's highest corner less the ink) is returned unfinished, with that bound as
    its ``contrast``, its shape, and NaN centroid, sigma and ink area: most blobs of a
    textured table end there, and the caller rejects them as it would the finished blob.
    """
    x0, y0, w, h = box
    pad = EDGE_PAD + RING + 1
    xa, ya = max(x0 - pad, 0), max(y0 - pad, 0)
    xb, yb = min(x0 + w + pad, gray.shape[1]), min(y0 + h + pad, gray.shape[0])
    patch = np.ascontiguousarray(gray[ya:yb, xa:xb])
    mask = np.zeros(patch.shape, np.uint8)
    cv2.drawContours(mask, [contour], -1, 1, -1, offset=(-xa, -ya))
    outcome, cx, cy, sigma, contrast, noise, mass, coverage, half_shape, outer = measure_core(
        patch,
        mask,
        _NEAR_ROWS,
        _OUTER_ROWS,
        float(contrast_floor[0]),
        float(contrast_floor[1]),
        RING_CLIP,
        RING_MIN_PIXELS,
        NOISE_FLOOR,
        CORE_FRACTION,
        RHO_MAX,
        SIGMA_FLOOR_PX,
    )
    if outcome == NO_BLOB:
        return None
    area = float(cv2.countNonZero(mask))
    best = _shape_contour(half_shape, coverage, outer.view(bool), area, (xa, ya))
    if best is None:
        best = contour
    if outcome == UNFINISHED:
        nan = float("nan")
        return Blob(
            x=nan, y=nan, sigma_px=nan, contrast=contrast, noise=noise, ink_area=nan, contour=best
        )
    return Blob(
        x=xa + cx,
        y=ya + cy,
        sigma_px=sigma,
        contrast=contrast,
        noise=noise,
        ink_area=mass,
        contour=best,
    )
