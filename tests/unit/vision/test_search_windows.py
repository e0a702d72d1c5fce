"""The per-frame search: border blobs, near windows then gate windows."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

import vision.shape_step as shape_step
from vision.config import TrackConfig
from vision.markers import detect_shapes
from vision.shape_step import SIZE_SEARCH_EAGER, SIZE_SEARCH_EVERY, ShapeStep
from vision.tracking import NEAR_SIZES

SIZE = 20


def _frame(shift: int = 0) -> np.ndarray:
    """A BGR frame with the default layout drawn as blurred dark shapes on light grey; the cam's
    markers moved right by ``shift`` [px] (together: the cam is rigid)."""
    image = np.full((240, 400), 200, np.uint8)
    cv2.circle(image, (100 + shift, 120), SIZE // 2, 40, -1)
    cx, cy, half, arm = 300 + shift, 120, SIZE // 2, SIZE // 6
    cv2.rectangle(image, (cx - half, cy - arm), (cx + half, cy + arm), 40, -1)
    cv2.rectangle(image, (cx - arm, cy - half), (cx + arm, cy + half), 40, -1)
    for x in (60, 340):
        cv2.rectangle(image, (x - half, 200 - half), (x + half, 200 + half), 40, -1)
    return cv2.cvtColor(cv2.GaussianBlur(image, (0, 0), 1.0), cv2.COLOR_GRAY2BGR)


@pytest.mark.parametrize("side", ["left", "top", "right", "bottom"])
def test_a_blob_one_pixel_clear_of_the_border_is_found_and_a_touching_one_is_not(side) -> None:
    image = np.full((60, 60), 210, np.uint8)
    cv2.rectangle(image, (20, 20), (39, 39), 30, -1)  # a 20 px square, x and y 20..39
    cut = {"left": np.s_[:, 20:], "top": np.s_[20:, :], "right": np.s_[:, :40],
           "bottom": np.s_[:40, :]}[side]  # fmt: skip
    clear = {"left": np.s_[:, 19:], "top": np.s_[19:, :], "right": np.s_[:, :41],
             "bottom": np.s_[:41, :]}[side]  # fmt: skip
    assert [d.kind for d in detect_shapes(image[clear], SIZE)] == ["square"]
    assert detect_shapes(image[cut], SIZE) == []


def test_near_windows_are_inside_the_gate_windows() -> None:
    step = ShapeStep(TrackConfig(marker_size_px=SIZE), (0, 0, 400, 240))
    step(0.0, _frame())
    near, gate = step.tracker.windows(near=True), step.tracker.windows()
    for (_, _, a), (_, _, b), track in zip(near, gate, step.tracker.tracks.values(), strict=True):
        assert a == pytest.approx(NEAR_SIZES * track.size) and a < b


def test_a_marker_beyond_its_near_window_is_still_tracked() -> None:
    step = ShapeStep(TrackConfig(marker_size_px=SIZE, gate_px=2.0 * SIZE), (0, 0, 400, 240))
    for _ in range(3):
        step(0.0, _frame())
    jump = int(1.5 * SIZE)  # the cam leaves its near windows, inside the gate of 2 sizes
    angle, _, _, positions = step(0.1, _frame(shift=jump))
    assert np.isfinite(angle)
    assert positions[0] == pytest.approx([100 + jump, 120], abs=0.1)


def test_the_size_search_backs_off_until_the_layout_shows(monkeypatch) -> None:
    searched = []
    real = shape_step.size_search

    def counted(image, roi, levels=None):
        searched.append(len(searched))
        return real(image, roi, levels)

    monkeypatch.setattr(shape_step, "size_search", counted)
    step = ShapeStep(TrackConfig(), (0, 0, 400, 240))
    blank = np.full((240, 400, 3), 200, np.uint8)
    frames = SIZE_SEARCH_EAGER + 3 * SIZE_SEARCH_EVERY
    for k in range(frames):
        assert np.isnan(step(k / 30.0, blank)[0])
    # every one of the first frames, then one in SIZE_SEARCH_EVERY
    assert len(searched) == SIZE_SEARCH_EAGER + 3
    for k in range(SIZE_SEARCH_EVERY):  # the layout shows: found within SIZE_SEARCH_EVERY frames
        step((frames + k) / 30.0, _frame())
    assert step.size == pytest.approx(SIZE, rel=0.1) and step.tracker.initialised
