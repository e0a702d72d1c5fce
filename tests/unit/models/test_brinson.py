"""Brinson kinetics: published branch formulas at their end points, split, boundedness, loops."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.constitutive import brinson
from models.devices.isobaric import Isobaric
from models.parameters import ParameterSet
from models.protocol import Protocol

IDENTITY_TOL = 1e-12  # closed-form identities: rounding only
WINDOW_TOL = 1e-9  # the bound for window end points along a device path

B = {name: value for name, (value, _) in brinson.BRINSON_1993.items()}  # Brinson 1993 Table 1
C = np.array(
    [B["As"], B["Af"], B["Ms"], B["Mf"], B["CA"], B["CM"], B["sigma_s_cr"], B["sigma_f_cr"]]
)
S_CR, F_CR = B["sigma_s_cr"], B["sigma_f_cr"]


@pytest.mark.parametrize("xi_s0", [0.0, 0.4])
@pytest.mark.parametrize("T", [B["Ms"] - 5.0, B["Ms"] + 7.0])
def test_detwinning_branch_runs_from_xi_s0_to_one_between_the_critical_stresses(
    xi_s0: float, T: float
) -> None:
    # Brinson eq 12: above Ms the critical stresses rise by C_M (T - Ms)
    shift = B["CM"] * max(T - B["Ms"], 0.0)
    ms, cm = B["Ms"], B["CM"]
    at_start = brinson.stress_induced_fraction(T, S_CR + shift, xi_s0, ms, cm, S_CR, F_CR)
    at_finish = brinson.stress_induced_fraction(T, F_CR + shift, xi_s0, ms, cm, S_CR, F_CR)
    middle = brinson.stress_induced_fraction(
        T, 0.5 * (S_CR + F_CR) + shift, xi_s0, ms, cm, S_CR, F_CR
    )
    assert at_start == pytest.approx(xi_s0, abs=IDENTITY_TOL)
    assert at_finish == pytest.approx(1.0, abs=IDENTITY_TOL)
    assert middle == pytest.approx(0.5 * (1.0 + xi_s0), abs=IDENTITY_TOL)
    # the printed cosine form equals xi_S0 + (1 - xi_S0) g with the detwinning shape g
    sigma = S_CR + 0.3 * (F_CR - S_CR) + shift
    g = brinson.detwinning_shape(brinson.effective_stress(T, sigma, ms, cm), S_CR, F_CR)
    assert brinson.stress_induced_fraction(T, sigma, xi_s0, ms, cm, S_CR, F_CR) == pytest.approx(
        xi_s0 + (1.0 - xi_s0) * g, abs=IDENTITY_TOL
    )


def path(state: np.ndarray, temperatures: np.ndarray, sigma: float) -> np.ndarray:
    """[xi_S, xi_T] after each temperature of a path at constant stress."""
    out = np.empty((temperatures.size, 2))
    for k, T in enumerate(temperatures):
        brinson.update(T, sigma, state, C)
        out[k] = state[brinson.XI_S], state[brinson.XI_T]
    return out


def test_twinned_martensite_forms_between_ms_and_mf_without_stress() -> None:
    # Delta_T xi = (1 - xi_T0)/2 {cos[a_M (T - Mf)] + 1}: 0 at Ms, all austenite gone at Mf
    state = np.array([0.0, 0.0, 0.0, 0.0, 0.0])  # austenite
    temps = np.linspace(B["Ms"] + 5.0, B["Mf"] - 5.0, 2001)
    fractions = path(state, temps, 0.0)
    a_M = math.pi / (B["Ms"] - B["Mf"])
    inside = (temps < B["Ms"]) & (temps > B["Mf"])
    expected = 0.5 * (np.cos(a_M * (temps[inside] - B["Mf"])) + 1.0)
    np.testing.assert_allclose(fractions[inside, 1], expected, atol=IDENTITY_TOL)
    assert np.all(fractions[:, 0] == 0.0)  # no stress: nothing detwinned
    assert fractions[-1, 1] == 1.0


def test_heating_converts_both_kinds_in_proportion() -> None:
    # Brinson eq 14: xi = xi_0/2 {cos[a_A (T - As - sigma/CA)] + 1}, xi_S and xi_T scale with xi
    sigma = 50e6
    state = np.array([0.3, 0.5, 0.8, 0.3, 0.5])
    temps = np.linspace(20.0, B["Af"] + sigma / B["CA"] + 5.0, 1001)
    fractions = path(state, temps, sigma)
    total = fractions.sum(axis=1)
    a_A = math.pi / (B["Af"] - B["As"])
    x = temps - B["As"] - sigma / B["CA"]
    inside = (x > 0.0) & (x < B["Af"] - B["As"])
    np.testing.assert_allclose(
        total[inside], 0.4 * (np.cos(a_A * x[inside]) + 1.0), atol=IDENTITY_TOL
    )
    ratio = fractions[inside, 0] / fractions[inside, 1]
    np.testing.assert_allclose(ratio, 0.3 / 0.5, rtol=1e-12)
    assert total[-1] == pytest.approx(0.0, abs=IDENTITY_TOL)


def test_random_paths_stay_bounded(rng: np.random.Generator) -> None:
    state = np.array([1.0, 0.0, 1.0, 1.0, 0.0])
    temps = np.cumsum(rng.normal(0.0, 1.5, 4000)) % 80.0
    stresses = np.abs(np.cumsum(rng.normal(0.0, 8e6, 4000))) % 3e8
    for T, sigma in zip(temps, stresses, strict=True):
        brinson.update(T, sigma, state, C)
        xi_s, xi_t = state[brinson.XI_S], state[brinson.XI_T]
        assert -1e-15 <= xi_s <= 1.0 and -1e-15 <= xi_t <= 1.0 and xi_s + xi_t <= 1.0 + 1e-12


def run_isobaric(sigma: float, low: float, high: float, time: np.ndarray) -> tuple:
    device = Isobaric()
    p = ParameterSet.from_specs(device.parameters).with_values(B)
    temperature = Protocol(
        kind="temperature",
        time=np.array([0.0, 100.0, 200.0]),
        values=np.array([low, high, low]),
        interpolation="linear",
    )
    sim = device.simulate(
        p,
        {"temperature": temperature, "stress": Protocol.steps("stress", [[0.0, sigma]])},
        time,
        setup=device.setup({"kinetics": "brinson"}, 20.0),
    )
    return sim, p


def test_isobaric_cooling_window_lies_on_the_critical_stress_lines() -> None:
    sigma, low, high = 200e6, 0.0, 80.0  # above sigma_f^cr: the cooling window lies above Ms
    start = B["Ms"] + (sigma - S_CR) / B["CM"]  # sigma = sigma_s^cr + C_M (T - Ms)
    finish = B["Ms"] + (sigma - F_CR) / B["CM"]  # sigma = sigma_f^cr + C_M (T - Ms)
    times = [200.0 - 100.0 * (t - low) / (high - low) for t in (start, finish)]
    sim, p = run_isobaric(sigma, low, high, np.array([100.0, times[0], times[1], 200.0]))
    xi = sim["martensite_fraction"]
    assert xi[0] == 0.0
    assert xi[1] == pytest.approx(0.0, abs=WINDOW_TOL)
    assert xi[2] == pytest.approx(1.0, abs=WINDOW_TOL)
    # fully detwinned again: the recovered strain is eps_L plus the elastic difference
    expected = p["eps_L"] + sigma / p["Em"] - sigma / p["Ea"]
    assert sim["strain"][3] - sim["strain"][0] == pytest.approx(expected, rel=IDENTITY_TOL)


def test_below_the_critical_stress_cooling_gives_twinned_martensite_without_strain() -> None:
    sigma = 50e6  # sigma_eff < sigma_s^cr at every temperature: no detwinning on cooling
    sim, p = run_isobaric(sigma, 0.0, 80.0, np.array([0.0, 100.0, 200.0]))
    assert sim["martensite_fraction"][2] == 1.0
    # the first heating recovers eps_L; cooling brings no transformation strain back
    assert sim["strain"][2] == pytest.approx(sigma / p["Em"], rel=IDENTITY_TOL)
