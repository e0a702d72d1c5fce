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
SHAPE_LEVELS = (0.5, 0.25)
SHAPE_AREA_MIN = 0.6
_CLOSE = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
_KERNELS = {r: cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1,) * 2) for r in range(1, 9)}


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


def solve_least_squares(design: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Least-squares solution by the normal equations (a tenth of lstsq's cost on a few
    hundred rows of 3 or 4 columns), by lstsq when they are singular."""
    try:
        return np.linalg.solve(design.T @ design, design.T @ target)
    except np.linalg.LinAlgError:
        return np.linalg.lstsq(design, target, rcond=None)[0]


def solve_3x3(normal: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
    """Solution of a symmetric 3 x 3 system by Cramer's rule (np.linalg.solve's call costs
    more than the arithmetic), or None when it is singular to working precision."""
    (a, b, c), (_, e, f), (_, _, i) = normal.tolist()
    p, q, r = rhs.tolist()
    co_a, co_b, co_c = e * i - f * f, c * f - b * i, b * f - c * e
    det = a * co_a + b * co_b + c * co_c
    if not abs(det) > 1e-12 * abs(a * e * i):
        return None
    return (
        np.array(
            [
                co_a * p + co_b * q + co_c * r,
                co_b * p + (a * i - c * c) * q + (b * c - a * f) * r,
                co_c * p + (b * c - a * f) * q + (a * e - b * b) * r,
            ]
        )
        / det
    )


def _median(values: np.ndarray) -> float:
    """Median of a non-empty array by a partial sort (np.median's overhead is larger)."""
    half = values.size // 2
    if values.size % 2:
        return float(np.partition(values, half)[half])
    lower, upper = np.partition(values, [half - 1, half])[half - 1 : half + 1]
    return 0.5 * (float(lower) + float(upper))


def _plane_image(coef: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The plane a + b x + c y over an image of ``shape`` (float32)."""
    gx = np.arange(shape[1], dtype=np.float32)[None, :]
    gy = np.arange(shape[0], dtype=np.float32)[:, None]
    return (np.float32(coef[0]) + np.float32(coef[1]) * gx) + np.float32(coef[2]) * gy


def _ring_plane(patch: np.ndarray, ring: np.ndarray) -> tuple[np.ndarray, float, float] | None:
    """Least-squares plane a + b x + c y through the ring pixels, refitted without outliers.

    Returns the coefficients, the robust scatter of the kept residuals [grey levels] and the
    median of all the ring's residuals; None when the ring spans no plane.
    """
    ys, xs = np.nonzero(ring)
    values = patch[ring].astype(np.float64)  # row-major order, as np.nonzero's
    design = np.empty((3, xs.size))  # rows 1, x, y: the normal equations are design @ design.T
    design[0], design[1], design[2] = 1.0, xs, ys
    kept, inliers = design, slice(None)
    for refit in (False, True):
        coef = solve_3x3(kept @ design.T, kept @ values)
        if coef is None:
            return None
        residual = values - coef @ design
        magnitude = np.abs(residual)
        scatter = max(1.4826 * _median(magnitude[inliers] if refit else magnitude), NOISE_FLOOR)
        if refit:
            break
        inliers = magnitude <= RING_CLIP * scatter
        count = int(np.count_nonzero(inliers))
        if count == values.size or count < RING_MIN_PIXELS:
            break  # nothing to leave out (the usual case), or too little left
        kept = design * inliers  # the outliers' columns zeroed: left out of the sums
    return coef, scatter, _median(residual)


def _correlation_gain(residual: np.ndarray, ring: np.ndarray, centre: float) -> float:
    """Variance gain of a smooth weighted sum of noise correlated like the ring's residuals.

    For noise with a one-pixel correlation rho along x and y (AR(1) in each), the variance of a
    slowly varying weighted sum is that of white noise times (1 + rho) / (1 - rho) per axis;
    rho is measured along x and taken for y too (blur, texture and compression are about
    isotropic). Blurred texture, compression and demosaicing correlate neighbouring pixels;
    sensor noise added after the optics does not. ``centre`` is the median residual of the ring.
    """
    weight = ring.view(np.uint8)
    wa, wb = weight[:, 1:], weight[:, :-1]  # neighbours along x; y is taken as alike (isotropic)
    pairs = cv2.countNonZero(cv2.bitwise_and(wa, wb))
    if pairs < RING_MIN_PIXELS:
        return 1.0
    # products and squares over the pairs whose two pixels are both in the ring (r is zero
    # off the ring, so a product of neighbours counts only such pairs)
    r = (residual - np.float32(centre)) * weight
    ra, rb = r[:, 1:], r[:, :-1]
    uv = float(np.vdot(ra, rb))
    uu, vv = float(np.vdot(ra * ra, wb)), float(np.vdot(rb * rb, wa))
    rho = min(max(uv / max(np.sqrt(uu * vv), 1e-9), 0.0), RHO_MAX)
    return ((1.0 + rho) / (1.0 - rho)) ** 2


def _shape_contour(
    coverage: np.ndarray, outer: np.ndarray, candidate_area: float, offset: tuple[int, int]
) -> np.ndarray | None:
    """Outer contour of the marker at half coverage (its true edge), in image coordinates.

    A thin, faint outline can fall below half coverage along its sides and break into
    pieces; then a quarter of the coverage is tried, and last the candidate's own contour
    (None) is left to the caller.
    """
    for level in SHAPE_LEVELS:
        shape = ((coverage >= level) & outer).astype(np.uint8)
        # bridge the 1 px gaps of a thin line running diagonally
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
    patch = gray[ya:yb, xa:xb].astype(np.float32)
    mask = np.zeros(patch.shape, np.uint8)
    cv2.drawContours(mask, [contour], -1, 1, -1, offset=(-xa, -ya))
    near_u8 = cv2.dilate(mask, _KERNELS[EDGE_PAD])
    outer_u8 = cv2.dilate(mask, _KERNELS[EDGE_PAD + RING])
    ring = cv2.subtract(outer_u8, near_u8).view(bool)  # outer and not near (0/1 values)
    if cv2.countNonZero(ring.view(np.uint8)) < RING_MIN_PIXELS:
        return None
    fit = _ring_plane(patch, ring)
    if fit is None:
        return None
    coef, noise, ring_centre = fit
    background = _plane_image(coef, patch.shape)
    residual = patch - background
    darkness = -residual
    inside = mask.view(bool)
    values = darkness[inside]
    rank = int(0.9 * (values.size - 1))
    peak = float(np.partition(values, rank)[rank]) if values.size else 0.0
    if peak <= 0.0:
        return None
    core = inside & (darkness >= CORE_FRACTION * peak)
    # one ink level: a plane through the core pixels, tried too, follows the partly covered
    # pixels at the core's rim and moved the centroids more than it helped (patch corpus)
    ink = _median(patch[core])
    # coverage = (background - I) / (background - ink), both local: light multiplies ink and
    # surface alike and a surface's shade adds to the background only, so neither a light
    # gradient nor a shaded table weights one side of the marker more
    depth = np.maximum(background - np.float32(ink), np.float32(1.0))
    coverage = darkness / depth
    floor = max(contrast_floor[0], contrast_floor[1] * noise)
    bound = max(
        float(max(background[0, 0], background[0, -1], background[-1, 0], background[-1, -1]))
        - ink,
        1.0,
    )  # a plane peaks at a corner
    if bound < floor:
        best = _shape_contour(
            coverage, outer_u8.view(bool), float(cv2.countNonZero(mask)), (xa, ya)
        )
        nan = float("nan")
        return Blob(
            x=nan,
            y=nan,
            sigma_px=nan,
            contrast=bound,
            noise=noise,
            ink_area=nan,
            contour=contour if best is None else best,
        )
    near = near_u8.view(bool)
    weight = np.clip(coverage, 0.0, 1.0) * near_u8
    moments = cv2.moments(weight)
    mass = moments["m00"]
    if mass <= 0.0:
        return None
    cx, cy = moments["m10"] / mass, moments["m01"] / mass
    # noise enters through the pixels whose weight is not clipped at full coverage; their
    # spread about the centroid, sum (x - cx)^2 + (y - cy)^2, from the free mask's moments
    free = cv2.moments((near & (coverage < 1.0)).view(np.uint8), binaryImage=True)
    spread = (
        free["m20"] + free["m02"] - 2.0 * (cx * free["m10"] + cy * free["m01"])
        + (cx * cx + cy * cy) * free["m00"]
    )  # fmt: skip
    contrast = float(
        depth[min(int(round(cy)), depth.shape[0] - 1), min(int(round(cx)), depth.shape[1] - 1)]
    )
    variance = (noise / contrast) ** 2 * max(spread, 0.0) / (2.0 * mass**2)
    variance *= _correlation_gain(residual, ring, ring_centre)
    variance += SIGMA_FLOOR_PX**2
    best = _shape_contour(coverage, outer_u8.view(bool), float(cv2.countNonZero(mask)), (xa, ya))
    if best is None:
        best = contour
    return Blob(
        x=xa + cx,
        y=ya + cy,
        sigma_px=float(np.sqrt(variance)),
        contrast=contrast,
        noise=noise,
        ink_area=mass,
        contour=best,
    )
