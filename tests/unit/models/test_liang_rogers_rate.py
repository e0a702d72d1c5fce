"""The unswitched Liang-Rogers rate law (seed 000 eq 9): closed form, no window, the pole."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.constitutive.liang_rogers import heating_shape
from models.constitutive.liang_rogers_rate import (
    SINGULAR_DENOMINATOR,
    denominator,
    phase_angle,
    rates,
)

IDENTITY_RTOL = 1e-12  # closed-form identities: rounding only

# seed 000 Table II (SEED_NOTES A 1.2)
AS, AF, CA, D, OMEGA, THETA, XI_M = 75.0, 110.0, 10.3e6, 25e9, -2.06e9, -0.055e6, 1.0


def test_closed_form_solves_eqs_6_and_7(rng: np.random.Generator) -> None:
    a_A = math.pi / (AF - AS)
    b_A = -a_A / CA
    for T, sigma, dT, deps in zip(
        rng.uniform(20.0, 120.0, 50), rng.uniform(-1e8, 6e8, 50), rng.uniform(-20.0, 20.0, 50),
        rng.uniform(-1e-2, 1e-2, 50), strict=True,
    ):  # fmt: skip
        dsigma, dxi, den = rates(T, sigma, dT, deps, AS, AF, CA, D, OMEGA, THETA, XI_M)
        # eq 6: dsigma = D deps + Theta dT + Omega dxi
        scale = abs(D * deps) + abs(THETA * dT) + abs(OMEGA * dxi) + abs(dsigma)
        assert dsigma - (D * deps + THETA * dT + OMEGA * dxi) == pytest.approx(
            0.0, abs=IDENTITY_RTOL * scale
        )
        # eq 7: dxi = -(xi_M/2)(a_A dT + b_A dsigma) sin(a_A (T - As) + b_A sigma)
        phi = a_A * (T - AS) + b_A * sigma
        expected = -0.5 * XI_M * (a_A * dT + b_A * dsigma) * math.sin(phi)
        assert dxi == pytest.approx(expected, rel=IDENTITY_RTOL, abs=1e-300)
        assert den == pytest.approx(denominator(T, sigma, AS, AF, CA, OMEGA, XI_M), rel=1e-15)


def test_phase_angle_is_zero_at_the_stress_shifted_as() -> None:
    sigma = 2e8
    assert phase_angle(AS + sigma / CA, sigma, AS, AF, CA) == pytest.approx(0.0, abs=1e-12)
    assert phase_angle(AF + sigma / CA, sigma, AS, AF, CA) == pytest.approx(math.pi, rel=1e-12)


def test_unswitched_law_transforms_below_as() -> None:
    # at ambient (23 degC, phi_0 = -4.67 rad) the textbook window is closed, eq 9 is not
    # (SEED_NOTES A 1.3): heating from ambient lowers xi at once
    assert heating_shape(23.0, AS, AF) == 1.0
    _, dxi, den = rates(23.0, 0.0, 21.0, 0.0, AS, AF, CA, D, OMEGA, THETA, XI_M)
    assert dxi < 0.0 and den > 1.0


def test_denominator_vanishes_where_omega_s_b_a_is_one() -> None:
    # 1 - Omega s b_A = 0 at sin(phi) = 2 C_A / (xi_M Omega a_A) < 0 (phi just past -pi: s > 0)
    a_A = math.pi / (AF - AS)
    phi = -math.pi + math.asin(-2.0 * CA / (XI_M * OMEGA * a_A))
    T = AS + phi / a_A  # sigma = 0
    assert math.sin(phi) < 0.0
    assert denominator(T, 0.0, AS, AF, CA, OMEGA, XI_M) == pytest.approx(0.0, abs=1e-12)
    # approaching the pole the stress rate is its numerator over a vanishing denominator
    near = T - 1e-4
    dsigma, _, den = rates(near, 0.0, 1.0, 0.0, AS, AF, CA, D, OMEGA, THETA, XI_M)
    s_near = -0.5 * XI_M * math.sin(a_A * (near - AS))
    numerator = THETA + OMEGA * s_near * a_A  # eq 9 with deps/dt = 0, dT/dt = 1 K/s
    assert 0.0 < den < SINGULAR_DENOMINATOR
    assert dsigma == pytest.approx(numerator / den, rel=1e-9)
    assert abs(dsigma) > abs(numerator) / SINGULAR_DENOMINATOR
