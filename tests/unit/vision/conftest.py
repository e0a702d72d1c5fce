"""Fixtures of the vision tests: tiny rendered clips in tmp_path, and the real clips' paths."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from smacal_testing import external, shared_or_skip
from support.render import Degradations, RenderedVideo, Scene, render_video, smooth_angle_history

# Real clips (SOURCES.md section 4): paroj_aruco (BSD-2) is copied into tests/data/external; the
# AprilTag video and the wheel track state no licence, stay in ../shared, and their tests skip
# without it.
APRILTAG_VIDEO = external("ge6rgii_acuro_marker_detector/test_videos/ArucoVideo.mp4")
ARUCO_SINGLE = external("paroj_aruco/testdata/single")
WHEEL_TRACK = external("shrouhu_Nitinol_Engine_Experiment_Data/data/60.0.txt")

SMALL_SCENE = Scene()  # 320 x 240 at 30 fps, 14 px markers
N_FRAMES = 60  # 2 s: enough for the running noise estimate, fast to render and track


@pytest.fixture
def render_clip(tmp_path: Path, rng: np.random.Generator) -> Callable[..., RenderedVideo]:
    """Render a small clip of the known angle history into tmp_path."""

    def make(
        degradations: Degradations | None = None,
        scene: Scene = SMALL_SCENE,
        n_frames: int = N_FRAMES,
        turns: float = 0.6,
        name: str = "clip.mp4",
        angles: np.ndarray | None = None,
    ) -> RenderedVideo:
        history = smooth_angle_history(n_frames, scene.fps, turns) if angles is None else angles
        return render_video(tmp_path / name, history, scene, degradations or Degradations(), rng)

    return make


@pytest.fixture
def aruco_single() -> Path:
    """paroj_aruco single-marker test data: image, expected corners, a 145-frame video."""
    return ARUCO_SINGLE


@pytest.fixture
def apriltag_video() -> Path:
    """A rotating AprilTag 16h5 (id 23), 272 frames, about 4.8 turns (SOURCES.md §4.2)."""
    return shared_or_skip(APRILTAG_VIDEO)


@pytest.fixture
def wheel_track() -> Path:
    """A Tracker export of a point on the nitinol-engine wheel at 60.0 degC (SOURCES.md §1.2)."""
    return shared_or_skip(WHEEL_TRACK)
