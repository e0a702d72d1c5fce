"""calib.report_video's pieces: which frames are shown, and how they are shrunk and encoded."""

from __future__ import annotations

import cv2
import numpy as np

from calib.report_video import OVERLAY_WIDTH_PX, encode_frame, shown_frames

# JPEG at quality 80 of a smooth gradient: mean error ~1 grey level measured; 4 allows a coarser
# libjpeg build.
JPEG_MEAN_ERROR = 4.0


def test_the_first_middle_and_last_tracked_frames_are_shown() -> None:
    tracked = np.ones(11, bool)
    tracked[[0, 1, 10]] = False  # tracked: 2..9
    assert shown_frames(tracked) == [2, 6, 9]  # 8 tracked frames: positions 0, 3.5 -> 4, 7
    assert shown_frames(np.array([False, True, False])) == [1]  # one tracked frame, shown once
    assert shown_frames(np.zeros(5, bool)) == []


def test_a_wide_frame_is_shrunk_to_the_page_width_keeping_its_aspect(rng) -> None:
    gradient = np.linspace(0, 255, 1280, dtype=np.float64)[None, :, None]
    image = np.broadcast_to(gradient, (720, 1280, 3)).astype(np.uint8)
    data, width, height = encode_frame(image)
    decoded = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    assert (width, height) == (OVERLAY_WIDTH_PX, 270) == (decoded.shape[1], decoded.shape[0])
    assert data[:2] == b"\xff\xd8"  # a JPEG
    expected = cv2.resize(image, (480, 270), interpolation=cv2.INTER_AREA).astype(float)
    assert np.abs(decoded.astype(float) - expected).mean() < JPEG_MEAN_ERROR
    small = rng.integers(0, 255, (240, 320, 3), dtype=np.uint8)
    assert encode_frame(small)[1:] == (320, 240)  # narrower than the page: kept at its size
