"""Liang-Rogers kinetics: window identities, and partial cycles that continue from their turning point."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.constitutive.liang_rogers import (
    cooling_fraction,
    cooling_shape,
    heating_fraction,
    heating_shape,
)
from models.devices.sma_wire import SmaWire
from models.parameters import ParameterSet
from models.protocol import Protocol

IDENTITY_TOL = 1e-12  # closed-form identities: rounding only
BRANCH_TOL = 1e-9  # stepper vs the analytic branch: the implicit solve is converged to 1e-13

AS, AF, MS, MF, CA, CM = 68.0, 78.0, 52.0, 42.0, 10.3e6, 8.0e6
SIGMA = 120e6  # Pa


@pytest.mark.parametrize("xi0", [1.0, 0.63])
def test_heating_window_is_shifted_by_stress(xi0: float) -> None:
    start, finish = AS + SIGMA / CA, AF + SIGMA / CA
    assert heating_fraction(start, SIGMA, xi0, AS, AF, CA) == pytest.approx(xi0, abs=IDENTITY_TOL)
    assert heating_fraction(finish, SIGMA, xi0, AS, AF, CA) == pytest.approx(0.0, abs=IDENTITY_TOL)
    assert heating_fraction(0.5 * (start + finish), SIGMA, xi0, AS, AF, CA) == pytest.approx(
        xi0 / 2, abs=IDENTITY_TOL
    )


@pytest.mark.parametrize("xi_a", [0.0, 0.3])
def test_cooling_window_is_shifted_by_stress(xi_a: float) -> None:
    start, finish = MS + SIGMA / CM, MF + SIGMA / CM
    assert cooling_fraction(start, SIGMA, xi_a, MS, MF, CM) == pytest.approx(xi_a, abs=IDENTITY_TOL)
    assert cooling_fraction(finish, SIGMA, xi_a, MS, MF, CM) == pytest.approx(1.0, abs=IDENTITY_TOL)


def test_shapes_are_clamped_outside_their_windows() -> None:
    assert heating_shape(AS - 5, AS, AF) == 1.0 and heating_shape(AF + 5, AS, AF) == 0.0
    assert cooling_shape(MS + 5, MS, MF) == 0.0 and cooling_shape(MF - 5, MS, MF) == 1.0


def test_partial_cycle_stays_bounded_and_continues_from_its_turning_point() -> None:
    device = SmaWire()
    # no latent heat, dead weight, one resistivity (with rho_eA > rho_eM a current drive runs
    # away through the window): T(t) is smooth and the branches can be checked in closed form
    p = ParameterSet.from_specs(device.parameters).with_values(
        {"dH": 0.0, "CM": CM, "rho_eA": 80e-8, "rho_eM": 80e-8}
    )
    setup = device.setup(
        {
            "wire": {"diameter_m": 2.54e-4, "length_m": 0.1},
            "load": {"kind": "dead_weight", "mass_kg": 0.3},
        },
        23.0,
    )
    # 0.49 A settles inside the heating window; then cool; then heat fully
    protocol = Protocol.steps(
        "current", [[0.0, 0.0], [0.5, 0.49], [30.0, 0.0], [60.0, 0.7], [80.0, 0.0]]
    )
    time = np.arange(0.0, 100.0, 0.01)
    sim = device.simulate(p, {"drive": protocol}, time, setup=setup)
    xi, T = sim["martensite_fraction"], sim["temperature"]
    sigma = sim["stress"][0]
    assert np.all((xi >= 0.0) & (xi <= 1.0))

    turn = np.searchsorted(time, 30.0)
    xi_turn = xi[turn]
    assert 0.1 < xi_turn < 0.9, "the first heating must stop inside the window"
    # while cooling, the fraction follows the cooling branch that starts at the turning point
    cooling = (time > 30.0) & (time < 60.0)
    expected = np.array(
        [cooling_fraction(t, sigma, xi_turn, p["Ms"], p["Mf"], CM) for t in T[cooling]]
    )
    np.testing.assert_allclose(xi[cooling], np.maximum(expected, xi_turn), atol=BRANCH_TOL)
    # no jump anywhere: a step never moves xi more than the steepest branch slope allows
    slope = 0.5 * math.pi / min(p["Af"] - p["As"], p["Ms"] - p["Mf"])
    assert np.max(np.abs(np.diff(xi))) <= slope * np.max(np.abs(np.diff(T))) * (1 + 1e-9)
    # reheating starts from the fraction reached on cooling (a minor loop, not the major curve)
    xi_r = xi[np.searchsorted(time, 60.0)]
    heating = (time > 60.0) & (time < 80.0)
    expected = np.array(
        [heating_fraction(t, sigma, xi_r, p["As"], p["Af"], p["CA"]) for t in T[heating]]
    )
    np.testing.assert_allclose(xi[heating], np.minimum(expected, xi_r), atol=BRANCH_TOL)
    assert xi[np.searchsorted(time, 80.0)] < 1e-6  # the full heating completes the transformation
