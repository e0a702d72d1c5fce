"""Seed 001 eq 10 (secant shear law): reference state, the gamma_L form, inverse, von Mises."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.constitutive.shear_law import (
    shear_modulus,
    shear_strain,
    shear_stress,
    von_mises_shear,
)

IDENTITY_RTOL = 1e-12  # closed-form identities: rounding only
PRINTED_MPA = 0.005e6  # SEED_NOTES prints 5.95 MPa/K: half a unit of its last digit

GA, GM, GAMMA_L, THETA = 31.2e9, 10.5e9, 0.0693, 0.55e6  # SEED_NOTES B 1.2
TAU_INST = 16.4e6  # Pa, about the seed rig's preload stress (SEED_NOTES B 1.3: 5 N)


def test_modulus_is_the_rule_of_mixtures() -> None:
    assert shear_modulus(1.0, GA, GM) == GM and shear_modulus(0.0, GA, GM) == GA
    assert shear_modulus(0.25, GA, GM) == pytest.approx(0.25 * GM + 0.75 * GA, rel=IDENTITY_RTOL)


def test_installed_state_carries_the_preload() -> None:
    # xi_inst = 1, gamma_inst = gamma_L, T = T_inst: tau = tau_inst (SEED_NOTES B 1.1 eq 10)
    assert shear_stress(GAMMA_L, 1.0, 0.0, TAU_INST, GAMMA_L, GA, GM, THETA) == pytest.approx(
        TAU_INST, rel=IDENTITY_RTOL
    )


@pytest.mark.parametrize("xi", [0.0, 0.3, 0.676, 1.0])
def test_secant_form_with_omega_equals_the_transformation_strain_form(xi: float, rng) -> None:
    # Omega = -gamma_L G(xi): tau - tau_inst = G (gamma - gamma_L xi) + Theta/sqrt3 dT
    for gamma, dT in zip(rng.uniform(-0.01, 0.08, 5), rng.uniform(0.0, 170.0, 5), strict=True):
        g = xi * GM + (1 - xi) * GA
        expected = TAU_INST + g * (gamma - GAMMA_L * xi) + THETA / math.sqrt(3.0) * dT
        got = shear_stress(gamma, xi, dT, TAU_INST, GAMMA_L, GA, GM, THETA)
        assert got == pytest.approx(expected, rel=IDENTITY_RTOL)


def test_strain_inverts_the_stress(rng) -> None:
    for gamma, xi, dT in zip(
        rng.uniform(-0.01, 0.08, 20), rng.uniform(0, 1, 20), rng.uniform(0, 170, 20), strict=True
    ):
        tau = shear_stress(gamma, xi, dT, TAU_INST, GAMMA_L, GA, GM, THETA)
        back = shear_strain(tau, xi, dT, TAU_INST, GAMMA_L, GA, GM, THETA)
        np.testing.assert_allclose(back, gamma, rtol=0, atol=IDENTITY_RTOL * GAMMA_L)


def test_blocked_spring_at_10_s_carries_the_reconstructed_stress() -> None:
    # blocked: gamma = gamma_L; SEED_NOTES B 1.3: xi(10 s) = 0.676, T = 167.1 degC, tau = 448 MPa
    tau = shear_stress(GAMMA_L, 0.676, 167.1 - 25.0, TAU_INST, GAMMA_L, GA, GM, THETA)
    assert tau == pytest.approx(448e6, rel=0.01)  # the table's rounding of xi moves tau ~0.3 %


def test_von_mises_gives_the_shear_stress_coefficient() -> None:
    # SEED_NOTES B 1.2: C_A, C_M (shear) = 5.95 MPa/K = 10.3 MPa/K / sqrt 3
    assert von_mises_shear(10.3e6) == pytest.approx(5.95e6, abs=PRINTED_MPA)
