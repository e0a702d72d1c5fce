"""Calibration curves from known points (ingest.calibration) against a second implementation.

Real points: the thesis displacement sensor (spikelucky/master_thesis_matlab Kalibri.m, quoted
in SOURCES.md 1.1): moved x = 0:2:16 mm, measured s = [0 1.4 2.4 4.4 5.9 9.5 12.8 16.5 19.25].
The second implementation is an ordinary least-squares solve of the Vandermonde system
(numpy.linalg.lstsq on raw powers, no domain mapping).
"""

from __future__ import annotations

import numpy as np
import pytest

from ingest.calibration import fit_calibration_curve, linear_calibration

THESIS_S_MM = np.array([0.0, 1.4, 2.4, 4.4, 5.9, 9.5, 12.8, 16.5, 19.25])  # sensor reading
THESIS_X_MM = np.arange(0.0, 17.0, 2.0)  # moved
# Two least-squares solvers of a well-conditioned (<= cubic, raw 0-20) system: agree to ~1e-12.
SOLVER_RTOL = 1e-9
# The in-place Horner evaluation against numpy's own polynomial evaluation: rounding only.
EVAL_RTOL = 1e-12
# Values near zero (the fit at s = 0 mm is ~0.1 mm, a coefficient ~0.003): absolute rounding [mm].
ZERO_ATOL = 1e-12
# Residual RMS values quoted to 7 significant digits.
QUOTED_RTOL = 1e-6


def vandermonde_fit(raw, known, degree):
    """Coefficients (highest power first) and residual RMS by lstsq on raw powers."""
    matrix = np.vander(raw, degree + 1)
    coef = np.linalg.lstsq(matrix, known, rcond=None)[0]
    residual = known - matrix @ coef
    return coef, float(np.sqrt(np.mean(residual**2)))


@pytest.mark.parametrize("degree", [1, 2, 3])
def test_thesis_points_fit_like_a_vandermonde_solve(degree):
    curve = fit_calibration_curve(THESIS_S_MM, THESIS_X_MM, degree=degree)
    coef, rms = vandermonde_fit(THESIS_S_MM, THESIS_X_MM, degree)
    raw = np.linspace(-1.0, 21.0, 57)
    np.testing.assert_allclose(curve(raw), np.polyval(coef, raw), rtol=SOLVER_RTOL, atol=ZERO_ATOL)
    assert curve.residual_rms == pytest.approx(rms, rel=SOLVER_RTOL)
    assert (curve.degree, curve.n_points, curve.raw_range) == (degree, 9, (0.0, 19.25))


def test_the_thesis_sensor_is_not_linear_a_cubic_fits_it_five_times_better():
    # measured with the Vandermonde solve above: 1.0025 mm for a line, 0.1995 mm for a cubic
    line = fit_calibration_curve(THESIS_S_MM, THESIS_X_MM)
    cubic = fit_calibration_curve(THESIS_S_MM, THESIS_X_MM, degree=3)
    assert line.residual_rms == pytest.approx(1.0024987, rel=QUOTED_RTOL)
    assert cubic.residual_rms == pytest.approx(0.1995201, rel=QUOTED_RTOL)


def test_points_on_a_cubic_give_that_cubic_back():
    raw = np.array([0.5, 1.0, 2.0, 3.5, 5.0, 7.0])
    known = 0.2 - 1.5 * raw + 0.3 * raw**2 - 0.01 * raw**3
    curve = fit_calibration_curve(raw, known, degree=3)
    np.testing.assert_allclose(curve.polynomial.convert().coef, [0.2, -1.5, 0.3, -0.01],
                               rtol=SOLVER_RTOL, atol=ZERO_ATOL)  # fmt: skip
    assert curve.residual_rms < ZERO_ATOL  # exact data: rounding only


def test_in_place_evaluation_matches_numpy(rng):
    curve = fit_calibration_curve(THESIS_S_MM, THESIS_X_MM, degree=3)
    raw = rng.uniform(0.0, 20.0, 10_000)
    raw[5] = np.nan
    values = curve(raw)
    np.testing.assert_allclose(values, curve.polynomial(raw), rtol=EVAL_RTOL)
    assert np.isnan(values[5])


def test_slope_carries_a_noise_amplitude():
    assert linear_calibration(2.5, 1.0).mean_slope == 2.5
    cubic = fit_calibration_curve(THESIS_S_MM, THESIS_X_MM, degree=3)
    coef, _ = vandermonde_fit(THESIS_S_MM, THESIS_X_MM, 3)
    secant = (np.polyval(coef, 19.25) - np.polyval(coef, 0.0)) / 19.25
    assert cubic.mean_slope == pytest.approx(secant, rel=SOLVER_RTOL)


def test_readings_beyond_the_points_are_counted():
    curve = fit_calibration_curve(THESIS_S_MM, THESIS_X_MM, degree=2)
    assert curve.count_outside(np.array([-0.1, 0.0, 10.0, 19.25, 19.3, np.nan])) == 2
    assert linear_calibration(1.0).count_outside(np.array([1e9])) == 0  # no points, no range


@pytest.mark.parametrize(
    ("raw", "degree", "message"),
    [
        (THESIS_S_MM[:3], 3, "degree 3 needs at least 4 points, found 3"),
        (np.array([1.0, 1.0, 2.0, 2.0]), 2, "degree 2 needs at least 3 distinct raw readings"),
        (THESIS_S_MM, 0, "degree must be a whole number >= 1"),
    ],
)
def test_a_degree_the_points_cannot_fix_is_refused(raw, degree, message):
    with pytest.raises(ValueError, match=message):
        fit_calibration_curve(raw, np.arange(raw.size, dtype=float), degree=degree)
