"""Trigger light: its switch-on time from the region's grey level, analytic and on a rendered clip."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from support.render import Degradations, Scene, render_video

from vision.errors import TriggerError
from vision.trigger import BEFORE_FRAMES, edge_time, region_levels, trigger_time

EXACT = 1e-12  # s: the lit-fraction formula inverts the exposure model exactly
FPS = 30.0
# rendered and MPEG-compressed: the light's grey level moves by a few levels of 190, i.e. a
# few per cent of a frame period (1/30 s) in the lit fraction
RENDERED_S = 0.1 / FPS
LIGHT = (8, 8, 12)


def exposure_levels(t_on: float, frames: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Frame stamps and grey levels of a light exposed over [k, k + 1) / FPS, on at t_on."""
    k = np.arange(frames)
    lit = np.clip(k + 1 - t_on * FPS, 0.0, 1.0)
    return k / FPS, 60.0 + 190.0 * lit


@pytest.mark.parametrize("phase", [0.0, 0.2, 0.5, 0.7, 0.99])
def test_switch_on_time_is_exact_for_a_full_frame_exposure(phase: float) -> None:
    t_on = (12 + phase) / FPS
    assert edge_time(*exposure_levels(t_on), 1 / FPS) == pytest.approx(t_on, abs=EXACT)


def test_a_light_that_never_switches_or_switches_too_early_is_refused() -> None:
    time = np.arange(40) / FPS
    with pytest.raises(TriggerError, match="brightens by 0.0 grey levels"):
        edge_time(time, np.full(40, 60.0), 1 / FPS)
    with pytest.raises(TriggerError, match="on from the first frames"):
        edge_time(*exposure_levels(3.3 / FPS), 1 / FPS)  # within the frames of the off level


def test_levels_stop_once_the_light_has_stayed_on() -> None:
    # 12 dark frames then 188 lit ones: read up to the 5th lit frame in a row, not to the end
    frames = [SimpleNamespace(time=k / FPS, image=np.full((4, 4, 3), 60 if k < 12 else 250,
                                                          np.uint8)) for k in range(200)]  # fmt: skip
    time, level = region_levels(iter(frames), (0, 0, 4, 4))
    assert time.size == 12 + BEFORE_FRAMES
    assert edge_time(time, level, 1 / FPS) == pytest.approx(12 / FPS, abs=EXACT)


def test_rendered_clip_gives_the_switch_on_time(tmp_path, rng) -> None:
    t_on = 0.4567
    scene = Scene(trigger_light=LIGHT, trigger_on_s=t_on)
    clip = render_video(
        tmp_path / "led.mp4", np.zeros(40), scene, Degradations(noise_sigma=2.0), rng
    )
    assert trigger_time(clip.path, (LIGHT[0], LIGHT[1], LIGHT[2], LIGHT[2])) == pytest.approx(
        t_on, abs=RENDERED_S
    )


def test_a_region_outside_the_frame_names_the_file(tmp_path, rng) -> None:
    clip = render_video(tmp_path / "led.mp4", np.zeros(10), Scene(), Degradations(), rng)
    with pytest.raises(TriggerError, match=r"led\.mp4: trigger region \[300, 0, 40, 10\] is not"):
        trigger_time(clip.path, (300, 0, 40, 10))
