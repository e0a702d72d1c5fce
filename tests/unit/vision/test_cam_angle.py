"""Angle convention, unwrapping and the 1-sigma from scatter."""

from __future__ import annotations

import numpy as np
import pytest

from vision.cam_angle import (
    FIRST_BRANCH_LOW,
    DatumEstimator,
    ScatterEstimator,
    ShapeAngleEstimator,
    Unwrapper,
    direction_angle,
    wrap,
)

# Relative error of a running sigma estimate from ~n = 2000 squared differences: about
# sqrt(2/n) for white noise, i.e. 3 %; 10 % leaves room for the 50-frame memory's own scatter.
SIGMA_RTOL = 0.25
# An unwrapped value is the raw angle plus whole turns: only float rounding (~1e-15 rad) differs.
UNWRAP_ATOL = 1e-9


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
    np.testing.assert_allclose(out, truth, atol=UNWRAP_ATOL)


def test_unwrapping_bridges_a_gap_with_the_last_rate() -> None:
    unwrapper = Unwrapper()
    for k in range(5):
        unwrapper.update(k * 0.1, float(wrap(2.0 * k * 0.1)))
    # 1.5 s later at 2 rad/s: 3 rad further, more than pi, still resolved by the prediction
    assert unwrapper.update(1.9, float(wrap(2.0 * 1.9))) == pytest.approx(3.8)


def test_unwrapping_bridges_a_gap_in_a_steady_turn_with_noise(rng) -> None:
    # 4.5 rad/s, 0.02 deg of noise per frame (the corpus's typical angle noise), no angle for
    # 1 s (4.5 rad, more than a half turn: only the rate gets it right); the noise's own
    # accelerations must not cut the extrapolation short
    time = np.arange(60) / 30.0
    truth = 4.5 * time + np.radians(0.02) * rng.standard_normal(time.size)
    unwrapper = Unwrapper()
    seen = np.r_[0:20, 50:60]
    out = [unwrapper.update(time[k], float(wrap(truth[k]))) for k in seen]
    np.testing.assert_allclose(out, truth[seen], atol=UNWRAP_ATOL)


def test_unwrapping_does_not_carry_a_step_round_a_turn() -> None:
    # a 100 deg step over 6 frames (raised cosine), the angle lost from its 4th frame for 20
    # frames, the cam at rest after it: the rate of mid-step (30 deg per frame) carried over
    # the gap would put it 480 deg on, i.e. a turn too far
    fps, start, frames = 30.0, 10, 6
    k = np.arange(40)
    phase = np.clip((k - start) / frames, 0.0, 1.0)
    truth = np.radians(20.0 + 50.0 * (1.0 - np.cos(np.pi * phase)))
    seen = np.r_[0 : start + 3, start + 23 : 40]
    unwrapper = Unwrapper()
    out = [unwrapper.update(j / fps, float(wrap(truth[j]))) for j in seen]
    np.testing.assert_allclose(out, truth[seen], atol=UNWRAP_ATOL)


def test_scatter_recovers_white_noise_sigma(rng) -> None:
    estimator = ScatterEstimator(prior_sigma=1.0)
    values = 40.0 + 0.3 * rng.standard_normal(2000)
    sigmas = [estimator.update(v) for v in values]
    assert sigmas[0] == 1.0  # the prior, before any difference
    assert np.median(sigmas[500:]) == pytest.approx(0.3, rel=SIGMA_RTOL)


LENGTH_NOISE_RTOL = 0.01


def test_shape_angle_and_its_propagated_sigma(rng) -> None:
    # cross -> circle 100 px long at +30 degrees to the datum, centroids noisy by 0.1 px each:
    # the direction's sigma is sqrt(2) 0.1 / 100 rad (two ends, each moved across the line)
    estimator = ShapeAngleEstimator()
    theta, noise = np.radians(30.0), 0.1
    datum = (0.02, 1e-4)
    cam = np.array([np.cos(theta + datum[0]), -np.sin(theta + datum[0])]) * 50.0
    errors, sigmas = [], []
    for k in range(2000):
        circle = np.array([200.0, 200.0]) + cam + noise * rng.standard_normal(2)
        cross = np.array([200.0, 200.0]) - cam + noise * rng.standard_normal(2)
        angle, sigma = estimator.update(k / 30.0, circle, cross, sigmas=(noise, noise), datum=datum)
        errors.append(angle - theta)
        sigmas.append(sigma)
    expected = np.hypot(np.sqrt(2) * noise / 100.0, datum[1])
    assert np.std(errors) == pytest.approx(np.sqrt(2) * noise / 100.0, rel=SIGMA_RTOL)
    # sigma / L uses the measured length, whose noise (0.14 px of 100) moves it by ~0.2 %
    np.testing.assert_allclose(sigmas, expected, rtol=LENGTH_NOISE_RTOL)


def test_first_angle_branch_is_minus_90_to_270_degrees() -> None:
    # a cam at rest at 180 deg: noise puts the raw angle at +179.99 or -179.99 deg; both start
    # on the same branch, so every run reads ~ +180 deg
    for raw in (np.radians(179.99), np.radians(-179.99), np.pi):
        estimator = ShapeAngleEstimator()
        direction = np.array([np.cos(raw), -np.sin(raw)]) * 50.0
        # circle at +direction, cross at -direction: the cross -> circle line points at ``raw``
        angle, _ = estimator.update(0.0, direction, -direction, sigmas=(0.1, 0.1), datum=(0.0, 0.0))
        assert np.degrees(angle) == pytest.approx(180.0, abs=0.02)
    assert np.degrees(FIRST_BRANCH_LOW) == -90.0
    unwrapper = Unwrapper(first_low=FIRST_BRANCH_LOW)
    assert unwrapper.update(0.0, np.radians(-100.0)) == pytest.approx(np.radians(260.0))


# Datum: 400 samples of sigma 1e-3 rad; the mean's sigma is 1e-3 / 20 = 5e-5 rad.
DATUM_SAMPLE_SIGMA = 1e-3


def test_datum_is_the_weighted_mean_of_agreeing_samples(rng) -> None:
    datum = DatumEstimator()
    true = 3.1  # near the +-pi cut: the mean must not split across it
    samples = wrap(true + DATUM_SAMPLE_SIGMA * rng.standard_normal(400))
    for k, sample in enumerate(samples):
        datum.update(float(sample), DATUM_SAMPLE_SIGMA)
        if k % 50 == 7:  # a swapped follower pair now and then: 180 deg off, left out
            assert not datum.update(float(wrap(sample + np.pi)), DATUM_SAMPLE_SIGMA)
    assert datum.sigma == pytest.approx(DATUM_SAMPLE_SIGMA / 20.0, rel=0.01)
    assert abs(float(wrap(datum.angle - true))) < 4.0 * datum.sigma
    held = datum.angle  # no sample (a follower missing): the estimate is held
    assert datum.angle == held and datum.known


def test_datum_floor_is_not_averaged_away() -> None:
    datum = DatumEstimator()
    for _ in range(1000):
        datum.update(0.5, DATUM_SAMPLE_SIGMA, floor=2e-4)
    assert datum.sigma == pytest.approx(np.hypot(DATUM_SAMPLE_SIGMA / np.sqrt(1000), 2e-4))
