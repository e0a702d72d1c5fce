"""The identifiability warnings fire on the confounded cases of SEED_NOTES B 1.6 and stay quiet
on a well-posed fit; a joint fit separates what one session cannot."""

from __future__ import annotations

import numpy as np
from support.synthetic import TRUTH, problem, session

from calib.fit import fit
from calib.identifiability import HINTS, correlation_warnings
from models.registry import DEVICES

RECOVERY_SIGMAS = 3.0  # a correct fit lands within 3 standard errors of the truth
DEAD_WEIGHT = {"kind": "dead_weight", "mass_kg": 0.3}
CHANNELS = ("displacement", "temperature")


def correlated(warnings: tuple[str, ...], a: str, b: str) -> bool:
    return any(f"'{a}' and '{b}' are correlated" in w for w in warnings)


def test_as_vs_ca_from_one_stress_level_is_not_identified_with_a_hint(
    rng: np.random.Generator,
) -> None:
    # one constant-stress (isobaric) record: only As + sigma/CA and Af + sigma/CA are seen, so
    # the Jacobian is rank-deficient (an exact confound, not a strong correlation)
    result = fit(problem([session(rng, "one", DEAD_WEIGHT, CHANNELS)], ("As", "Af", "CA"))).result
    assert result.status == "not_identified"
    assert "cannot separate" in result.message and "CA" in result.message
    assert "two or more stress levels" in result.message
    assert result.parameters["CA"].stderr is None  # no covariance of a singular problem


def test_ms_vs_cm_from_one_cooling_run_is_not_identified(rng: np.random.Generator) -> None:
    result = fit(problem([session(rng, "one", DEAD_WEIGHT, CHANNELS)], ("Ms", "Mf", "CM"))).result
    assert result.status == "not_identified" and "CM" in result.message
    assert "cool at two or more preloads" in result.message


def test_three_stress_levels_separate_what_one_cannot(rng: np.random.Generator) -> None:
    free = ("As", "Af", "CA", "Ms", "Mf", "CM")
    sessions = [
        session(rng, f"m{m}", {"kind": "dead_weight", "mass_kg": m}, CHANNELS)
        for m in (0.1, 0.3, 0.5)
    ]
    result = fit(problem(sessions, free)).result
    assert result.status == "converged"
    assert not any("correlated" in w for w in result.warnings), result.warnings
    for name in free:
        p = result.parameters[name]
        assert abs(p.value - TRUTH[name]) <= RECOVERY_SIGMAS * p.stderr, name


def test_the_wording_weighs_the_standard_errors() -> None:
    # r = -0.993 with both parameters known to 0.01 %: correlated, but separated by the data
    correlation = {"beta_H": {"beta_H": 1.0, "h": -0.993}, "h": {"beta_H": -0.993, "h": 1.0}}
    values = {"beta_H": 60.0, "h": 40.0}
    tight = correlation_warnings(correlation, {"beta_H": 0.006, "h": 0.004}, values)
    assert len(tight) == 1 and "both are determined" in tight[0] and "cannot" not in tight[0]
    loose = correlation_warnings(correlation, {"beta_H": 6.0, "h": 4.0}, values)
    assert "cannot separate them" in loose[0] and "cooling with the power off" in loose[0]


def test_every_hint_names_two_parameters_of_one_device() -> None:
    # a hint keyed by names no device declares could never fire
    declared = [{p.name for p in d.parameters} for d in DEVICES.values()]
    for pair in HINTS:
        assert any(pair <= names for names in declared), sorted(pair)
