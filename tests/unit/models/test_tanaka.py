"""Tanaka exponential kinetics: the 1 %/99 % window definitions, boundedness, minor loops."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.constitutive import tanaka
from models.devices.isobaric import Isobaric
from models.parameters import ParameterSet
from models.protocol import Protocol

IDENTITY_TOL = 1e-12  # closed-form identities: rounding only
BRANCH_TOL = 1e-9  # device path against the scalar branch functions

AS, AF, MS, MF, CA, CM = 68.0, 78.0, 52.0, 42.0, 10.3e6, 8.0e6
SIGMA = 120e6  # Pa


@pytest.mark.parametrize("xi0", [1.0, 0.63])
def test_heating_leaves_1_percent_at_the_shifted_af(xi0: float) -> None:
    start, finish = AS + SIGMA / CA, AF + SIGMA / CA
    assert tanaka.heating_fraction(start, SIGMA, xi0, AS, AF, CA) == pytest.approx(
        xi0, abs=IDENTITY_TOL
    )
    assert tanaka.heating_fraction(finish, SIGMA, xi0, AS, AF, CA) == pytest.approx(
        0.01 * xi0, abs=IDENTITY_TOL
    )


@pytest.mark.parametrize("xi_a", [0.0, 0.3])
def test_cooling_transforms_99_percent_by_the_shifted_mf(xi_a: float) -> None:
    start, finish = MS + SIGMA / CM, MF + SIGMA / CM
    assert tanaka.cooling_fraction(start, SIGMA, xi_a, MS, MF, CM) == pytest.approx(
        xi_a, abs=IDENTITY_TOL
    )
    assert tanaka.cooling_fraction(finish, SIGMA, xi_a, MS, MF, CM) == pytest.approx(
        xi_a + 0.99 * (1.0 - xi_a), abs=IDENTITY_TOL
    )


def test_matches_tanakas_exponent_form(rng: np.random.Generator) -> None:
    # xi = exp[a_A (As - T) + b_A sigma] and xi = 1 - exp[a_M (Ms - T) + b_M sigma] (Tanaka 1986)
    a_A, a_M = math.log(100.0) / (AF - AS), math.log(100.0) / (MS - MF)
    for T, sigma in zip(rng.uniform(0.0, 150.0, 40), rng.uniform(0.0, 3e8, 40), strict=True):
        if T > AS + sigma / CA:
            expected = math.exp(a_A * (AS - T) + a_A / CA * sigma)
            assert tanaka.heating_fraction(T, sigma, 1.0, AS, AF, CA) == pytest.approx(
                expected, rel=IDENTITY_TOL
            )
        if T < MS + sigma / CM:
            expected = 1.0 - math.exp(a_M * (T - MS) - a_M / CM * sigma)
            assert tanaka.cooling_fraction(T, sigma, 0.0, MS, MF, CM) == pytest.approx(
                expected, rel=IDENTITY_TOL
            )


def test_branches_are_bounded_and_monotone(rng: np.random.Generator) -> None:
    x = np.sort(rng.uniform(-100.0, 300.0, 500))
    start = rng.uniform(0.0, 1.0, 500)
    heat = np.array([tanaka.heating_shape(v, AS, AF) for v in x])
    cool = np.array([tanaka.cooling_shape(v, MS, MF) for v in x])
    assert np.all((heat >= 0.0) & (heat <= 1.0)) and np.all(np.diff(heat) <= 0.0)
    assert np.all((cool >= 0.0) & (cool <= 1.0)) and np.all(np.diff(cool) <= 0.0)
    for v, s in zip(x, start, strict=True):
        assert 0.0 <= tanaka.heating_fraction(v, 0.0, s, AS, AF, CA) <= s
        assert s <= tanaka.cooling_fraction(v, 0.0, s, MS, MF, CM) <= 1.0


def test_memory_reanchors_through_the_current_state() -> None:
    # heating amplitude through a point on a heating branch gives back the branch's amplitude
    x = 0.5 * (AS + AF)
    xi = 0.4 * tanaka.heating_shape(x, AS, AF)
    assert tanaka.heating_amplitude_through(xi, x, AS, AF) == pytest.approx(0.4, rel=IDENTITY_TOL)
    x = 0.5 * (MS + MF)
    xi = 0.2 + 0.8 * tanaka.cooling_shape(x, MS, MF)
    assert tanaka.cooling_base_through(xi, x, MS, MF) == pytest.approx(0.2, rel=IDENTITY_TOL)


def test_minor_loop_in_the_isobaric_device_returns_along_its_own_branches() -> None:
    device = Isobaric()
    p = ParameterSet.from_specs(device.parameters).with_values({"CM": CM})
    a_s, a_f = p["As"] + SIGMA / p["CA"], p["Af"] + SIGMA / p["CA"]
    m_f = p["Mf"] + SIGMA / CM
    # heat into the heating window and back to the start temperature: xi returns along the
    # cooling branch from the turning point and ends below 1 (partial reverse transformation)
    temperature = Protocol(
        kind="temperature",
        time=np.array([0.0, 50.0, 100.0]),
        values=np.array([m_f - 5.0, 0.5 * (a_s + a_f), m_f - 5.0]),
        interpolation="linear",
    )
    time = np.linspace(0.0, 100.0, 1001)
    sim = device.simulate(
        p,
        {"temperature": temperature, "stress": Protocol.steps("stress", [[0.0, SIGMA]])},
        time,
        setup=device.setup({"kinetics": "tanaka"}, 20.0),
    )
    xi, T = sim["martensite_fraction"], temperature.value_at(time)
    turn = xi[500]
    expected = tanaka.heating_fraction(0.5 * (a_s + a_f), SIGMA, 1.0, p["As"], p["Af"], p["CA"])
    assert turn == pytest.approx(expected, abs=BRANCH_TOL)
    back = [tanaka.cooling_fraction(t, SIGMA, turn, p["Ms"], p["Mf"], CM) for t in T[500:]]
    np.testing.assert_allclose(xi[500:], back, atol=BRANCH_TOL)
    assert turn < xi[-1] < 1.0 and xi[-1] > turn + 0.99 * (1.0 - turn) - BRANCH_TOL
