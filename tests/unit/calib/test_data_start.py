"""Starting values from the data (tangent method on the sessions' temperature-deformation loops)."""

from __future__ import annotations

import numpy as np
import pytest
from smacal_testing import EXAMPLES
from support.synthetic import DEVICE, TRUTH, session

from calib.data_start import tangent_start
from calib.errors import CalibError
from calib.pipeline import ParameterChoices, fit_sessions
from calib.problem import Problem
from calib.tangent_method import largest_cycle, split_branches, turning_points
from models.elements.wire import STANDARD_GRAVITY
from models.parameters import ParameterSet

AREA = np.pi / 4 * 2.54e-4**2  # m^2, the synthetic wire (support.synthetic)
CHANNELS = ("temperature", "displacement")
# a Liang-Rogers cosine branch has its tangent corners 0.18 (Af - As) inside the window
# (1/2 - 1/pi of the width, SEED_NOTES' cosine law), i.e. 1.9 K for the synthetic wire, plus
# what 0.3 K of temperature noise moves them
COSINE_CORNER_K = 3.0
# two least-squares runs from different starts that reach one minimum agree far inside its
# standard error; a tenth of it would still tell a neighbouring minimum apart
SAME_MINIMUM_SIGMAS = 0.1
CC_RELATIVE = 0.15  # CA from two loops' corners: both shifted alike, noise on a 15 K stress shift


def test_turning_points_ignore_noise_on_plateaus(rng: np.random.Generator) -> None:
    # analytic record: 20 -> 100 -> 30 -> 80 -> 25 degC, flat stretches between, 0.3 K noise
    legs = [np.full(50, 20.0), np.linspace(20, 100, 200), np.full(50, 100.0),
            np.linspace(100, 30, 200), np.full(50, 30.0), np.linspace(30, 80, 100),
            np.linspace(80, 25, 150)]  # fmt: skip
    T = np.concatenate(legs)
    found = turning_points(T + rng.normal(0.0, 0.3, T.size), hysteresis=16.0)
    true_turns = np.cumsum([len(x) for x in legs])[[1, 3, 5]] - 1  # 100, 30 (end of ramp), 80
    # first sample, the lowest sample of the noisy 20 degC start, the three reversals, last
    assert len(found) == 6
    assert 0 <= found[1] < 50
    assert 0 <= found[2] - true_turns[0] <= 50  # somewhere on the 100 degC plateau
    assert abs(found[4] - true_turns[2]) <= 3  # the sharp 80 degC peak


def test_largest_cycle_picks_the_full_loop_not_the_minor_one() -> None:
    up, down = np.linspace(20, 120, 400), np.linspace(120, 20, 400)
    minor_up, minor_down = np.linspace(20, 75, 200), np.linspace(75, 20, 200)
    T = np.concatenate([up, down, minor_up, minor_down])
    strain = np.concatenate([np.clip((80 - up) / 10, 0, 1), np.clip((55 - down) / 10, 0, 1),
                             np.clip((80 - minor_up) / 10, 0.5, 1), np.ones(200) * 0.5])  # fmt: skip
    cycle = largest_cycle(T, strain)
    assert cycle.start == 0 and cycle.stop == 800  # ends at the minimum shared with the minor loop


def test_a_latent_heat_plateau_does_not_split_the_cooling_branch(rng: np.random.Generator) -> None:
    # cooling 110 -> 57 degC, held at 57 (latent heat) with noise, then on to 40: one branch
    T = np.concatenate([np.linspace(30, 110, 300), np.linspace(110, 57, 300),
                        57 + rng.normal(0, 0.3, 200), np.linspace(57, 40, 100)])  # fmt: skip
    heating, cooling = split_branches(T)
    assert not heating[310:].any()
    assert cooling[310:].all()


def dead_weight_session(rng: np.random.Generator, mass_kg: float):
    return session(rng, f"m{mass_kg}", {"kind": "dead_weight", "mass_kg": mass_kg}, CHANNELS)


def test_one_dead_weight_session_starts_near_the_stress_free_truth(rng) -> None:
    experiment = dead_weight_session(rng, 0.5)
    params = ParameterSet.from_specs(DEVICE.parameters, ("As", "Af", "h"))
    params = params.with_values({"CA": TRUTH["CA"], "CM": TRUTH["CM"]})
    start = tangent_start(Problem(DEVICE, experiments=(experiment,), params=params))
    assert set(start.values) == {"As", "Af"}  # Ms, Mf, CA, CM are not free
    assert start.values["As"] == pytest.approx(TRUTH["As"], abs=COSINE_CORNER_K)
    assert start.values["Af"] == pytest.approx(TRUTH["Af"], abs=COSINE_CORNER_K)
    stress = 0.5 * STANDARD_GRAVITY / AREA
    assert f"{stress / 1e6:.0f} MPa" in start.notes[0]  # a dead weight: the stress is exact


def test_two_stress_levels_give_the_clausius_clapeyron_slopes(rng) -> None:
    experiments = tuple(dead_weight_session(rng, m) for m in (0.2, 0.8))
    params = ParameterSet.from_specs(DEVICE.parameters, ("As", "Af", "Ms", "Mf", "CA", "CM"))
    start = tangent_start(Problem(DEVICE, experiments=experiments, params=params))
    assert start.values["CA"] == pytest.approx(TRUTH["CA"], rel=CC_RELATIVE)
    assert start.values["CM"] == pytest.approx(TRUTH["CM"], rel=CC_RELATIVE)
    for name in ("As", "Af", "Ms", "Mf"):
        assert start.values[name] == pytest.approx(TRUTH[name], abs=COSINE_CORNER_K), name


def test_user_values_and_fixed_parameters_keep_their_start(rng) -> None:
    params = ParameterSet.from_specs(DEVICE.parameters, ("As", "Af", "h"))
    params = params.with_values({"As": 60.0}, source="--set", origin="command line")
    start = tangent_start(
        Problem(DEVICE, experiments=(dead_weight_session(rng, 0.5),), params=params)
    )
    assert set(start.values) == {"Af"}


def test_a_session_without_a_loop_is_noted_not_fatal(rng) -> None:
    blocked = session(rng, "blocked", {"kind": "blocked", "preload_n": 2.0}, ("force",))
    params = ParameterSet.from_specs(DEVICE.parameters, DEVICE.default_free)
    start = tangent_start(Problem(DEVICE, experiments=(blocked,), params=params))
    assert start.values == {}
    assert start.notes == ("blocked: no tangent start (no strain or displacement channel)",)


def test_fit_from_the_tangent_start_reaches_the_same_minimum() -> None:
    # second implementation of the start: the default-start fit of the same example
    example = EXAMPLES / "wire-bias-spring"
    results = {
        start: fit_sessions([example], choices=ParameterChoices(start=start))
        for start in ("defaults", "tangent")
    }
    tangent = results["tangent"]
    assert tangent.method_info["start"]["method"] == "tangent"
    assert set(tangent.method_info["start"]["values"]) == {"As", "Af"}
    defaults = results["defaults"].parameters
    for name in ("As", "Af"):
        assert tangent.parameters[name].initial != defaults[name].initial  # started elsewhere
    for name, p in defaults.items():
        if p.vary:
            assert tangent.parameters[name].value == pytest.approx(
                p.value, abs=SAME_MINIMUM_SIGMAS * p.stderr
            )


def test_an_unknown_start_is_refused() -> None:
    with pytest.raises(CalibError, match="--start 'guess' is unknown"):
        ParameterChoices(start="guess")
