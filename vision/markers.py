"""Marker detection on one image: drawn shapes by contour geometry (fiducials: vision.fiducials).

Pure functions of an image array; nothing here opens a file. Coordinates are image pixels
(x right, y down) of the full frame, with ``offset`` added when a sub-image is given.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vision.errors import TrackConfigError

CIRCLE, CROSS, SQUARE = "circle", "cross", "square"

# Area / min-area-rectangle area ("rect fill"): square 1, disc pi/4, cross with arms a third of
# its span 5/9. Area / min-enclosing-circle area ("disc fill"): disc 1, square and cross 2/pi.
# Class limits sit half-way between prototypes; blur rounds square corners, so squares are told
# from discs by the disc fill (which blur hardly moves for a disc), not by the rect fill.
DISC_FILL_CIRCLE_MIN = 0.82
RECT_FILL_SQUARE_MIN = 0.80
# Area / convex-hull area: discs and squares are convex (1, but a 14 px square turned by ~10
# degrees has a jagged pixel contour: 0.91 measured), an ideal cross 5/7, which 1 px of blur
# raises to 0.84 at 14 px. The limit sits between the two.
SOLIDITY_CONVEX_MIN = 0.88
RECT_FILL_CROSS = (0.40, 0.86)
# Blur makes a small cross nearly convex (solidity 0.89, rect fill 0.83 at 1 px blur on 14 px):
# its inner corners still notch the hull by >= 0.089 sizes, a jagged or blurred square's by
# <= 0.066 (sharp) to 0.09 (1.5 px blur), measured; only blobs with rect fill under
# RECT_FILL_SQUARE_SURE (squares fill >= 0.88) are asked.
DEFECT_CROSS = 0.08
RECT_FILL_SQUARE_SURE = 0.88
# A drawn marker is about as wide as it is tall; a rectangle of aspect > 1.35 is something else.
ASPECT_MAX = 1.35
# Adaptive threshold: a pixel is ink when darker than its neighbourhood mean by this [grey levels].
INK_CONTRAST = 12
# Ring of pixels [px] around a contour used for the intensity-weighted sub-pixel centroid.
CENTROID_PAD = 2
_CENTROID_KERNEL = np.ones((2 * CENTROID_PAD + 1,) * 2, np.uint8)


@dataclass(frozen=True, kw_only=True)
class Detection:
    """One marker candidate in one frame."""

    kind: str  # "circle", "cross", "square" or "fiducial"
    x: float  # sub-pixel centroid [px]
    y: float  # [px]
    area: float  # contour area [px^2]
    size: float  # side of the min-area rectangle, mean of both [px]
    quality: float  # 0..1: how closely the geometry matches the ideal shape
    marker_id: int = -1  # fiducial id, -1 for drawn shapes
    corners: np.ndarray | None = None  # fiducial corners (4, 2) [px], OpenCV order


def _defect_depth(contour: np.ndarray) -> float:
    """Deepest notch of a contour below its convex hull [px] (a cross's inner corners)."""
    if len(contour) < 4:
        return 0.0
    hull = cv2.convexHull(contour, returnPoints=False)
    try:
        defects = cv2.convexityDefects(contour, hull)
    except cv2.error:  # self-intersecting pixel contours
        return 0.0
    return 0.0 if defects is None or defects.size == 0 else float(defects[..., 3].max()) / 256.0


def _unit(value: float) -> float:
    """``value`` clipped to 0..1 (np.clip costs more than the rest of a scalar's work)."""
    return float(min(max(value, 0.0), 1.0))


def _classify(
    contour: np.ndarray, area: float, size: float, *, sides: tuple[float, float]
) -> tuple[str | None, float]:
    """Return (kind, quality in 0..1) of a contour from its fills, solidity, notches and aspect.

    ``sides`` are the sides of the contour's min-area rectangle [px].
    """
    rw, rh = sides
    _, radius = cv2.minEnclosingCircle(contour)
    hull = cv2.contourArea(cv2.convexHull(contour))
    if rw <= 0 or rh <= 0 or hull <= 0 or max(rw, rh) / min(rw, rh) > ASPECT_MAX:
        return None, 0.0
    rect_fill, disc_fill, solidity = area / (rw * rh), area / (np.pi * radius**2), area / hull
    lo, hi = RECT_FILL_CROSS
    notched = rect_fill < RECT_FILL_SQUARE_SURE and _defect_depth(contour) >= DEFECT_CROSS * size
    if solidity >= SOLIDITY_CONVEX_MIN and not notched:
        if disc_fill >= DISC_FILL_CIRCLE_MIN:
            # a digitised disc fills ~0.95 of its enclosing circle
            return CIRCLE, _unit((disc_fill - DISC_FILL_CIRCLE_MIN) / 0.13)
        if rect_fill >= RECT_FILL_SQUARE_MIN:
            return SQUARE, _unit((rect_fill - RECT_FILL_SQUARE_MIN) / 0.15)
        return None, 0.0
    if lo <= rect_fill <= hi and disc_fill < DISC_FILL_CIRCLE_MIN:
        return CROSS, _unit(1.0 - abs(solidity - 5.0 / 7.0) / 0.25)
    return None, 0.0


def _median_u8(values: np.ndarray) -> float:
    """Median of a non-empty uint8 array (a partial sort: np.median's overhead is larger)."""
    middle = [(values.size - 1) // 2, values.size // 2]
    lower, upper = np.partition(values, middle)[middle]
    return 0.5 * (int(lower) + int(upper))


def _weighted_centroid(
    gray: np.ndarray, contour: np.ndarray, box: tuple[int, int, int, int]
) -> tuple[float, float] | None:
    """Darkness-weighted centroid inside the contour dilated by CENTROID_PAD pixels.

    ``box`` is the contour's bounding rectangle (x, y, width, height) [px].
    """
    x0, y0, w, h = box
    pad = CENTROID_PAD + 1
    xa, ya = max(x0 - pad, 0), max(y0 - pad, 0)
    xb, yb = min(x0 + w + pad, gray.shape[1]), min(y0 + h + pad, gray.shape[0])
    patch = gray[ya:yb, xa:xb]
    mask = np.zeros(patch.shape, np.uint8)
    cv2.drawContours(mask, [contour], -1, 255, -1, offset=(-xa, -ya))
    outside = cv2.dilate(mask, _CENTROID_KERNEL) == 0
    ring = patch[outside]
    if ring.size == 0:
        return None
    weight = np.maximum(_median_u8(ring) - patch.astype(np.float32), 0.0)
    weight[outside] = 0.0
    moments = cv2.moments(weight)
    if moments["m00"] <= 0.0:
        return None
    return xa + moments["m10"] / moments["m00"], ya + moments["m01"] / moments["m00"]


def _touches_border(box: tuple[int, int, int, int], shape: tuple[int, ...]) -> bool:
    """A blob cut by the (sub-)image border is partial: its centroid would be biased."""
    x, y, w, h = box
    return x <= 0 or y <= 0 or x + w >= shape[1] or y + h >= shape[0]


def ink_mask(gray: np.ndarray, marker_size: float) -> np.ndarray:
    """Binary mask of pixels darker than their neighbourhood (robust to uneven light)."""
    block = int(2 * round(1.5 * marker_size) + 1)
    return cv2.adaptiveThreshold(
        gray, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, max(block, 3), INK_CONTRAST
    )


def _outer_contours(mask: np.ndarray) -> list[np.ndarray]:
    """Outer boundaries of the ink regions, leaving out those of fewer than 3 vertices (0 px^2).

    CCOMP puts every outer boundary at the top level, so a marker inside a hole of another ink
    region (the dark table around the cam) is still one; holes (parent >= 0) are left out.
    """
    contours, hierarchy = cv2.findContours(mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
    if hierarchy is None:
        return []
    return [contours[i] for i in np.flatnonzero(hierarchy[0, :, 3] < 0) if len(contours[i]) > 2]


def detect_shapes(
    gray: np.ndarray,
    marker_size: float,
    offset: tuple[float, float] = (0.0, 0.0),
) -> list[Detection]:
    """Find drawn circles, crosses and squares (filled or outlined) in a grey image.

    Parameters
    ----------
    gray : 2-D uint8 image (or a sub-image of a frame).
    marker_size : expected marker side [px]; blobs outside 0.5..2 times it are ignored.
    offset : (x, y) [px] of the sub-image's top-left corner in the frame.

    Returns
    -------
    list of Detection, centroids in frame coordinates.
    """
    if marker_size <= 0:
        raise TrackConfigError(f"marker_size must be positive [px], found {marker_size}")
    lo, hi = (0.5 * marker_size) ** 2 * 0.5, (2.0 * marker_size) ** 2
    found = []
    for contour in _outer_contours(ink_mask(gray, marker_size)):
        area = cv2.contourArea(contour)
        if not lo <= area <= hi:
            continue
        box = cv2.boundingRect(contour)
        if _touches_border(box, gray.shape):
            continue
        sides = cv2.minAreaRect(contour)[1]
        kind, quality = _classify(contour, area, marker_size, sides=sides)
        if kind is None:
            continue
        centre = _weighted_centroid(gray, contour, box)
        if centre is None:
            continue
        x, y, side = centre[0] + offset[0], centre[1] + offset[1], 0.5 * (sides[0] + sides[1])
        found.append(Detection(kind=kind, x=x, y=y, area=area, size=side, quality=quality))
    return found
