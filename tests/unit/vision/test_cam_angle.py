"""Angle convention, unwrapping and the 1-sigma from scatter."""

from __future__ import annotations

import numpy as np
import pytest

from vision.cam_angle import (
    ScatterEstimator,
    ShapeAngleEstimator,
    Unwrapper,
    direction_angle,
    wrap,
)

# Relative error of a running sigma estimate from ~n = 2000 squared differences: about
# sqrt(2/n) for white noise, i.e. 3 %; 10 % leaves room for the 50-frame memory's own scatter.
SIGMA_RTOL = 0.25


def test_counter_clockwise_as_seen_in_the_image() -> None:
    # image y points down: a direction up the image is +90 degrees
    assert direction_angle([0, 0], [0, -1]) == pytest.approx(np.pi / 2)
    assert direction_angle([0, 0], [1, 0]) == 0.0
    assert direction_angle([0, 0], [0, 1]) == pytest.approx(-np.pi / 2)


def test_wrap_range() -> None:
    values = wrap(np.array([np.pi, -np.pi, 3 * np.pi, 0.5, -0.5 - 2 * np.pi]))
    np.testing.assert_allclose(values, [np.pi, np.pi, np.pi, 0.5, -0.5])


def test_unwrapping_follows_several_turns() -> None:
    time = np.arange(200) / 30.0
    truth = 9.0 * time - 0.3 * np.sin(2.0 * time)  # up to 0.3 rad per frame, 9.5 turns
    unwrapper = Unwrapper()
    out = [unwrapper.update(t, float(wrap(a))) for t, a in zip(time, truth, strict=True)]
    np.testing.assert_allclose(out, truth, atol=1e-9)


def test_unwrapping_bridges_a_gap_with_the_last_rate() -> None:
    unwrapper = Unwrapper()
    for k in range(5):
        unwrapper.update(k * 0.1, float(wrap(2.0 * k * 0.1)))
    # 1.5 s later at 2 rad/s: 3 rad further, more than pi, still resolved by the prediction
    assert unwrapper.update(1.9, float(wrap(2.0 * 1.9))) == pytest.approx(3.8)


def test_scatter_recovers_white_noise_sigma(rng) -> None:
    estimator = ScatterEstimator(prior_sigma=1.0)
    values = 40.0 + 0.3 * rng.standard_normal(2000)
    sigmas = [estimator.update(v) for v in values]
    assert sigmas[0] == 1.0  # the prior, before any difference
    assert np.median(sigmas[500:]) == pytest.approx(0.3, rel=SIGMA_RTOL)


def test_shape_angle_and_its_sigma(rng) -> None:
    # circle -> cross 100 px long at +30 degrees to a horizontal datum, centroids noisy by 0.1 px
    estimator = ShapeAngleEstimator()
    theta, noise = np.radians(30.0), 0.1
    cam = np.array([np.cos(theta), -np.sin(theta)]) * 50.0
    errors, sigmas = [], []
    for k in range(1500):
        pts = [
            np.array([200.0, 200.0]) - cam,
            np.array([200.0, 200.0]) + cam,
            np.array([50.0, 200.0]),
            np.array([350.0, 200.0]),
        ]
        noisy = [p + noise * rng.standard_normal(2) for p in pts]
        angle, sigma = estimator.update(k / 30.0, *noisy)
        errors.append(angle - theta)
        sigmas.append(sigma)
    errors, sigmas = np.array(errors[100:]), np.array(sigmas[100:])
    # expected: sqrt(2) 0.1 / 100 for the cam line and sqrt(2) 0.1 / 300 for the datum
    expected = np.hypot(np.sqrt(2) * noise / 100.0, np.sqrt(2) * noise / 300.0)
    assert np.std(errors) == pytest.approx(expected, rel=SIGMA_RTOL)
    assert np.median(sigmas) == pytest.approx(expected, rel=SIGMA_RTOL)
