"""isobaric (ASTM E3097): stress-shifted windows, minor loops, the recovered strain, the start
from either phase, the saturating transformation strain, the strain zero and the compiled loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.base import Simulation
from models.constitutive import brinson, liang_rogers, tanaka
from models.devices import isobaric
from models.devices.isobaric import KINETICS, START_MOVE_FRACTION, Isobaric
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
    return Protocol(
        kind="temperature",
        time=np.array(times),
        values=np.array(temperatures),
        interpolation="linear",
    )


def run(
    temperature: Protocol,
    time: np.ndarray,
    p: ParameterSet | None = None,
    stress: Protocol | None = None,
    kinetics: str = "liang_rogers",
    **setup: str,
) -> Simulation:
    stress = stress or Protocol.steps("stress", [[0.0, SIGMA]])
    return DEVICE.simulate(
        p or params(),
        {"temperature": temperature, "stress": stress},
        time,
        setup=DEVICE.setup({"kinetics": kinetics, **setup}, 20.0),
    )


def windows(p: ParameterSet, sigma: float = SIGMA) -> tuple[float, float, float, float]:
    """The stress-shifted As, Af, Ms, Mf [degC]."""
    return (p["As"] + sigma / p["CA"], p["Af"] + sigma / p["CA"],
            p["Ms"] + sigma / p["CM"], p["Mf"] + sigma / p["CM"])  # fmt: skip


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
    stress = Protocol.steps("stress", [[0.0, 100e6], [10.0, 200e6]])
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
    sim = DEVICE.simulate(params(), experiment.inputs, np.linspace(0.0, 200.0, 201), setup=setup)
    by_name = {line.name: line for line in DEVICE.headlines(sim)}
    p = params()
    expected = p["eps_L"] + 100e6 / p["Em"] - 100e6 / p["Ea"]
    assert by_name["recovered strain"].value == pytest.approx(expected, rel=IDENTITY_RTOL)
    assert by_name["lowest martensite fraction"].value == 0.0


def test_setup_and_parameter_errors_name_the_key() -> None:
    assert sorted(KINETICS) == ["brinson", "liang_rogers", "tanaka"]
    with pytest.raises(SetupError, match="geometry.kinetics"):
        DEVICE.setup({"kinetics": "brinsen"}, 20.0)
    with pytest.raises(SetupError, match="geometry.specimen"):
        DEVICE.setup({"specimen": 1}, 20.0)
    with pytest.raises(SetupError, match="geometry.transformation_strain"):
        DEVICE.setup({"transformation_strain": "linear"}, 20.0)
    with pytest.raises(SetupError, match="geometry.strain_zero"):
        DEVICE.setup({"strain_zero": "coldest"}, 20.0)
    with pytest.raises(ParameterError, match="sigma_s_cr"):
        run(linear_path([0.0, 1.0], [20.0, 21.0]), np.array([1.0]),
            params({"sigma_s_cr": 300e6}))  # fmt: skip
    with pytest.raises(ProtocolError, match="input 'stress'"):
        DEVICE.simulate(
            params(),
            {
                "temperature": linear_path([0.0, 1.0], [20.0, 21.0]),
                "stress": Protocol.steps("current", [[0.0, 1.0]]),
            },
            np.array([1.0]),
            setup=DEVICE.setup({}, 20.0),
        )


# --- the start: from either phase, never rejected ---------------------------------------------


@pytest.mark.parametrize("kinetics", sorted(LAWS))
def test_a_test_starting_hot_cools_along_the_major_cooling_branch_and_keeps_its_memory(
    kinetics: str,
) -> None:
    law, p = LAWS[kinetics], params()
    a_s, a_f, m_s, m_f = windows(p)
    # start above Af (ASTM E3097 heats above Af first), cool into the cooling window, heat back
    # above Af, cool below Mf
    temperature = linear_path([0.0, 100.0, 200.0, 300.0],
                              [a_f + 20.0, 0.5 * (m_s + m_f), a_f + 20.0, m_f - 20.0])  # fmt: skip
    time = np.linspace(0.0, 300.0, 3001)
    sim = run(temperature, time, kinetics=kinetics)
    xi, T = sim["martensite_fraction"], temperature.value_at(time)
    assert sim.info["start"] == "austenite" and xi[0] == 0.0
    cooling = slice(0, 1001)  # from austenite: exactly the cooling shape
    expected = [law.cooling_fraction(t, SIGMA, 0.0, p["Ms"], p["Mf"], p["CM"]) for t in T[cooling]]
    np.testing.assert_allclose(xi[cooling], expected, atol=WINDOW_TOL)
    turn = xi[1000]
    assert 0.05 < turn < 0.95
    heating = slice(1000, 2001)  # the turning point lies below As + sigma/CA: amplitude = turn
    expected = [law.heating_fraction(t, SIGMA, turn, p["As"], p["Af"], p["CA"]) for t in T[heating]]
    np.testing.assert_allclose(xi[heating], expected, atol=WINDOW_TOL)
    again = slice(2000, 3001)
    expected = [
        law.cooling_fraction(t, SIGMA, xi[2000], p["Ms"], p["Mf"], p["CM"]) for t in T[again]
    ]
    np.testing.assert_allclose(xi[again], expected, atol=WINDOW_TOL)


@pytest.mark.parametrize("kinetics", sorted(KINETICS))
def test_in_the_hysteresis_gap_the_first_move_decides_the_phase(kinetics: str) -> None:
    p = params()
    a_s, _, m_s, _ = windows(p)
    assert m_s < a_s  # the Flexinol defaults have a gap where both phases are stable
    middle = 0.5 * (m_s + a_s)
    heated = run(linear_path([0.0, 10.0], [middle, middle + 1.0]), np.array([0.0, 10.0]),
                 kinetics=kinetics)  # fmt: skip
    cooled = run(linear_path([0.0, 10.0], [middle, middle - 1.0]), np.array([0.0, 10.0]),
                 kinetics=kinetics)  # fmt: skip
    assert heated.info["start"] == "martensite" and list(heated["martensite_fraction"]) == [1, 1]
    assert cooled.info["start"] == "austenite" and list(cooled["martensite_fraction"]) == [0, 0]
    # the martensite carries eps_L and the softer modulus: the two starts differ by exactly that
    expected = p["eps_L"] + SIGMA / p["Em"] - SIGMA / p["Ea"]
    assert heated["strain"][0] - cooled["strain"][0] == pytest.approx(expected, rel=IDENTITY_RTOL)


def test_a_start_inside_a_window_lies_on_the_branch_it_arrived_on() -> None:
    p = params()
    a_s, a_f, m_s, m_f = windows(p)
    t_heat, t_cool = a_s + 0.3 * (a_f - a_s), m_f + 0.3 * (m_s - m_f)
    heated = run(linear_path([0.0, 10.0], [t_heat, a_f + 5.0]), np.array([0.0]))
    cooled = run(linear_path([0.0, 10.0], [t_cool, m_f - 5.0]), np.array([0.0]))
    on_heating = liang_rogers.heating_fraction(t_heat, SIGMA, 1.0, p["As"], p["Af"], p["CA"])
    on_cooling = liang_rogers.cooling_fraction(t_cool, SIGMA, 0.0, p["Ms"], p["Mf"], p["CM"])
    assert heated["martensite_fraction"][0] == pytest.approx(on_heating, abs=WINDOW_TOL)
    assert cooled["martensite_fraction"][0] == pytest.approx(on_cooling, abs=WINDOW_TOL)


def test_the_start_moves_continuously_when_as_moves_past_the_first_temperature() -> None:
    # a fit may move As past T_0: the start must neither raise nor jump (a heating-first record)
    first = 80.0
    path = linear_path([0.0, 10.0], [first, 130.0])
    xi0 = []
    for a_s in np.linspace(50.0, 70.0, 81):  # As + sigma/CA from 64.6 to 84.6 degC, 0.25 K steps
        sim = run(path, np.array([0.0]), params({"As": a_s, "Af": a_s + 10.0}))
        xi0.append(sim["martensite_fraction"][0])
    xi0 = np.array(xi0)
    assert xi0[0] == 0.0 and xi0[-1] == 1.0 and np.all(np.diff(xi0) >= 0.0)
    # no step larger than the cosine's steepest slope (pi/2 per window width) times the As step
    assert np.max(np.diff(xi0)) <= math.pi / 2 * 0.25 / 10.0 + WINDOW_TOL


@pytest.mark.parametrize("kinetics", sorted(KINETICS))
@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_no_start_temperature_is_rejected(kinetics: str, direction: float) -> None:
    for first in np.linspace(-40.0, 240.0, 15):
        sim = run(linear_path([0.0, 10.0], [first, first + direction * 30.0]),
                  np.linspace(0.0, 10.0, 11), kinetics=kinetics)  # fmt: skip
        xi = sim["martensite_fraction"]
        assert np.all((xi >= 0.0) & (xi <= 1.0 + 1e-12)), first


def test_wiggles_smaller_than_the_start_move_fraction_do_not_set_the_direction() -> None:
    p = params()
    a_s, _, m_s, _ = windows(p)
    middle, span = 0.5 * (m_s + a_s), 60.0
    dip = 0.5 * START_MOVE_FRACTION * span  # sensor noise before a heating run
    heating = linear_path([0.0, 1.0, 10.0], [middle, middle - dip, middle - dip + span])
    rise = linear_path([0.0, 1.0, 10.0], [middle, middle + dip, middle + dip - span])
    assert run(heating, np.array([0.0])).info["start"] == "martensite"
    assert run(rise, np.array([0.0])).info["start"] == "austenite"
    # the direction comes from the input, not from the times asked for
    assert run(heating, np.array([0.5])).info["start"] == "martensite"


def test_brinson_from_austenite_cools_into_fully_detwinned_martensite() -> None:
    p = params()
    sigma = 200e6  # above sigma_f^cr: cooling gives detwinned martensite only
    assert sigma > p["sigma_f_cr"]
    stress = Protocol.steps("stress", [[0.0, sigma]])
    sim = run(linear_path([0.0, 100.0], [120.0, 0.0]), np.array([0.0, 100.0]), p, stress,
              kinetics="brinson")  # fmt: skip
    assert sim.info["start"] == "austenite"
    assert list(sim["martensite_fraction"]) == [0.0, 1.0]
    expected = p["eps_L"] + sigma / p["Em"] - sigma / p["Ea"] - p["alpha"] * 120.0
    assert sim["strain"][1] - sim["strain"][0] == pytest.approx(expected, rel=IDENTITY_RTOL)
    state = np.array([0.0, 0.0, 0.0, 0.0, 0.0])  # the kernel's austenite state, stepped by hand
    brinson.update(0.0, sigma, state, np.array([p[n] for n in (
        "As", "Af", "Ms", "Mf", "CA", "CM", "sigma_s_cr", "sigma_f_cr")]))  # fmt: skip
    assert state[brinson.XI_S] == 1.0


# --- the transformation strain and the strain zero ---------------------------------------------


def test_the_saturating_transformation_strain_follows_lagoudas_form() -> None:
    p = params({"H_sat": 0.05, "k_H": 1.2e-8})
    stress = np.array([-100e6, 0.0, 7e6, 100e6, 400e6])
    h = isobaric.transformation_strain(p, stress, "saturating")
    expected = np.sign(stress) * 0.05 * (1.0 - np.exp(-1.2e-8 * np.abs(stress)))
    np.testing.assert_allclose(h, expected, rtol=IDENTITY_RTOL)
    assert h[1] == 0.0 and h[0] == -h[3]
    np.testing.assert_array_equal(
        isobaric.transformation_strain(p, stress, "constant"), np.full(5, p["eps_L"])
    )


@pytest.mark.parametrize("sigma", [50e6, 150e6, 400e6])
def test_the_recovered_strain_grows_with_stress_as_h_sigma(sigma: float) -> None:
    p = params({"H_sat": 0.05, "k_H": 1.2e-8})
    a_f = p["Af"] + sigma / p["CA"]
    stress = Protocol.steps("stress", [[0.0, sigma]])
    sim = run(linear_path([0.0, 100.0], [p["Mf"] - 30.0, a_f + 10.0]), np.array([0.0, 100.0]),
              p, stress, transformation_strain="saturating")  # fmt: skip
    h = 0.05 * (1.0 - math.exp(-1.2e-8 * sigma))
    expected = h + sigma / p["Em"] - sigma / p["Ea"]
    assert sim["strain"][0] - sim["strain"][1] == pytest.approx(expected, rel=IDENTITY_RTOL)


def test_the_strain_zeroed_at_the_hottest_point_is_the_strain_less_its_value_there() -> None:
    p = params({"alpha": 1.1e-5})
    temperature = linear_path([0.0, 40.0, 100.0], [30.0, 140.0, 30.0])  # hottest at 40 s
    time = np.linspace(0.5, 99.5, 100)  # 40 s is not asked for
    zeroed = run(temperature, time, p, strain_zero="hottest")
    plain = run(temperature, np.union1d(time, [40.0]), p)
    at_hot = plain["strain"][np.searchsorted(plain.time, 40.0)]
    keep = np.isin(plain.time, time)
    np.testing.assert_allclose(
        zeroed["strain"], plain["strain"][keep] - at_hot, rtol=0.0, atol=1e-15
    )
    np.testing.assert_array_equal(zeroed.time, time)
    assert run(temperature, np.array([10.0, 40.0]), p, strain_zero="hottest")["strain"][1] == 0.0


# --- the compiled loop: no jitted function as an argument, the same numbers ---------------------


def python_single(law, temperature: np.ndarray, stress: np.ndarray, c: np.ndarray,
                  start: float) -> np.ndarray:  # fmt: skip
    """The turning-point loop in plain Python over the laws' uncompiled shape functions."""
    heating, cooling = law.heating_shape.py_func, law.cooling_shape.py_func
    xi = xi_h = xi_a = start
    out = []
    for t, s in zip(temperature, stress, strict=True):
        x_a, x_m = t - s / c[4], t - s / c[5]
        heated = xi_h * heating(x_a, c[0], c[1])
        cooled = xi_a + (1.0 - xi_a) * cooling(x_m, c[2], c[3])
        if heated < xi - isobaric.START_THRESHOLD:
            xi = heated
            f_c = cooling(x_m, c[2], c[3])
            xi_a = xi if f_c >= 1.0 else (xi - f_c) / (1.0 - f_c)
        elif cooled > xi + isobaric.START_THRESHOLD:
            xi = cooled
            f_h = heating(x_a, c[0], c[1])
            xi_h = xi if f_h <= 0.0 else xi / f_h
        out.append(xi)
    return np.array(out)


