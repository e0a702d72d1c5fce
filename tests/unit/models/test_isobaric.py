"""isobaric (ASTM E3097): stress-shifted windows, minor loops and the recovered strain."""

from __future__ import annotations

import numpy as np
import pytest

from models.base import Simulation
from models.constitutive import liang_rogers, tanaka
from models.devices.isobaric import KINETICS, Isobaric
from models.errors import ParameterError, ProtocolError, SetupError
from models.parameters import ParameterSet
from models.protocol import Protocol

WINDOW_TOL = 1e-9  # the bound for the closed-form window end points
IDENTITY_RTOL = 1e-12  # algebraic identities of the strain: rounding only
PROBE = 1e-3  # K; just inside a window the fraction must already have moved

DEVICE = Isobaric()
SIGMA = 150e6  # Pa


def params(values: dict[str, float] | None = None) -> ParameterSet:
    return ParameterSet.from_specs(DEVICE.parameters).with_values(values or {})


def linear_path(times: list[float], temperatures: list[float]) -> Protocol:
    return Protocol("temperature", "degC", np.array(times), np.array(temperatures), "linear")


def run(
    temperature: Protocol,
    time: np.ndarray,
    p: ParameterSet | None = None,
    stress: Protocol | None = None,
    kinetics: str = "liang_rogers",
) -> Simulation:
    stress = stress or Protocol.steps("stress", "Pa", [[0.0, SIGMA]])
    return DEVICE.simulate(
        p or params(),
        {"temperature": temperature, "stress": stress},
        time,
        DEVICE.setup({"kinetics": kinetics}, 20.0),
    )


def at_temperatures(targets: list[float], low: float, high: float) -> np.ndarray:
    """Times where the cycle low -> high (0-100 s) -> low (100-200 s) passes ``targets`` twice."""
    up = [100.0 * (t - low) / (high - low) for t in targets]
    return np.unique(np.concatenate([up, [200.0 - u for u in up], [0.0, 100.0, 200.0]]))


def test_liang_rogers_loop_has_its_windows_at_the_stress_shifted_temperatures() -> None:
    p = params()
    a_s, a_f = p["As"] + SIGMA / p["CA"], p["Af"] + SIGMA / p["CA"]
    m_s, m_f = p["Ms"] + SIGMA / p["CM"], p["Mf"] + SIGMA / p["CM"]
    low, high = m_f - 20.0, a_f + 20.0
    targets = [a_s, a_s + PROBE, a_f - PROBE, a_f, m_s, m_s - PROBE, m_f + PROBE, m_f]
    time = at_temperatures(targets, low, high)
    sim = run(linear_path([0.0, 100.0, 200.0], [low, high, low]), time)
    xi = dict(zip(np.round(time, 9), sim["martensite_fraction"], strict=True))

    def on_heating(temp: float) -> float:
        return xi[round(100.0 * (temp - low) / (high - low), 9)]

    def on_cooling(temp: float) -> float:
        return xi[round(200.0 - 100.0 * (temp - low) / (high - low), 9)]

    assert on_heating(a_s) == pytest.approx(1.0, abs=WINDOW_TOL)  # As + sigma/CA
    assert on_heating(a_s + PROBE) < 1.0 - WINDOW_TOL
    assert on_heating(a_f - PROBE) > WINDOW_TOL
    assert on_heating(a_f) == pytest.approx(0.0, abs=WINDOW_TOL)  # Af + sigma/CA
    assert on_cooling(m_s) == pytest.approx(0.0, abs=WINDOW_TOL)  # Ms + sigma/CM
    assert on_cooling(m_s - PROBE) > WINDOW_TOL
    assert on_cooling(m_f + PROBE) < 1.0 - WINDOW_TOL
    assert on_cooling(m_f) == pytest.approx(1.0, abs=WINDOW_TOL)  # Mf + sigma/CM


@pytest.mark.parametrize("alpha", [0.0, 1.1e-5])
def test_recovered_strain_is_eps_l_plus_the_elastic_difference(alpha: float) -> None:
    p = params({"alpha": alpha})
    low, high = 20.0, p["Af"] + SIGMA / p["CA"] + 10.0
    time = np.linspace(0.0, 200.0, 401)
    temperature = linear_path([0.0, 100.0, 200.0], [low, high, low])
    sim = run(temperature, time, p)
    thermal = alpha * (temperature.value_at(time) - low)
    mechanical = sim["strain"] - thermal
    # eps(xi = 1) - eps(xi = 0) = eps_L + sigma/Em - sigma/Ea (closed form)
    expected = p["eps_L"] + SIGMA / p["Em"] - SIGMA / p["Ea"]
    assert mechanical[0] - mechanical[200] == pytest.approx(expected, rel=IDENTITY_RTOL)
    assert mechanical[-1] == pytest.approx(mechanical[0], rel=IDENTITY_RTOL)  # closed loop
    # everywhere: eps = sigma/E(xi) + eps_L xi + alpha (T - T_0)
    xi = sim["martensite_fraction"]
    modulus = p["Ea"] + xi * (p["Em"] - p["Ea"])
    np.testing.assert_allclose(
        sim["strain"], SIGMA / modulus + p["eps_L"] * xi + thermal, rtol=IDENTITY_RTOL
    )


LAWS = {"liang_rogers": liang_rogers, "tanaka": tanaka}


