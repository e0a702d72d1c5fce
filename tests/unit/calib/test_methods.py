"""Global start, posterior sampling and profile intervals give consistent, reproducible answers."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.stats import f as f_distribution
from support.synthetic import DEVICE, TRUTH, problem, session

from calib.fit import FitOptions, fit
from calib.problem import Problem

RECOVERY_SIGMAS = 3.0  # a correct fit lands within 3 standard errors of the truth
BLOCKED = {"kind": "blocked", "preload_n": 2.0}
FREE = ("CA", "h")
# For a nearly linear problem the posterior and the profile interval match the Wald interval;
# 25 % allows for Monte-Carlo scatter of a short chain (~1500 independent samples)
WIDTH_RTOL = 0.25
# an interval end is found to 1e-3 standard errors and each refit converges to lmfit's default
# tolerances: the chi-square rise there matches the F quantile to well within 2 %
F_POINT_RTOL = 0.02


def blocked(rng: np.random.Generator) -> Problem:
    return problem([session(rng, "b", BLOCKED, ("force", "temperature"), duration=15.0)], FREE)


def test_differential_evolution_is_seeded_and_agrees_with_least_squares(
    rng: np.random.Generator,
) -> None:
    p = blocked(rng)
    local = fit(p).result
    first = fit(p, options=FitOptions(method="differential_evolution", seed=3)).result
    again = fit(p, options=FitOptions(method="differential_evolution", seed=3)).result
    assert first.method_info["global_start"]["seed"] == 3
    for name in FREE:
        assert first.parameters[name].value == again.parameters[name].value  # same seed, same fit
        assert (
            abs(first.parameters[name].value - local.parameters[name].value)
            <= 0.1 * local.parameters[name].stderr
        )
        assert (
            abs(first.parameters[name].value - TRUTH[name])
            <= RECOVERY_SIGMAS * first.parameters[name].stderr
        )


def test_emcee_posterior_matches_the_local_fit(rng: np.random.Generator) -> None:
    p = blocked(rng)
    local = fit(p).result
    options = FitOptions(method="emcee", seed=7, emcee_walkers=16, emcee_steps=300, emcee_burn=100)
    sampled = fit(p, options=options).result
    info = sampled.method_info["emcee"]
    assert info["samples_kept"] == 16 * 200 and 0.1 < info["acceptance_fraction"] < 0.9
    for name in FREE:
        post, wald = sampled.parameters[name], local.parameters[name]
        assert abs(post.value - wald.value) <= 3 * wald.stderr
        assert abs(post.stderr - wald.stderr) <= WIDTH_RTOL * wald.stderr
        assert post.ci95[0] < TRUTH[name] + RECOVERY_SIGMAS * post.stderr
    json.loads(sampled.to_json())  # method_info stays strict JSON


def test_profile_intervals_are_close_to_wald_for_a_nearly_linear_fit(
    rng: np.random.Generator,
) -> None:
    result = fit(blocked(rng), options=FitOptions(profile_ci=True)).result
    profile = result.method_info["profile_ci95"]
    for name in FREE:
        p = result.parameters[name]
        lo, hi = profile[name]
        assert (lo, hi) == p.ci95 and lo < p.value < hi
        assert abs((hi - lo) - 2 * 1.96 * p.stderr) <= WIDTH_RTOL * 2 * 1.96 * p.stderr


def test_a_width_fitted_parameter_gets_its_own_profile_interval(rng: np.random.Generator) -> None:
    # Af = As + width: profiled by calib.profile_derived, checked against the Wald interval
    # (the same near-linearity argument as above) and against a fixed-Af refit by hand
    sessions = [session(rng, "dw", {"kind": "dead_weight", "mass_kg": 0.5},
                        ("displacement", "temperature"), duration=15.0)]  # fmt: skip
    result = fit(problem(sessions, ("As", "Af", "h")), options=FitOptions(profile_ci=True)).result
    profile = result.method_info["profile_ci95"]
    assert set(profile) == {"As", "Af", "h"} and "profile_ci95_at_bound" not in result.method_info
    for name in ("As", "Af"):
        p = result.parameters[name]
        lo, hi = profile[name]
        assert (lo, hi) == p.ci95 and lo < p.value < hi
        assert abs((hi - lo) - 2 * 1.96 * p.stderr) <= WIDTH_RTOL * 2 * 1.96 * p.stderr
    # at the interval's end a refit with Af fixed there (calib.fit through its own parameter
    # map, not the profile's lmfit expression) raises chi-square by the F-test's 95 % point
    fixed = problem(sessions, ("As", "h")).params.with_values({"Af": profile["Af"][1]})
    refit = fit(Problem(DEVICE, experiments=tuple(sessions), params=fixed)).result
    nfree = result.ndata - result.nvarys
    rise = (refit.chisqr - result.chisqr) / (result.chisqr / nfree)
    assert rise == pytest.approx(f_distribution.ppf(0.95, 1, nfree), rel=F_POINT_RTOL)


def test_emcee_in_two_worker_processes_gives_the_same_chain(rng: np.random.Generator) -> None:
    p = blocked(rng)
    one = fit(
        p,
        options=FitOptions(method="emcee", seed=5, emcee_walkers=8, emcee_steps=60, emcee_burn=20),
    ).result
    two = fit(
        p,
        options=FitOptions(
            method="emcee", seed=5, emcee_walkers=8, emcee_steps=60, emcee_burn=20, workers=2
        ),
    ).result
    assert one.method_info["emcee"]["posterior"] == two.method_info["emcee"]["posterior"]
    assert two.method_info["emcee"]["workers"] == 2
