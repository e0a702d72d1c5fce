"""`calib track` end to end: a rendered clip in, the DESIGN.md angle CSV and a QA video out."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from smacal_testing import run_calib
from support.render import Degradations, Scene, render_video, smooth_angle_history

from ingest.angle_csv import HEADER

ANGLE_RMS_RAD = np.radians(0.1)  # small clean clip: the vision tests measure 0.02 deg RMS


def test_track_writes_the_angle_csv_and_an_overlay(
    tmp_path: Path, rng: np.random.Generator
) -> None:
    scene = Scene()
    truth = smooth_angle_history(45, scene.fps, 0.4)
    clip = render_video(tmp_path / "clip.mp4", truth, scene, Degradations(), rng)
    out, overlay = tmp_path / "angle.csv", tmp_path / "qa.mp4"
    done = run_calib("track", clip.path, "--out", out, "--overlay", overlay)
    assert done.returncode == 0, done.stderr
    header, *rows = out.read_text().splitlines()
    assert tuple(header.split(",")) == HEADER
    table = np.array([[float(x) for x in row.split(",")] for row in rows])
    assert table.shape == (45, 4) and np.all(table[:, 3] > 0)
    error = table[:, 1] - (clip.angle - clip.angle[0] + table[0, 1])
    assert np.sqrt(np.mean(error**2)) < ANGLE_RMS_RAD
    assert overlay.stat().st_size > 0
    # both outputs were renamed into place: no temporary file is left beside them
    assert sorted(p.name for p in tmp_path.iterdir()) == ["angle.csv", "clip.mp4", "qa.mp4"]


def test_unusable_videos_exit_2(tmp_path: Path) -> None:
    garbage = tmp_path / "garbage.mp4"
    garbage.write_bytes(b"\x00not a video" * 100)
    done = run_calib("track", garbage, "--out", tmp_path / "angle.csv")
    assert done.returncode == 2 and "garbage.mp4" in done.stderr
    assert not (tmp_path / "angle.csv").exists()
