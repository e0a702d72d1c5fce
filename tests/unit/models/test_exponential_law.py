"""Exponential martensite law with minor loops (seed 003 eq 1): check 003-3 and SEED_NOTES A 2.3."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.constitutive.exponential_law import (
    COOLING,
    HEATING,
    advance,
    cooling_branch,
    fraction_path,
    heating_branch,
    major_fraction,
)
from models.errors import ParameterError
from models.parameter_sets.seed003 import AMBIENT_C, SEED_003

ROUNDING = 1e-15  # property checks are exact: only the last bit of 1 - (1 - R) may move
FORMULA_RTOL = 1e-12  # softplus form vs the printed R_a f + R_b form at moderate temperatures
PRINTED_3 = 5e-4  # half a unit of the 3rd decimal printed in SEED_NOTES A 2.3

K_H, B_H = SEED_003["k_H"][0], SEED_003["beta_H"][0]
K_C, B_C = SEED_003["k_C"][0], SEED_003["beta_C"][0]
LAW = (K_H, B_H, K_C, B_C)  # the numba kernels take the four constants in this order
LAW_KW = {"kH": K_H, "betaH": B_H, "kC": K_C, "betaC": B_C}


def random_history(rng: np.random.Generator, n: int = 4000) -> np.ndarray:
    """A wandering wire temperature in [ambient, 120 degC] with many reversals."""
    steps = rng.normal(0.0, 0.8, n)
    T = np.empty(n)
    T[0] = AMBIENT_C
    for i in range(1, n):
        T[i] = min(max(T[i - 1] + steps[i], AMBIENT_C), 120.0)
    return T


def test_minor_loop_20_72_50_reproduces_the_seed_notes() -> None:
    # SEED_NOTES A 2.3: heat 20 -> 72 degC, then cool to 50 degC: R = 0.715, then 0.732
    up = np.round(np.arange(20.0, 72.0 + 1e-9, 0.1), 10)
    down = np.round(np.arange(71.9, 50.0 - 1e-9, -0.1), 10)
    T = np.concatenate([up, down])
    R = fraction_path(T, 1.0, **LAW_KW)
    assert abs(R[up.size - 1] - 0.715) <= PRINTED_3
    assert abs(R[-1] - 0.732) <= PRINTED_3
    assert abs(major_fraction(50.0, K_C, B_C) - 0.060) <= PRINTED_3  # major cooling at 50 degC
    # largest change 0.023 per 0.1 K: at most the k/4 slope of a major curve
    assert np.abs(np.diff(R)).max() <= K_H / 4.0 * 0.1 + ROUNDING
    # the minor loop lies inside the major loop
    assert R[-1] > major_fraction(50.0, K_C, B_C)


def test_fraction_stays_in_0_1_and_inside_the_major_loop(rng: np.random.Generator) -> None:
    # check 003-3; bounds proved in the module docstring's terms (equal k, beta_C < beta_H)
    T = random_history(rng)
    R = fraction_path(T, 1.0, **LAW_KW)
    assert np.all((R >= 0.0) & (R <= 1.0))
    lower = np.array([major_fraction(t, K_C, B_C) for t in T])
    upper = np.array([heating_branch(t, AMBIENT_C, 1.0, K_H, B_H) for t in T])
    assert np.all(R >= lower - ROUNDING)
    assert np.all(R <= upper + ROUNDING)


def test_no_jump_at_reversals_and_slope_bounds(rng: np.random.Generator) -> None:
    # check 003-3: |dR/dT| <= k on every branch, hence no jump; k/4 on the major curves
    T = random_history(rng)
    R = fraction_path(T, 1.0, **LAW_KW)
    assert np.all(np.abs(np.diff(R)) <= K_H * np.abs(np.diff(T)) + ROUNDING)
    grid = np.linspace(0.0, 150.0, 15001)
    major_h = np.array([major_fraction(t, K_H, B_H) for t in grid])
    assert np.abs(np.diff(major_h)).max() <= K_H / 4.0 * (grid[1] - grid[0]) + ROUNDING
    # at a reversal the new branch starts exactly at the turning point
    for T_r, R_r in ((72.0, 0.715), (55.0, 0.2), (40.0, 0.99)):
        assert heating_branch(T_r, T_r, R_r, K_H, B_H) == R_r
        assert cooling_branch(T_r, T_r, R_r, K_C, B_C) == pytest.approx(R_r, abs=ROUNDING)


def test_heating_tends_to_0_and_cooling_to_1_from_any_origin() -> None:
    # check 003-3: common limits (R_b^H = 0, R_a^C + R_b^C = 1)
    for T_r, R_r in ((30.0, 1.0), (60.0, 0.5), (95.0, 1e-6), (50.0, 0.0)):
        assert heating_branch(1e4, T_r, R_r, K_H, B_H) == 0.0
        assert cooling_branch(-1e4, T_r, R_r, K_C, B_C) == 1.0


def test_softplus_forms_equal_the_printed_coefficients() -> None:
    # second implementation: eq 1 with R_a, R_b from the reversal rules, plain logistic f
    def f(T: float, k: float, b: float) -> float:
        return 1.0 / (1.0 + math.exp(k * (T - b)))

    for T_r, R_r, T in ((50.0, 0.9, 70.0), (66.0, 0.4, 80.0), (75.0, 0.3, 60.0), (62.0, 0.5, 45.0)):
        if T > T_r:
            Ra, Rb = R_r / f(T_r, K_H, B_H), 0.0
            got = heating_branch(T, T_r, R_r, K_H, B_H)
            expected = Ra * f(T, K_H, B_H) + Rb
        else:
            Ra = (1.0 - R_r) / (1.0 - f(T_r, K_C, B_C))
            got = cooling_branch(T, T_r, R_r, K_C, B_C)
            expected = Ra * f(T, K_C, B_C) + (1.0 - Ra)
        assert got == pytest.approx(expected, rel=FORMULA_RTOL)


def test_advance_switches_branch_only_on_a_reversal() -> None:
    R, branch, T_r, R_r = advance(60.0, 50.0, 1.0, COOLING, 20.0, 1.0, *LAW)
    assert (branch, T_r, R_r) == (HEATING, 50.0, 1.0)
    same = advance(60.0, 60.0, R, branch, T_r, R_r, *LAW)
    assert same == (R, branch, T_r, R_r)
    cooled = advance(59.0, 60.0, R, branch, T_r, R_r, *LAW)
    assert (cooled[1], cooled[2], cooled[3]) == (COOLING, 60.0, R)


@pytest.mark.parametrize(("key", "name"), [("kH", "k_H"), ("kC", "k_C")])
def test_non_positive_constants_raise(key: str, name: str) -> None:
    law = LAW_KW | {key: 0.0}
    with pytest.raises(ParameterError, match=f"'{name}'"):
        fraction_path(np.array([20.0, 30.0]), 1.0, **law)
