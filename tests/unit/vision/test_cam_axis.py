"""The cam's axis from circle and cross positions turning rigidly about a known centre."""

from __future__ import annotations

import numpy as np

from vision.cam_axis import AXIS_HISTORY, AXIS_MIN_FRAMES, AXIS_MIN_TURN, CamAxis

AXIS = np.array([320.0, 240.0])  # [px], the shaft in the image
RADII = (60.0, 45.0)  # circle's and cross's distance from the axis [px]
SEPARATION = 2.5  # direction of the cross minus that of the circle, from the axis [rad]
# Centroid noise of 0.05 px over a few hundred points: the fitted centre lies within 0.05 px
# (least-squares error ~ 0.05 / sqrt(n) per coordinate, times the circles' geometry).
AXIS_TOLERANCE_PX = 0.05
SEPARATION_TOLERANCE_RAD = 2e-3


def _feed(axis: CamAxis, phases: np.ndarray, rng: np.random.Generator) -> None:
    for phase in phases:
        circle = AXIS + RADII[0] * np.array([np.cos(phase), np.sin(phase)])
        turned = phase + SEPARATION
        cross = AXIS + RADII[1] * np.array([np.cos(turned), np.sin(turned)])
        noisy = np.r_[circle, cross] + rng.normal(0.0, 0.05, 4)
        axis.add((noisy[0], noisy[1]), (noisy[2], noisy[3]))


def test_axis_radii_and_separation_of_a_turning_cam(rng) -> None:
    """Several turns, wrapping through +-pi and beyond the history's length."""
    axis = CamAxis()
    _feed(axis, np.linspace(0.0, 6.0 * np.pi, 3 * AXIS_HISTORY), rng)
    assert len(axis.history) == AXIS_HISTORY
    assert np.hypot(*(axis.axis - AXIS)) < AXIS_TOLERANCE_PX
    np.testing.assert_allclose(axis.radii, RADII, atol=AXIS_TOLERANCE_PX)
    assert abs(axis.separation - SEPARATION) < SEPARATION_TOLERANCE_RAD


def test_axis_is_unknown_until_the_cam_has_turned_enough(rng) -> None:
    """Below AXIS_MIN_TURN of turn, even across the +-pi cut, the centre is ill-defined."""
    axis = CamAxis()
    line = np.angle(RADII[1] * np.exp(1j * SEPARATION) - RADII[0])  # circle -> cross at phase 0
    start = np.pi - line - 0.5 * AXIS_MIN_TURN  # the line's direction crosses pi
    _feed(axis, np.linspace(start, start + 0.9 * AXIS_MIN_TURN, 30), rng)
    assert axis.axis is None
    _feed(axis, np.linspace(start + AXIS_MIN_TURN, start + 4.0 * AXIS_MIN_TURN, 30), rng)
    assert axis.axis is not None


def test_an_axis_from_few_frames_is_not_confirmed() -> None:
    """Any two frames fit two circles with one centre exactly (four equations, four unknowns):
    corpus clip 1036949306 turned 24 deg, smeared by motion, between its first two tracked
    frames and got an axis far off the shaft from them; its markers were then predicted
    turning about it, and lost for 27 frames. Such an axis only says where to search."""
    axis = CamAxis()
    rng = np.random.default_rng(0)
    anywhere = rng.uniform(0.0, 400.0, (5, 4))  # no rigid turn at all
    axis.add(tuple(anywhere[0, :2]), tuple(anywhere[0, 2:]))
    axis.add(tuple(anywhere[1, :2]), tuple(anywhere[1, 2:]))
    assert axis.axis is not None and not axis.confirmed  # exact, hence unchecked
    for row in anywhere[2:]:
        axis.add(tuple(row[:2]), tuple(row[2:]))
    assert axis.axis is None  # five frames: the residual test refuses points that do not turn


def test_the_axis_is_confirmed_from_min_frames_of_a_turn(rng) -> None:
    axis = CamAxis()
    _feed(axis, np.linspace(0.0, 0.4, AXIS_MIN_FRAMES - 1), rng)
    assert not axis.confirmed
    _feed(axis, [0.5], rng)
    assert axis.confirmed
    assert np.hypot(*(axis.axis - AXIS)) < 1.0  # five noisy points over 29 deg
