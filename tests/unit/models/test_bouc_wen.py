"""Bouc law with intrinsic time (seed 002 eqs 11-13): check 002-3 and SEED_NOTES B 2.3 numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from models.constitutive.bouc_wen import (
    branch_z,
    calibrate_A,
    first_loading_force,
    hysteretic_path,
    loop_area,
    muscle_force,
    stabilised_tip,
    tangent_stiffness,
)
from models.errors import ParameterError
from models.parameter_sets.seed002 import SEED_002

ODE_ATOL_N = 1e-6  # check 002-3: ODE (solve_ivp, rtol 1e-11) vs closed form
AREA_RTOL = 1e-3  # check 002-3: numerical loop area (trapezoid on 20001 points) vs closed form
EXACT_RTOL = 1e-9  # check 002-4 and closed-form identities: rounding only
PRINTED_3 = 5e-4  # half a unit of the 3rd decimal printed in SEED_NOTES B 2.3
PRINTED_2 = 5e-3  # half a unit of the 2nd decimal printed in SEED_NOTES B 2.3

A0, A, BETA = SEED_002["A0"][0], SEED_002["A"][0], SEED_002["beta"][0]
DELTA = 3.0e-3  # m, the 0-3 mm stroke of SEED_NOTES B 2.3
N_PER_MM = 1e3  # N/m per N/mm
N_MM = 1e-3  # J per N mm


def sinusoid(t: np.ndarray) -> np.ndarray:
    """0-3 mm cosine stroke with period 1 s; extrema at t = 0, 0.5, 1, ..."""
    return 0.5 * DELTA * (1.0 - np.cos(2.0 * np.pi * t))


def test_ode_agrees_with_the_closed_form() -> None:
    # check 002-3: dz/dt = (A - beta z sign(du/dt)) du/dt integrated by solve_ivp
    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        du = 0.5 * DELTA * 2.0 * np.pi * math.sin(2.0 * np.pi * t)
        return np.array([(A - BETA * z[0] * math.copysign(1.0, du)) * du])

    t = np.linspace(0.0, 3.0, 3001)  # contains every extremum, so u is monotone between samples
    ode = solve_ivp(rhs, (0.0, 3.0), [0.0], t_eval=t, rtol=1e-11, atol=1e-13, max_step=1e-3)
    assert ode.success
    closed = muscle_force(sinusoid(t), A0, A, beta=BETA)
    np.testing.assert_allclose(A0 * sinusoid(t) + ode.y[0], closed, rtol=0, atol=ODE_ATOL_N)


def test_loop_area_agrees_with_numerical_integration_and_the_seed_notes() -> None:
    t = np.linspace(0.0, 5.0, 100001)
    u, w = sinusoid(t), muscle_force(sinusoid(t), A0, A, beta=BETA)
    last = t >= 4.0  # the fifth cycle: stabilised (contraction e^-6 per cycle)
    numeric = np.trapezoid(w[last], u[last])  # loading runs above unloading: w du > 0
    closed = loop_area(DELTA, A, BETA)
    assert numeric == pytest.approx(closed, rel=AREA_RTOL)
    # SEED_NOTES B 2.3: loop area 10.016 N mm
    assert abs(closed / N_MM - 10.016) <= PRINTED_3


def test_stabilised_tip_and_shakedown_rate() -> None:
    t = np.concatenate([np.arange(0.0, 6.0, 0.5), [6.0]])  # extrema only: exact branches
    z = hysteretic_path(sinusoid(t), 0.0, A, BETA)
    tops = z[1::2]  # z at u = 3 mm, cycle by cycle
    tip = stabilised_tip(DELTA, A, BETA)
    assert tops[-1] == pytest.approx(tip, rel=EXACT_RTOL)
    # the deviation of the tip shrinks by exp(-2 beta Delta) per cycle (0.0025, SEED_NOTES B 2.3)
    ratio = (tops[1] - tip) / (tops[0] - tip)
    assert ratio == pytest.approx(math.exp(-2.0 * BETA * DELTA), rel=EXACT_RTOL * 1e3)
    assert abs(math.exp(-2.0 * BETA * DELTA) - 0.0025) <= 5e-5  # printed to 2 significant
    # SEED_NOTES B 2.3: stabilised cyclic peak 9.81 N
    assert abs(A0 * DELTA + tip - 9.81) <= PRINTED_2


def test_first_loading_matches_the_calibration_and_the_force_table() -> None:
    # check 002-4: A is calibrated so that virgin loading to 3 mm gives 10 N (definitional)
    assert first_loading_force(DELTA, A0, A, beta=BETA) == pytest.approx(10.0, rel=EXACT_RTOL)
    assert A == pytest.approx(calibrate_A(10.0, DELTA, A0, beta=BETA), rel=EXACT_RTOL)
    assert abs(A / N_PER_MM - 4.21) <= PRINTED_2  # SEED_NOTES B 2.2: A = 4.21 N/mm
    # SEED_NOTES B 2.3: force vs bending angle 0, 15, ..., 90 deg on virgin loading
    r_m = SEED_002["r_m"][0]
    u = r_m * np.deg2rad(np.arange(0.0, 91.0, 15.0))
    expected = [0.0, 2.66, 4.66, 6.27, 7.64, 8.86, 10.0]
    np.testing.assert_allclose(first_loading_force(u, A0, A, beta=BETA), expected, atol=PRINTED_2)
    # the recursion on a monotone ramp is the same closed form
    np.testing.assert_allclose(
        muscle_force(u, A0, A, beta=BETA), first_loading_force(u, A0, A, beta=BETA), rtol=EXACT_RTOL
    )


def test_tangent_stiffness_on_first_loading_and_reloading() -> None:
    # SEED_NOTES B 2.3: 6.21 N/mm on first loading, 10.02 N/mm on reloading (A0 + A + beta z*)
    first = tangent_stiffness(0.0, 1.0, A0, A=A, beta=BETA) / N_PER_MM
    reload = tangent_stiffness(-stabilised_tip(DELTA, A, BETA), 1.0, A0, A=A, beta=BETA) / N_PER_MM
    assert abs(first - 6.21) <= PRINTED_2
    assert abs(reload - 10.02) <= PRINTED_2
    # second implementation: central difference of the closed-form branch
    step, z0 = 1e-9, -stabilised_tip(DELTA, A, BETA)
    slope = (branch_z(z0, step, A, BETA) - branch_z(z0, -step, A, BETA)) / (2 * step)
    # at a reversal the left and right slopes differ; use the one-sided right slope
    right = (branch_z(z0, step, A, BETA) - z0) / step
    assert right + A0 == pytest.approx(reload * N_PER_MM, rel=1e-6)
    assert slope < right  # a turning point is a kink: the left slope is A - beta z* < right


def test_branch_limits_and_a_zero_step() -> None:
    assert branch_z(1.5, 0.0, A, BETA) == 1.5
    assert branch_z(0.0, 1.0, A, BETA) == pytest.approx(A / BETA, rel=EXACT_RTOL)
    assert branch_z(0.0, -1.0, A, BETA) == pytest.approx(-A / BETA, rel=EXACT_RTOL)


@pytest.mark.parametrize(("name", "values"), [("A0", (-1.0, A, BETA)), ("A", (A0, 0.0, BETA)),
                                              ("beta", (A0, A, -2.0))])  # fmt: skip
def test_invalid_constants_raise(name: str, values: tuple[float, float, float]) -> None:
    with pytest.raises(ParameterError, match=f"'{name}'"):
        A0_, A_, beta_ = values
        muscle_force(np.zeros(3), A0_, A_, beta=beta_)
