"""Randomized single-marker patches: the corpus on which vision.markers' class limits and the
centroid noise model were measured (see the constants' comments there).

Each patch draws one circle, cross or square (filled or outlined, 12-40 px, any orientation,
sub-pixel position, up to 15 deg of perspective foreshortening) with exact area coverage on a
background chosen at random (plain, gradient, mottled, fine texture), under light that varies
by up to +-15 % across the patch, then Gaussian blur (0-1.5 px), motion blur (0-8 px), pixel
noise (0-8 grey levels) and, for some, JPEG compression. The true centre is known exactly.

    python benchmarks/shape_patches.py [--n 3000] [--seed 1]

prints per class the quantiles of each feature, the classification confusion, and the
centroid error over its predicted sigma (RMS and the fraction within 2 sigma).
"""

from __future__ import annotations

import argparse

import _support  # noqa: F401  (this checkout and tests/ on sys.path)
import cv2
import numpy as np
from support.render import _composite, _rotated, marker_polygons

from vision.blob_measure import measure_blob
from vision.markers import (
    CLASS_FEATURES,
    _outer_contours,
    classify_features,
    ink_mask,
    shape_features,
)

KINDS = ("circle", "cross", "square")
BACKGROUNDS = ("plain", "gradient", "mottled", "texture")


def _smooth_noise(shape, scale: float, rng) -> np.ndarray:
    """Zero-mean noise of unit standard deviation, smooth over ``scale`` px."""
    field = rng.standard_normal(shape).astype(np.float32)
    field = cv2.GaussianBlur(field, (0, 0), scale)
    return field / max(float(field.std()), 1e-6)


