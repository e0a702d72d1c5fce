"""`calib track` end to end: a rendered clip in, the DESIGN.md angle CSV and a QA video out."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from smacal_testing import run_calib
from support.render import Degradations, Scene, render_video, smooth_angle_history
from support.render_sheet import render_sheet_video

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


SHEET_FRAMES = 40
# tags 3, 4 covered for 10 frames, then every tag for the last 5: a gap at the end, which the
# time stamps of the tracked frames alone cannot show
SHEET_COVERED = [frozenset({3, 4})] * 10 + [frozenset()] * 25 + [frozenset({1, 2, 3, 4})] * 5


def _sheet_session(folder: Path, rng: np.random.Generator) -> Path:
    scene = Scene()
    history = smooth_angle_history(SHEET_FRAMES, scene.fps, 0.4)
    clip = folder / "sheet.mp4"
    render_sheet_video(clip, history, SHEET_COVERED, scene, Degradations(noise_sigma=2.0), rng)
    camera = {"file": "sheet.mp4", "format": "video", "markers": "aruco", "cam_id": [1, 2, 3, 4]}
    manifest = {"session": "sheet", "device": "sma_wire", "ambient_c": 23.0,
                "protocol": {"kind": "current", "unit": "A", "steps": [[0.0, 0.0]]},
                "sensors": {"camera": camera}}  # fmt: skip
    (folder / "session.yaml").write_text(yaml.safe_dump(manifest), encoding="utf-8")
    return clip


def test_track_and_inspect_report_the_same_counts(tmp_path: Path, rng: np.random.Generator):
    clip = _sheet_session(tmp_path, rng)
    tracked = run_calib(
        "track", clip, "--markers", "aruco", "--cam-id", "1,2,3,4", "--out", tmp_path / "a.csv"
    )
    assert tracked.returncode == 0, tracked.stderr
    counts = (
        "tracked 35 of 40 frames (87.5 %), 1 gaps (5 frames untracked), 0 duplicated, 0 dropped"
    )
    assert f"a.csv: {counts}" in tracked.stdout
    assert f"warning: {clip}: {counts}" in tracked.stderr
    inspected = run_calib("inspect", tmp_path)
    assert inspected.returncode == 0, inspected.stderr
    angle = next(line for line in inspected.stdout.splitlines() if line.startswith("angle"))
    assert angle.split()[2] == "35" and angle.endswith(counts)


@pytest.mark.parametrize(
    ("options", "words"),
    [(["--markers", "aruco", "--cam-id", "1,x"], "expected fiducial ids such as 101,601"),
     (["--markers", "aruco", "--cam-id", "1,1"], "cam_id lists an id twice: (1, 1)"),
     (["--cam-id", "3"], "--cam-id names fiducial ids: only with --markers aruco")],
)  # fmt: skip
def test_bad_cam_ids_exit_2(tmp_path: Path, options: list[str], words: str) -> None:
    clip = tmp_path / "clip.mp4"
    clip.write_bytes(b"")
    done = run_calib("track", clip, *options, "--out", tmp_path / "angle.csv")
    assert done.returncode == 2 and words in done.stderr
    assert not (tmp_path / "angle.csv").exists()
