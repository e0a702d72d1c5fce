"""Compiled numerics of the shape classes (``vision.markers``): the circle fit of a contour
and the Gaussian class model.

A marker's contour has some 100-200 points and the class model five features: as numpy calls
they cost more in call overhead than in arithmetic (shape_features went from 136 to 57 us and
classify_features from 29 to 8 us per marker, measured in one instrumented run of the bench
clip), as compiled loops a few microseconds.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from vision.blob_kernel import solve_3x3


@njit(cache=True, nogil=True)
def circle_fit_rms(points: np.ndarray) -> tuple[bool, float, float, float, float]:
    """Algebraic (Kasa) circle fit x^2 + y^2 = 2 a x + 2 b y + c of an OpenCV contour
    (n, 1, 2) and the RMS of its points' radial residuals.

    Returns (ok, centre x, centre y, radius, RMS radial residual / radius); coordinates are
    centred on the points' mean for the sums (the fit on raw frame coordinates loses digits to
    x^2 ~ 1e6). False when the points span no circle.
    """
    n = points.shape[0]
    mx = my = 0.0
    for k in range(n):
        mx += points[k, 0, 0]
        my += points[k, 0, 1]
    mx, my = mx / n, my / n
    sxx = sxy = syy = sx = sy = sxz = syz = sz = 0.0
    for k in range(n):
        x, y = points[k, 0, 0] - mx, points[k, 0, 1] - my
        z = x * x + y * y
        sxx += x * x
        sxy += x * y
        syy += y * y
        sx += x
        sy += y
        sxz += x * z
        syz += y * z
        sz += z
    ok, a, b, c = solve_3x3(
        4.0 * sxx, 4.0 * sxy, 2.0 * sx, 4.0 * syy, 2.0 * sy, float(n), 2.0 * sxz, 2.0 * syz, sz
    )
    if not ok:
        return False, 0.0, 0.0, 0.0, 0.0
    radius = np.sqrt(max(c + a * a + b * b, 1e-9))
    square = 0.0
    for k in range(n):
        x, y = points[k, 0, 0] - mx - a, points[k, 0, 1] - my - b
        residual = np.sqrt(x * x + y * y) - radius
        square += residual * residual
    return True, a + mx, b + my, radius, np.sqrt(square / n) / radius


@njit(cache=True, nogil=True)
def class_scores(
    features: np.ndarray, means: np.ndarray, inverses: np.ndarray, logdets: np.ndarray
) -> tuple[int, float, float]:
    """Quadratic discriminant of a feature vector (m,) against k Gaussian classes (means (k,
    m), inverse covariances (k, m, m), log-determinants (k,)): (likeliest class, its squared
    Mahalanobis distance, its posterior probability with equal priors)."""
    k, m = means.shape
    log_like = np.empty(k)
    distance = np.empty(k)
    d = np.empty(m)
    for c in range(k):
        for i in range(m):
            d[i] = features[i] - means[c, i]
        total = 0.0
        for i in range(m):
            row = 0.0
            for j in range(m):
                row += inverses[c, i, j] * d[j]
            total += d[i] * row
        distance[c] = total
        log_like[c] = -0.5 * (total + logdets[c])
    best = int(np.argmax(log_like))
    norm = 0.0
    for c in range(k):
        norm += np.exp(log_like[c] - log_like[best])
    return best, distance[best], 1.0 / norm
