"""The identifiability warnings fire on the confounded cases of SEED_NOTES B 1.6 and stay quiet
on a well-posed fit; a joint fit separates what one session cannot."""

from __future__ import annotations

import numpy as np

from calib.fit import fit
from calib.synthetic import TRUTH, problem, session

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