@pytest.mark.parametrize("kinetics", sorted(LAWS))
def test_partial_cycles_form_minor_loops_from_their_turning_points(kinetics: str) -> None:
    law, p = LAWS[kinetics], params()
    a_s, a_f = p["As"] + SIGMA / p["CA"], p["Af"] + SIGMA / p["CA"]
    m_s, m_f = p["Ms"] + SIGMA / p["CM"], p["Mf"] + SIGMA / p["CM"]
    # heat into the middle of the heating window, cool into the cooling window, heat again
    path = [m_f - 10.0, 0.5 * (a_s + a_f), 0.5 * (m_s + m_f), a_f + 30.0, m_f - 30.0]
    breaks = [0.0, 100.0, 200.0, 300.0, 400.0]
    time = np.linspace(0.0, 400.0, 4001)
    temperature = linear_path(breaks, path)
    sim = run(temperature, time, kinetics=kinetics)
    xi, T = sim["martensite_fraction"], temperature.value_at(time)
    assert np.all((xi >= 0.0) & (xi <= 1.0))
    turn_1, turn_2 = xi[1000], xi[2000]
    assert 0.05 < turn_1 < 0.95 and turn_1 < turn_2 < 1.0
    cooling = slice(1000, 2001)
    expected = [
        law.cooling_fraction(t, SIGMA, turn_1, p["Ms"], p["Mf"], p["CM"]) for t in T[cooling]
    ]
    np.testing.assert_allclose(xi[cooling], np.maximum(expected, turn_1), atol=WINDOW_TOL)
    heating = slice(2000, 3001)
    expected = [
        law.heating_fraction(t, SIGMA, turn_2, p["As"], p["Af"], p["CA"]) for t in T[heating]
    ]
    np.testing.assert_allclose(xi[heating], np.minimum(expected, turn_2), atol=WINDOW_TOL)
    assert np.all(np.diff(xi[:1001]) <= 0.0) and np.all(np.diff(xi[1000:2001]) >= 0.0)


def test_stress_step_moves_the_strain_elastically_while_martensitic() -> None:
    p = params()
    stress = Protocol.steps("stress", "Pa", [[0.0, 100e6], [10.0, 200e6]])
    sim = run(linear_path([0.0, 20.0], [20.0, 21.0]), np.array([9.0, 10.0]), p, stress)
    assert np.all(sim["martensite_fraction"] == 1.0)
    assert np.diff(sim["strain"])[0] == pytest.approx(100e6 / p["Em"], rel=IDENTITY_RTOL)


def test_results_do_not_depend_on_the_output_sampling() -> None:
    # the path is evaluated exactly at its break points, so a sparse request sees the same
    # turning points as a dense one
    temperature = linear_path([0.0, 30.0, 45.0, 80.0], [20.0, 88.0, 60.0, 110.0])  # two minor turns
    dense = run(temperature, np.linspace(0.0, 80.0, 8001))
    sparse_time = np.array([12.5, 40.0, 61.0, 80.0])
    sparse = run(temperature, sparse_time)
    index = np.searchsorted(dense.time, sparse_time)
    for channel in ("strain", "martensite_fraction"):
        np.testing.assert_allclose(sparse[channel], dense[channel][index], rtol=IDENTITY_RTOL)


def test_output_times_are_the_requested_ones() -> None:
    time = np.array([0.5, 7.25, 33.0])
    sim = run(linear_path([0.0, 10.0, 40.0], [20.0, 100.0, 20.0]), time)
    np.testing.assert_array_equal(sim.time, time)
    assert set(sim.outputs) == {"strain", "martensite_fraction"}


def test_seed_experiment_runs_and_recovers_the_transformation() -> None:
    experiment = DEVICE.seed_experiment()
    setup = DEVICE.setup(experiment.geometry, experiment.ambient_c)
    sim = DEVICE.simulate(params(), experiment.inputs, np.linspace(0.0, 200.0, 201), setup)
    by_name = {line.name: line for line in DEVICE.headlines(sim)}
    p = params()
    expected = p["eps_L"] + 100e6 / p["Em"] - 100e6 / p["Ea"]
    assert by_name["recovered strain"].value == pytest.approx(expected, rel=IDENTITY_RTOL)
    assert by_name["lowest martensite fraction"].value == 0.0


def test_a_start_above_the_shifted_as_is_rejected() -> None:
    with pytest.raises(ProtocolError, match="input 'temperature' must start below As"):
        run(linear_path([0.0, 10.0], [90.0, 20.0]), np.array([0.0, 10.0]))


def test_setup_and_parameter_errors_name_the_key() -> None:
    assert sorted(KINETICS) == ["brinson", "liang_rogers", "tanaka"]
    with pytest.raises(SetupError, match="geometry.kinetics"):
        DEVICE.setup({"kinetics": "brinsen"}, 20.0)
    with pytest.raises(SetupError, match="geometry.specimen"):
        DEVICE.setup({"specimen": 1}, 20.0)
    with pytest.raises(ParameterError, match="sigma_s_cr"):
        run(linear_path([0.0, 1.0], [20.0, 21.0]), np.array([1.0]),
            params({"sigma_s_cr": 300e6}))  # fmt: skip
    with pytest.raises(ProtocolError, match="input 'stress'"):
        DEVICE.simulate(
            params(),
            {"temperature": linear_path([0.0, 1.0], [20.0, 21.0]),
             "stress": Protocol.steps("current", "A", [[0.0, 1.0]])},
            np.array([1.0]),
            DEVICE.setup({}, 20.0),
        )  # fmt: skip
