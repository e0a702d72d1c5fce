"""Seed 001 eqs 16-21: identities (check 001-3), inversion (001-5) and the fitted cam (001-6, 001-7)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.elements.cam_follower import (
    cam_angle,
    cam_angle_at_output,
    cam_follower_displacement,
    displacement_slope,
    lever_arm,
    output_angle,
    output_slope,
    peak_lever_angle,
    tangent_angle,
)

CAM_TOL = 1e-9  # check 001-3 (SEED_NOTES B 4): identities to 1e-9 (m and rad)
ROUND_TRIP_DEG = 1e-9  # check 001-5: Newton-Raphson round trip to 1e-9 deg
THETA_61_DEG = 0.5  # check 001-6: theta at theta + beta = 64 deg is 61 +- 0.5 deg
BETA_MAX_DEG = 0.3  # check 001-7: geometric beta max 4 +- 0.3 deg
FIT_RTOL = 0.01  # the a, b, r fit left residuals of +-0.7 % (SEED_NOTES B 1.2)
SLOPE_RTOL = 1e-7  # analytic d x_f/d theta vs central differences (step 1e-6 rad)

A, B, R = 77.17e-3, 44.14e-3, 9.37e-3  # m, SEED_NOTES B 1.2 (FIT)


def test_follower_and_lever_identities() -> None:
    # check 001-3: x_f(0) = 0, beta(0) = 0, x_f(90 deg) = a - b, max l = a - b at arctan((b/a)^1.5)
    assert cam_follower_displacement(0.0, A, B, R) == pytest.approx(0.0, abs=CAM_TOL)
    assert output_angle(0.0, A, B, R) == pytest.approx(0.0, abs=CAM_TOL)
    assert cam_follower_displacement(math.pi / 2, A, B, R) == pytest.approx(A - B, abs=CAM_TOL)
    theta_star = peak_lever_angle(A, B)
    assert theta_star == pytest.approx(math.atan((B / A) ** 1.5), abs=CAM_TOL)
    assert lever_arm(theta_star, A, B) == pytest.approx(A - B, abs=CAM_TOL)
    grid = np.linspace(0.0, math.pi / 2, 20001)
    levers = np.array([lever_arm(t, A, B) for t in grid])
    assert levers.max() <= A - B + CAM_TOL
    assert abs(grid[np.argmax(levers)] - theta_star) <= grid[1]  # peak at theta* on the grid


def test_tangent_is_on_the_90_to_180_degree_branch() -> None:
    # SEED_NOTES B 1.1 eq 17: the (90, 180) deg branch
    angles = [tangent_angle(t, A, B) for t in np.linspace(0.0, math.pi / 2, 50)]
    assert min(angles) >= math.pi / 2 - CAM_TOL and max(angles) <= math.pi + CAM_TOL


def test_slope_matches_central_differences() -> None:
    h = 1e-6
    for theta in (0.05, 0.4, 1.0, 1.5):
        fd = (
            cam_follower_displacement(theta + h, A, B, R)
            - cam_follower_displacement(theta - h, A, B, R)
        ) / (2 * h)
        assert displacement_slope(theta, A, B, R) == pytest.approx(fd, rel=SLOPE_RTOL)
        fd = (output_angle(theta + h, A, B, R) - output_angle(theta - h, A, B, R)) / (2 * h)
        assert output_slope(theta, A, B, R) == pytest.approx(fd, rel=SLOPE_RTOL)


def test_newton_inversion_round_trip(rng) -> None:
    # check 001-5: theta -> x_f (eq 21) -> theta, including the flat start near theta = 0.
    # x_f is flat at both ends (slope 0 at 0 and 90 deg): 1e-6 rad before 90 deg one rounding
    # unit of x_f is already 2e-10 rad of theta, so the ends are tested to 1e-3 rad
    thetas = np.concatenate(
        (rng.uniform(1e-3, math.pi / 2 - 1e-3, 200), [1e-4, 1e-3, 0.01, math.pi / 2 - 1e-3])
    )
    for theta in thetas:
        back = cam_angle(cam_follower_displacement(theta, A, B, R), A, B, R)
        assert math.degrees(abs(back - theta)) <= ROUND_TRIP_DEG, theta
        back = cam_angle_at_output(output_angle(theta, A, B, R), A, B, R)  # eq 20 inverted
        assert math.degrees(abs(back - theta)) <= ROUND_TRIP_DEG, theta


def test_displacements_outside_the_stroke_stop_at_the_ends() -> None:
    assert cam_angle(-1e-3, A, B, R) == 0.0
    assert cam_angle(A - B + 1e-3, A, B, R) == math.pi / 2


def test_theta_at_the_measured_64_degrees() -> None:
    # check 001-6: with a, b, r = 77.17/44.14/9.37 mm, theta at theta + beta = 64 deg is 61 deg
    theta = cam_angle_at_output(math.radians(64.0), A, B, R)
    assert output_angle(theta, A, B, R) == pytest.approx(math.radians(64.0), abs=CAM_TOL)
    assert math.degrees(theta) == pytest.approx(61.0, abs=THETA_61_DEG)


def test_geometric_beta_max() -> None:
    # check 001-7: max over theta of beta = (theta + beta) - theta is 4 deg
    grid = np.linspace(0.0, math.pi / 2, 20001)
    beta = np.array([output_angle(t, A, B, R) - t for t in grid])
    assert math.degrees(beta.max()) == pytest.approx(4.0, abs=BETA_MAX_DEG)


def test_lever_at_61_degrees_is_the_fitted_one() -> None:
    # SEED_NOTES B 1.2 (FIT): l(61 deg) = 2.1 N m / 136 N
    assert lever_arm(math.radians(61.0), A, B) == pytest.approx(2.1 / 136.0, rel=FIT_RTOL)
