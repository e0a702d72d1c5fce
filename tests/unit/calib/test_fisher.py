"""calib.fisher against analytic results: linear least squares, Schur complements, the criteria."""

from __future__ import annotations

import math

import numpy as np
import pytest

from calib import fisher

EXACT = 1e-9  # relative: these are identities, up to rounding of a few dozen operations


def test_central_difference_of_a_quadratic_is_exact() -> None:
    # d/dx of x0^2 + 3 x0 x1 at (2, -1): (2 x0 + 3 x1, 3 x0) = (1, 6); central differences
    # carry no error for a quadratic, whatever the step
    def r(x: np.ndarray) -> np.ndarray:
        return np.array([x[0] ** 2 + 3 * x[0] * x[1], x[1]])

    j = fisher.jacobian(r, np.array([2.0, -1.0]), np.array([0.5, 0.25]))
    np.testing.assert_allclose(j, [[1.0, 6.0], [0.0, 1.0]], rtol=EXACT)


def test_at_a_bound_the_difference_is_one_sided() -> None:
    # x^2 at its lower bound 1 with step 0.1: forward difference (1.21 - 1) / 0.1 = 2.1
    j = fisher.jacobian(lambda x: x**2, np.array([1.0]), np.array([0.1]), lower=np.array([1.0]))
    assert j[0, 0] == pytest.approx(2.1, rel=EXACT)


def test_straight_line_fit_matches_the_textbook_variances() -> None:
    # y = a + b t with white noise sigma: var(b) = sigma^2 / sum (t - tbar)^2 and, with b
    # estimated too, var(a) = sigma^2 (1/n + tbar^2 / sum (t - tbar)^2) (any regression text)
    t = np.linspace(0.0, 10.0, 21)
    sigma = 0.3

    def r(x: np.ndarray) -> np.ndarray:
        return (x[0] + x[1] * t) / sigma

    info = fisher.information(fisher.jacobian(r, np.array([1.0, 2.0]), np.array([1e-3, 1e-3])))
    sxx = np.sum((t - t.mean()) ** 2)
    var_b = fisher.target_covariance(info, [1])[0, 0]
    var_a = fisher.target_covariance(info, [0])[0, 0]
    assert var_b == pytest.approx(sigma**2 / sxx, rel=1e-7)
    assert var_a == pytest.approx(sigma**2 * (1 / t.size + t.mean() ** 2 / sxx), rel=1e-7)


def test_schur_complement_is_the_block_of_the_inverse(rng: np.random.Generator) -> None:
    # a second implementation: the target block of the full inverse, on a badly scaled matrix
    scale = np.array([1e-3, 1.0, 1e6, 10.0, 1e-2])
    a = rng.normal(size=(40, 5)) * scale
    info = a.T @ a
    targets = [3, 0]
    full = np.linalg.inv(info)[np.ix_(targets, targets)]
    np.testing.assert_allclose(fisher.target_covariance(info, targets), full, rtol=1e-8)


def test_embedded_information_adds_over_experiments() -> None:
    # two experiments sharing parameter 0, each with its own parameter: the 2x2 analytic case
    # [[a, b], [b, d]] gives var_0 = d / (a d - b^2) for one experiment; two identical ones
    # with separate nuisances halve it
    block = np.array([[4.0, 1.0], [1.0, 2.0]])
    one = fisher.target_covariance(block, [0])[0, 0]
    assert one == pytest.approx(2.0 / (4.0 * 2.0 - 1.0), rel=EXACT)
    two = fisher.embed(block, [0, 1], 3) + fisher.embed(block, [0, 2], 3)
    assert fisher.target_covariance(two, [0])[0, 0] == pytest.approx(one / 2, rel=EXACT)


def test_criteria_of_a_halved_covariance() -> None:
    # halving a k x k covariance: log det drops by k ln 2 and every variance by half
    before = np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 0.5], [0.0, 0.5, 2.0]])
    after = before / 2
    assert fisher.d_gain(before, after) == pytest.approx(3 * math.log(2), rel=EXACT)
    assert fisher.a_gain(before, after) == pytest.approx(0.5, rel=EXACT)
    assert fisher.d_gain(before, before) == 0.0


def test_a_target_without_information_is_refused() -> None:
    with pytest.raises(np.linalg.LinAlgError):  # no information at all
        fisher.target_covariance(np.array([[0.0, 0.0], [0.0, 1.0]]), [0])
    with pytest.raises(np.linalg.LinAlgError):  # two targets that move the data alike
        fisher.target_covariance(np.ones((2, 2)), [0, 1])
    with pytest.raises(np.linalg.LinAlgError):  # a target confounded with a nuisance
        fisher.target_covariance(np.ones((2, 2)), [0])


def test_undetermined_nuisances_do_not_hide_a_determined_target(
    rng: np.random.Generator,
) -> None:
    # J = [t, n, n, 0]: a nuisance given twice (confounded with itself) and one that moves
    # nothing; the target's variance is that of the problem with the nuisance once, [t, n]
    t, n = rng.normal(size=30), rng.normal(size=30)
    reduced = fisher.target_covariance(fisher.information(np.column_stack([t, n])), [0])
    full = fisher.information(np.column_stack([t, n, n, np.zeros(30)]))
    np.testing.assert_allclose(fisher.target_covariance(full, [0]), reduced, rtol=1e-8)