@pytest.mark.parametrize("kinetics", sorted(LAWS))
@pytest.mark.parametrize("start", [1.0, 0.0])
def test_the_compiled_loop_is_bit_identical_to_plain_python(kinetics: str, start: float) -> None:
    rng = np.random.default_rng(11)
    temperature = 60.0 + 50.0 * np.sin(np.linspace(0.0, 20.0, 2000)) + rng.normal(0.0, 5.0, 2000)
    stress = np.where(np.arange(2000) < 1000, 120e6, 60e6)  # a step: the windows move
    c = np.array([68.0, 78.0, 52.0, 42.0, 10.3e6, 9.0e6, 100e6, 170e6])
    xi, xi_s = KINETICS[kinetics](temperature, stress, c, start)
    expected = python_single(LAWS[kinetics], temperature, stress, c, start)
    np.testing.assert_array_equal(xi, expected)  # exact: the same operations in the same order
    assert xi_s is xi


def test_one_compiled_loop_serves_both_laws_without_function_arguments() -> None:
    # issue 11: jitted shape functions as arguments made one cache entry per caller (48 across
    # environments) and crashed numba's cache save; the law is an integer code now
    for kinetics in LAWS:
        for start in (1.0, 0.0):
            run(linear_path([0.0, 10.0], [20.0, 120.0 if start else -20.0]), np.array([10.0]),
                kinetics=kinetics)  # fmt: skip
    signatures = isobaric._run_single.signatures
    assert len(signatures) == 1
    assert str(signatures[0][0]) == "int64"
    assert not any("function" in str(t).lower() or "dispatcher" in str(t).lower()
                   for t in signatures[0])  # fmt: skip
