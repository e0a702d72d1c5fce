"""Static curvature model of seed 003 (eqs 18-26): checks 003-1, 003-2 and SEED_NOTES A 2.3."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.elements.bending_rod import (
    actuating_branch,
    max_curvature,
    recovered_curvature,
    restoring_branch,
    restoring_wire_curvature,
    rod_curvature,
    second_moment,
    stiffness_ratio,
)
from models.errors import ParameterError
from models.parameter_sets.seed003 import PAPER_K_MAX, SEED_003

CLOSED_FORM = 1e-12  # check 003-1: closed forms, rounding only
PAPER_BAND = 0.05  # check 003-2: k_max against the measured 28.5 1/m, +-5 %
PRINTED_2 = 5e-3  # half a unit of the 2nd decimal printed in SEED_NOTES A 2.3
PRINTED_3 = 5e-4  # half a unit of the 3rd decimal printed in SEED_NOTES A 2.3

P = {name: value for name, (value, _) in SEED_003.items()}
ALPHA_M = stiffness_ratio(P["E_rod"], P["R_r"], P["Em"], wire_radius=P["r_s"])
ALPHA_A = stiffness_ratio(P["E_rod"], P["R_r"], P["Ea"], wire_radius=P["r_s"])
K_MAX = max_curvature(P["k_r"], ALPHA_M)
K_MAX2 = restoring_wire_curvature(K_MAX, ALPHA_M, P["d_1"])


def test_alpha_from_table_1() -> None:
    # check 003-1: alpha = E R_r^4 / (E^a r_s^4) (the pi/4 of both second moments cancels)
    for alpha, e_wire, printed in ((ALPHA_A, P["Ea"], 1.498), (ALPHA_M, P["Em"], 2.063)):
        closed = P["E_rod"] * P["R_r"] ** 4 / (e_wire * P["r_s"] ** 4)
        assert alpha == pytest.approx(closed, rel=CLOSED_FORM)
        assert abs(alpha - printed) <= PRINTED_3  # SEED_NOTES A 2.3 table
    assert second_moment(P["r_s"]) == pytest.approx(math.pi * P["r_s"] ** 4 / 4, rel=CLOSED_FORM)


def test_eq_26_branches_equal_eq_18() -> None:
    # check 003-1: both cases of eq 26 are eq 18 with k' = (1 - R) k_r (d_1 = 0) or R k'_max2
    EI = P["E_rod"] * second_moment(P["R_r"])
    EaIa = P["Em"] * second_moment(P["r_s"])
    for R in np.linspace(0.0, 1.0, 11):
        k1 = (1 - R) * P["k_r"]
        eq18_w1 = k1 * EaIa / (EI + 0.0 * k1 * EaIa)
        assert actuating_branch(R, P["k_r"], ALPHA_M) == pytest.approx(eq18_w1, rel=CLOSED_FORM)
        k2 = R * K_MAX2
        eq18_w2 = k2 * EaIa / (EI + P["d_1"] * k2 * EaIa)
        got = restoring_branch(R, K_MAX2, ALPHA_M, P["d_1"])
        assert got == pytest.approx(eq18_w2, rel=CLOSED_FORM, abs=0.0)
        assert got == pytest.approx(recovered_curvature(k2, ALPHA_M, P["d_1"]), rel=CLOSED_FORM)


def test_eq_21_inverse_round_trip() -> None:
    # check 003-1: k'_max2 from k_max, then eq 21 forward gives k_max back
    for k_max in (5.0, 18.0, K_MAX, 28.5):
        k2 = restoring_wire_curvature(k_max, ALPHA_M, P["d_1"])
        assert k2 / (ALPHA_M + P["d_1"] * k2) == pytest.approx(k_max, rel=CLOSED_FORM)
    assert restoring_branch(1.0, K_MAX2, ALPHA_M, P["d_1"]) == pytest.approx(K_MAX, rel=CLOSED_FORM)


def test_k_max_against_the_measured_curvature() -> None:
    # check 003-2: eq 25 with E_M gives 27.63 1/m against the measured 28.5 1/m (+-5 %)
    assert abs(K_MAX - 27.63) <= PRINTED_2
    assert abs(K_MAX / PAPER_K_MAX - 1.0) <= PAPER_BAND


def test_the_other_readings_of_seed_notes_a_2_3() -> None:
    k_r, d_1 = P["k_r"], P["d_1"]
    assert abs(max_curvature(k_r, ALPHA_A) - 38.05) <= PRINTED_2  # eq 25 with E_A
    assert abs(k_r / (1.0 + ALPHA_M) - 18.61) <= PRINTED_2  # moment balance, E_M
    assert abs(k_r / (1.0 + ALPHA_A) - 22.82) <= PRINTED_2  # moment balance, E_A
    assert abs(recovered_curvature(k_r, ALPHA_M, d_1) - 25.52) <= PRINTED_2  # eq 21, E_M
    assert abs(recovered_curvature(k_r, ALPHA_A, d_1) - 34.15) <= PRINTED_2  # eq 21, E_A


def test_combined_curvature_is_each_case_of_eq_26_where_it_applies() -> None:
    for R in np.linspace(0.0, 1.0, 21):
        # w2 martensite (not heated): the actuating case
        both = rod_curvature(R, 1.0, P["k_r"], K_MAX2, ALPHA_M, P["d_1"])
        assert both == pytest.approx(actuating_branch(R, P["k_r"], ALPHA_M), rel=CLOSED_FORM)
        # w1 austenite (held hot): the restoring case
        both = rod_curvature(0.0, R, P["k_r"], K_MAX2, ALPHA_M, P["d_1"])
        expected = restoring_branch(R, K_MAX2, ALPHA_M, P["d_1"])
        assert both == pytest.approx(expected, rel=CLOSED_FORM, abs=0.0)


def test_eq_21_cannot_invert_beyond_the_offset_limit() -> None:
    with pytest.raises(ParameterError, match="'d_1'"):
        restoring_wire_curvature(400.0, ALPHA_M, P["d_1"])
