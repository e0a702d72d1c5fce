"""The QA overlay: one output frame per input frame, markers and gaps drawn."""

from __future__ import annotations

import warnings

import numpy as np
from support.render import Degradations

from vision.config import TrackConfig
from vision.errors import TrackingWarning
from vision.overlay_video import GAP_COLOUR, draw_overlay, write_overlay
from vision.pipeline import track_video
from vision.video import iter_frames


def test_overlay_has_every_frame(render_clip, tmp_path) -> None:
    truth = render_clip(Degradations(noise_sigma=2.0, occlusions=((3, 3, "cross"),)), n_frames=8)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TrackingWarning)
        result = track_video(truth.path, TrackConfig())
    out = write_overlay(truth.path, result, tmp_path / "qa.mp4")
    frames = list(iter_frames(out))
    assert len(frames) == 8
    source = next(iter(iter_frames(truth.path))).image
    assert np.abs(frames[0].image.astype(int) - source).max() > 100  # something was drawn


def test_gap_frames_are_marked_in_red() -> None:
    image = np.zeros((240, 320, 3), np.uint8)
    drawn = draw_overlay(
        image,
        np.full((4, 2), np.nan),
        ("a", "b", "c", "d"),
        angle=np.nan,
        sigma=np.nan,
        confidence=0.0,
        time=1.0,
    )
    # anti-aliased text: count pixels clearly of the gap colour (BGR red), not exact matches
    b, g, r = (drawn[..., i].astype(int) for i in range(3))
    assert GAP_COLOUR == (0, 0, 255)
    assert np.count_nonzero((r > 150) & (g < 60) & (b < 60)) > 50
