"""Seed 001 eqs 11-13: window identities (check 001-2), rates, the ratchet and minor loops."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.constitutive import liang_rogers
from models.constitutive.elahinia_ahmadian import (
    branch_fraction,
    cooling_fraction,
    cooling_rates,
    heating_fraction,
    heating_rates,
    ratchet,
    reanchor,
)

IDENTITY_TOL = 1e-12  # check 001-2 (SEED_NOTES B 4): identities to 1e-12
RATE_RTOL = 1e-6  # eq 13 vs central differences (step 1e-4 K): truncation ~1e-9, rounding ~1e-10
LOOP_TOL = 1e-12  # a limit cycle of a contraction by ~0.5 per cycle, after 60 cycles

AS, AF, MS, MF = 88.0, 98.0, 72.0, 62.0  # degC, SEED_NOTES B 1.2
CA, CM = 10.3e6 / math.sqrt(3), 10.3e6 / math.sqrt(3)  # Pa/degC in shear, SEED_NOTES B 1.2
WINDOWS = (AS, AF, MS, MF, CA, CM)


@pytest.mark.parametrize("tau", [0.0, 16.4e6, 448e6])
@pytest.mark.parametrize("xi0", [1.0, 0.4])
def test_windows_are_shifted_by_tau_over_c(tau: float, xi0: float) -> None:
    # check 001-2: eq 11 gives xi0 at As + tau/CA and 0 at Af + tau/CA;
    # eq 12 gives xi0 at Ms + tau/CM and 1 at Mf + tau/CM
    assert heating_fraction(AS + tau / CA, tau, xi0, AS, AF, CA) == pytest.approx(
        xi0, abs=IDENTITY_TOL
    )
    assert heating_fraction(AF + tau / CA, tau, xi0, AS, AF, CA) == pytest.approx(
        0.0, abs=IDENTITY_TOL
    )
    assert cooling_fraction(MS + tau / CM, tau, xi0, MS, MF, CM) == pytest.approx(
        xi0, abs=IDENTITY_TOL
    )
    assert cooling_fraction(MF + tau / CM, tau, xi0, MS, MF, CM) == pytest.approx(
        1.0, abs=IDENTITY_TOL
    )


def test_fractions_are_clamped_outside_the_windows() -> None:
    tau = 30e6
    assert heating_fraction(AS + tau / CA - 5, tau, 0.7, AS, AF, CA) == 0.7
    assert heating_fraction(AF + tau / CA + 5, tau, 0.7, AS, AF, CA) == 0.0
    assert cooling_fraction(MS + tau / CM + 5, tau, 0.2, MS, MF, CM) == pytest.approx(
        0.2, abs=IDENTITY_TOL
    )
    assert cooling_fraction(MF + tau / CM - 5, tau, 0.2, MS, MF, CM) == pytest.approx(
        1.0, abs=IDENTITY_TOL
    )


def test_printed_forms_agree_with_the_liang_rogers_forms(rng) -> None:
    # second implementation: liang_rogers writes the same branches as xi0 f(T - tau/C)
    for T, tau, xi0 in zip(
        rng.uniform(50, 200, 50), rng.uniform(0, 500e6, 50), rng.uniform(0, 1, 50), strict=True
    ):
        assert heating_fraction(T, tau, xi0, AS, AF, CA) == pytest.approx(
            liang_rogers.heating_fraction(T, tau, xi0, AS, AF, CA), abs=IDENTITY_TOL
        )
        assert cooling_fraction(T, tau, xi0, MS, MF, CM) == pytest.approx(
            liang_rogers.cooling_fraction(T, tau, xi0, MS, MF, CM), abs=IDENTITY_TOL
        )


@pytest.mark.parametrize(
    ("heating", "T"), [(True, 96.0), (True, 101.5), (False, 70.0), (False, 64.0)]
)
def test_eq13_rates_are_the_partial_derivatives(heating: bool, T: float) -> None:
    tau, xi0, dT, dtau = 20e6, 0.8, 1e-4, 1e-4 * CA
    fraction = heating_fraction if heating else cooling_fraction
    window = (AS, AF, CA) if heating else (MS, MF, CM)
    eta_T, eta_tau = (heating_rates if heating else cooling_rates)(T, tau, xi0, *window)
    d_T = (fraction(T + dT, tau, xi0, *window) - fraction(T - dT, tau, xi0, *window)) / (2 * dT)
    d_tau = (fraction(T, tau + dtau, xi0, *window) - fraction(T, tau - dtau, xi0, *window)) / (
        2 * dtau
    )
    assert eta_T == pytest.approx(d_T, rel=RATE_RTOL)
    assert eta_tau == pytest.approx(d_tau, rel=RATE_RTOL)
    assert eta_tau == pytest.approx(-eta_T / window[2], rel=IDENTITY_TOL)  # b = -a/C


def test_rates_vanish_outside_the_windows() -> None:
    assert heating_rates(AS - 1.0, 0.0, 1.0, AS, AF, CA) == (0.0, 0.0)
    assert cooling_rates(MS + 1.0, 0.0, 0.0, MS, MF, CM) == (0.0, 0.0)


def test_ratchet_only_lets_heating_lower_and_cooling_raise_xi() -> None:
    assert ratchet(True, 0.6, 0.7) == 0.6 and ratchet(True, 0.6, 0.5) == 0.5
    assert ratchet(False, 0.6, 0.5) == 0.6 and ratchet(False, 0.6, 0.7) == 0.7


def _cycle(xi: float, memory: list[float], path: np.ndarray, heating: bool, tau: float) -> float:
    """Drive the ratchet with re-anchoring along a temperature path (the stepper's logic)."""
    for T in path:
        eq = branch_fraction(heating, T, tau, memory[0 if heating else 1], *WINDOWS)
        new = ratchet(heating, xi, eq)
        if new != xi:
            memory[1 if heating else 0] = reanchor(heating, new, T, tau, *WINDOWS)
        xi = new
    return xi


def test_partial_cycles_stay_bounded_continue_from_the_turn_and_close() -> None:
    tau = 20e6
    shift = tau / CA
    hot, cold = AS + shift + 6.0, MF + shift + 5.0  # both inside their windows
    up, down = np.linspace(cold - 20, hot, 400), np.linspace(hot, cold, 400)
    xi, memory, turns = 1.0, [1.0, 1.0], []
    for _ in range(60):
        xi = _cycle(xi, memory, up, True, tau)
        turns.append(xi)
        first = branch_fraction(False, down[1], tau, memory[1], *WINDOWS)
        assert first == pytest.approx(xi, abs=1e-15), "cooling starts from its turning point"
        xi = _cycle(xi, memory, down, False, tau)
        assert 0.0 <= xi <= 1.0
        turns.append(xi)
    # limit cycle: xi_hot = f_H (f_C + xi_hot (1 - f_C)), a contraction with a closed form
    f_h = liang_rogers.heating_shape(hot - shift, AS, AF)
    f_c = liang_rogers.cooling_shape(cold - shift, MS, MF)
    fixed = f_h * f_c / (1.0 - f_h * (1.0 - f_c))
    assert turns[-2] == pytest.approx(fixed, abs=LOOP_TOL)
    assert turns[-2] == pytest.approx(turns[-4], abs=LOOP_TOL), "the minor loop closes"
    assert turns[-1] == pytest.approx(turns[-3], abs=LOOP_TOL)
    assert 0.05 < fixed < 0.95, "a genuine minor loop, not the major one"
