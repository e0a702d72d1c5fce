"""Seed 001 eqs 1-9 and 15: identities of check 001-1, the installed state and the pennation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.elements.spring_large import (
    coil_diameter,
    cos_pennation,
    deflection,
    deflection_from_force,
    deflection_from_stress,
    follower_displacement,
    pitch_angle,
    sine_at_strain,
    spring_length,
    spring_length_from_sine,
    stress_factor,
    surface_shear_strain,
    wahl_factor,
)

IDENTITY_RTOL = 1e-12  # check 001-1 (SEED_NOTES B 4): identities to 1e-12 relative
PRINTED_DEG = 0.05  # SEED_NOTES prints angles to 0.1 deg: half a unit of the last digit
PRINTED_MM = 0.05e-3  # lengths printed to 0.1 mm
PRINTED_HUNDREDTH = 0.005  # values printed to two decimals
PRINTED_WHOLE_DEG = 0.5  # the 54 deg pennation at full stroke is printed to 1 deg
LAST_DIGIT_MM = 0.01e-3  # L_0 = 5.585 mm sits on the rounding edge of the printed 5.58 mm

# SEED_NOTES B 1.2: d, D_0, alpha_0, n, nu, gamma_L
D, D0, ALPHA0, N, NU, GAMMA_L = 0.508e-3, 2.89e-3, math.radians(1.0), 8.38, 0.33, 0.0693
ALPHAS = np.radians([1.0, 5.0, 21.8, 40.0, 70.0])


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("G", [10.5e9, 31.2e9])
def test_eq1_with_eq6_is_eq7(alpha: float, G: float) -> None:
    # check 001-1: x of eq 1 under F = tau / (8 D / (pi d^3)) equals x of eq 7 under tau
    tau = 300e6
    F = tau / stress_factor(coil_diameter(alpha, D0, ALPHA0), D, False)
    assert deflection_from_force(F, alpha, N, D0, ALPHA0, D, G, NU) == pytest.approx(
        deflection_from_stress(tau, alpha, N, D0, ALPHA0, D, G, NU), rel=IDENTITY_RTOL
    )


@pytest.mark.parametrize("alpha", ALPHAS)
def test_eq2_gives_eq4_and_eq5_inverts_it(alpha: float) -> None:
    # check 001-1: L_0 - L(alpha) of eq 2 is eq 4; both forms of eq 2 agree; eq 5 inverts eq 4
    L = spring_length(alpha, N, D0, ALPHA0, D)
    assert L == pytest.approx(
        spring_length_from_sine(math.sin(alpha), N, D0, ALPHA0, D), rel=IDENTITY_RTOL
    )
    x = deflection(alpha, N, D0, ALPHA0)
    L0 = spring_length(ALPHA0, N, D0, ALPHA0, D)
    assert x == pytest.approx(L0 - L, rel=IDENTITY_RTOL, abs=IDENTITY_RTOL * L0)
    assert pitch_angle(x, N, D0, ALPHA0) == pytest.approx(alpha, rel=IDENTITY_RTOL)


@pytest.mark.parametrize("alpha", ALPHAS[1:])
@pytest.mark.parametrize("G", [10.5e9, 31.2e9])
def test_eq7_with_eq4_is_eq9(alpha: float, G: float) -> None:
    # check 001-1: eq 7 at tau = G gamma(eq 9) gives back the deflection of eq 4
    gamma = surface_shear_strain(math.sin(alpha), D, D0, ALPHA0, NU)
    assert deflection_from_stress(G * gamma, alpha, N, D0, ALPHA0, D, G, NU) == pytest.approx(
        deflection(alpha, N, D0, ALPHA0), rel=IDENTITY_RTOL
    )


def test_installed_state_is_the_reconstructed_one() -> None:
    # SEED_NOTES B 1.2: gamma_inst = gamma_L gives L_0 = 5.58 mm, L_inst = 32.5 mm, alpha = 21.8 deg;
    # B 1.2: D = 2.68 mm at installation
    s = sine_at_strain(GAMMA_L, D, D0, ALPHA0, NU)
    assert surface_shear_strain(s, D, D0, ALPHA0, NU) == pytest.approx(GAMMA_L, rel=IDENTITY_RTOL)
    assert math.degrees(math.asin(s)) == pytest.approx(21.8, abs=PRINTED_DEG)
    assert spring_length_from_sine(s, N, D0, ALPHA0, D) == pytest.approx(32.5e-3, abs=PRINTED_MM)
    assert spring_length(ALPHA0, N, D0, ALPHA0, D) == pytest.approx(5.58e-3, abs=LAST_DIGIT_MM)
    assert coil_diameter(math.asin(s), D0, ALPHA0) == pytest.approx(
        2.68e-3, abs=PRINTED_HUNDREDTH * 1e-3
    )


def test_wahl_factor_of_the_installed_coil() -> None:
    # SEED_NOTES B 1.1 eq 6: C = D/d ~ 5.3 gives K_W = 1.29
    assert wahl_factor(2.68 / 0.508) == pytest.approx(1.29, abs=PRINTED_HUNDREDTH)
    assert stress_factor(2.68e-3, D, True) / stress_factor(2.68e-3, D, False) == pytest.approx(
        wahl_factor(2.68 / 0.508), rel=IDENTITY_RTOL
    )


def test_pennation_keeps_the_anchor_offset_and_gives_the_full_stroke() -> None:
    # eq 15 with L sin alpha_p = w; SEED_NOTES B 1.3: x_f = 28.9 mm at full recovery (L = L_0),
    # B 1.2: the pennation angle grows from 8 deg to 54 deg
    L_inst = spring_length_from_sine(sine_at_strain(GAMMA_L, D, D0, ALPHA0, NU), N, D0, ALPHA0, D)
    L0 = spring_length(ALPHA0, N, D0, ALPHA0, D)
    alpha_p = math.radians(8.0)
    w = L_inst * math.sin(alpha_p)
    assert follower_displacement(L_inst, L_inst, alpha_p) == pytest.approx(
        0.0, abs=IDENTITY_RTOL * L_inst
    )
    assert follower_displacement(L0, L_inst, alpha_p) == pytest.approx(28.9e-3, abs=PRINTED_MM)
    cos_p = cos_pennation(L0, w)
    assert L0 * math.sqrt(1 - cos_p**2) == pytest.approx(w, rel=IDENTITY_RTOL)
    assert math.degrees(math.acos(cos_p)) == pytest.approx(54.0, abs=PRINTED_WHOLE_DEG)
    limit = math.degrees(math.asin(L0 / L_inst))  # B 1.2: the pennation limit, 9.9 deg
    assert limit == pytest.approx(9.9, abs=PRINTED_DEG)
