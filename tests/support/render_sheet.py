"""Test-video generator: a rigid sheet of fiducials turning in place, some of them covered.

The sheet holds a 2 x 2 grid of upright tags (ids 1..4 of DICT_4X4_50 by default), drawn by an
affine warp of its 16x bitmap with area averaging, as `support.render.render_fiducial_video`
draws one tag. Covered tags are painted over with white paper in the bitmap, so the detector
cannot find them. The truth is the sheet's rotation, counter-clockwise as seen: the in-plane
angle of every tag's x axis, since all are upright on the sheet.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from support.render import (
    Degradations,
    RenderedVideo,
    Scene,
    _degrade,
    _light_and_noise,
    _tag_bitmap,
    turned_bitmap,
)
from vision.video import VideoWriter

SHEET_IDS = (1, 2, 3, 4)
SUPERSAMPLE = 16


def _sheet_bitmap(
    dictionary: str, ids: tuple[int, ...], side: float, covered: frozenset[int]
) -> tuple[np.ndarray, dict[int, tuple[int, int, int]]]:
    """A white sheet with a 2 x 2 grid of tags; covered tags are left white."""
    tags = {i: _tag_bitmap(dictionary, i, side, SUPERSAMPLE) for i in ids}
    cell = next(iter(tags.values())).shape[0]
    sheet = np.full((2 * cell, 2 * cell), 255.0, np.float32)
    places = {}
    for k, marker_id in enumerate(ids):
        y, x = (k // 2) * cell, (k % 2) * cell
        places[marker_id] = (x, y, cell)
        if marker_id not in covered:
            sheet[y : y + cell, x : x + cell] = tags[marker_id]
    return sheet, places


def render_sheet_video(
    path: str | Path,
    angles: np.ndarray,
    covered: list[frozenset[int]],
    scene: Scene,
    degradations: Degradations,
    rng: np.random.Generator,
    dictionary: str = "DICT_4X4_50",
    ids: tuple[int, ...] = SHEET_IDS,
) -> RenderedVideo:
    """Render the sheet turning about the frame centre, at ``angles`` [rad] as seen.

    ``covered[k]`` lists the ids hidden in frame k. Each tag is 3 marker sizes wide.
    """
    cache: dict[frozenset[int], np.ndarray] = {}
    centre = np.array([scene.width / 2.0, scene.height / 2.0])
    gain_map, noise = _light_and_noise(scene, degradations, rng)
    with VideoWriter(path, scene.fps, (scene.width, scene.height), codec=scene.codec) as writer:
        for k, angle in enumerate(np.asarray(angles, dtype=np.float64)):
            hidden = frozenset(covered[k])
            if hidden not in cache:
                cache[hidden] = _sheet_bitmap(dictionary, ids, 3.0 * scene.marker_size, hidden)[0]
            fine = cache[hidden]
            image = turned_bitmap(fine, angle, centre, scene, SUPERSAMPLE)
            writer.write(_degrade(image, k, scene, degradations, gain_map, noise, rng))
    n = len(angles)
    return RenderedVideo(
        path=Path(path),
        time=np.arange(n) / scene.fps,
        angle=np.asarray(angles, dtype=np.float64),
        occluded=np.array([bool(c) for c in covered]),
        duplicate=np.zeros(n, bool),
    )