def random_patch(rng: np.random.Generator) -> tuple[np.ndarray, dict]:
    """One uint8 patch and its truth (kind, centre, size, ...)."""
    kind = KINDS[rng.integers(3)]
    size = float(rng.uniform(12.0, 40.0))
    outlined = bool(rng.random() < 0.3)
    side = int(np.ceil(size * 3.2)) + 8
    shape = (side, side)
    level = float(rng.uniform(90.0, 220.0))
    style = BACKGROUNDS[rng.integers(len(BACKGROUNDS))]
    image = np.full(shape, level, np.float32)
    if style == "gradient":
        slope = rng.uniform(-0.6, 0.6, 2)
        yy, xx = np.mgrid[0:side, 0:side].astype(np.float32)
        image += slope[0] * (xx - side / 2) + slope[1] * (yy - side / 2)
    elif style == "mottled":
        # "+-18 grey levels" read as about 2.5 standard deviations, with margin: 4-10
        image += rng.uniform(4.0, 10.0) * _smooth_noise(shape, rng.uniform(4.0, 25.0), rng)
    elif style == "texture":
        image += 10.0 * _smooth_noise(shape, rng.uniform(0.7, 2.0), rng)
    centre = side / 2.0 + rng.uniform(-0.5, 0.5, 2)
    angle = float(rng.uniform(0.0, np.pi))
    tilt = np.radians(rng.uniform(0.0, 15.0))
    tilt_dir = rng.uniform(0.0, np.pi)
    c, s = np.cos(tilt_dir), np.sin(tilt_dir)
    rot = np.array([[c, -s], [s, c]])
    squash = rot @ np.diag([1.0, np.cos(tilt)]) @ rot.T
    ink = float(rng.uniform(10.0, min(60.0, level - 40.0)))
    polys = []
    for poly, fill in marker_polygons(kind, size, outlined):
        turned = _rotated(poly, angle, np.zeros(2))
        polys.append(((turned @ squash.T) + centre, fill))
    _composite(image, polys, ink)
    gain = 1.0 + rng.uniform(-0.15, 0.15) * np.linspace(-0.5, 0.5, side, dtype=np.float32)
    image *= gain[None, :] if rng.random() < 0.5 else gain[:, None]
    blur = float(rng.uniform(0.0, 1.5))
    if blur > 0.2:
        image = cv2.GaussianBlur(image, (0, 0), blur)
    motion = float(rng.uniform(0.0, 8.0)) if rng.random() < 0.4 else 0.0
    if motion > 0.5:
        n = int(np.ceil(motion)) * 2 + 1
        kernel = np.zeros((n, n), np.float32)
        d = np.array([np.cos(angle * 2), np.sin(angle * 2)]) * motion / 2
        cv2.line(kernel, tuple((n // 2 - d).astype(int)), tuple((n // 2 + d).astype(int)), 1.0)
        kernel = kernel + kernel[::-1, ::-1]
        kernel /= kernel.sum()
        image = cv2.filter2D(image, -1, kernel)  # symmetric: the centroid does not move
    noise = float(rng.uniform(0.0, 8.0))
    image += noise * rng.standard_normal(shape).astype(np.float32)
    out = np.clip(image + 0.5, 0, 255).astype(np.uint8)
    jpeg = int(rng.integers(50, 96)) if rng.random() < 0.4 else None
    if jpeg is not None:
        out = cv2.imdecode(cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, jpeg])[1], 0)
    truth = dict(kind=kind, size=size, outlined=outlined, style=style, blur=blur, noise=noise,
                 motion=motion, jpeg=jpeg, centre=centre, contrast=level - ink)  # fmt: skip
    return out, truth


def measure(image: np.ndarray, size: float) -> list[tuple]:
    """(blob, features) of each candidate blob of the patch."""
    out = []
    for contour in _outer_contours(ink_mask(image, size)):
        area = cv2.contourArea(contour)
        if not (0.25 * size) ** 2 * 0.5 <= area <= (2.0 * size) ** 2:
            continue
        blob = measure_blob(image, contour, cv2.boundingRect(contour))
        if blob is None or blob.contour is None:
            continue
        out.append((blob, shape_features(blob.contour)))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=3000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--fit", action="store_true", help="print the class model's constants")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    rows = []
    for _ in range(args.n):
        image, truth = random_patch(rng)
        found = measure(image, truth["size"])
        if not found:
            rows.append((truth, None, None))
            continue
        # the candidate nearest the true centre is the marker
        blob, feats = min(found, key=lambda bf: np.hypot(bf[0].x - truth["centre"][0],
                                                          bf[0].y - truth["centre"][1]))  # fmt: skip
        rows.append((truth, blob, feats))
    if args.fit:
        print_class_model(rows)
    report(rows)


def print_class_model(rows) -> None:
    """Per class mean and covariance of vision.markers.CLASS_FEATURES, as Python constants."""
    means, covs = {}, {}
    for kind in KINDS:
        x = np.array(
            [[f[n] for n in CLASS_FEATURES] for t, _, f in rows if f and t["kind"] == kind]
        )
        means[kind] = tuple(round(float(v), 5) for v in x.mean(axis=0))
        covs[kind] = tuple(tuple(float(f"{v:.5g}") for v in row) for row in np.cov(x.T))
    print("CLASS_MEANS =", {k.upper(): v for k, v in means.items()})
    print("CLASS_COVARIANCES =", {k.upper(): v for k, v in covs.items()})


def report(rows) -> None:
    names = None
    for kind in KINDS:
        feats = np.array([list(f.values()) for t, b, f in rows if t["kind"] == kind and f])
        names = [n for t, b, f in rows if f for n in f][: feats.shape[1]]
        print(f"{kind}: {len(feats)} found of {sum(t['kind'] == kind for t, _, _ in rows)}")
        for j, name in enumerate(names):
            q = np.quantile(feats[:, j], [0.0, 0.005, 0.05, 0.5, 0.95, 0.995, 1.0])
            print(f"  {name:12s} " + " ".join(f"{v:7.3f}" for v in q))
    confusion = {}
    for t, _, f in rows:
        got = classify_features(f)[0] if f else "none"
        confusion[(t["kind"], got)] = confusion.get((t["kind"], got), 0) + 1
    print("confusion (true, found): count")
    for key in sorted(confusion, key=str):
        print(f"  {key}: {confusion[key]}")
    z = []
    for t, b, f in rows:
        if b is None or classify_features(f)[0] != t["kind"]:
            continue
        err = np.array([b.x, b.y]) - t["centre"]
        z.append(err / b.sigma_px)
    z = np.concatenate(z)
    print(f"centroid error/sigma: RMS {np.sqrt(np.mean(z**2)):.3f}, within 2 sigma "
          f"{np.mean(np.abs(z) < 2):.3f}, n {z.size}")  # fmt: skip


if __name__ == "__main__":
    main()
