"""Issue 11: a fit always ends with a result; bounds and orderings hold at every trial point;
"converged" means identified; nuisances only where they apply; provenance and emcee values.

Sessions are support.synthetic's (sma_wire simulated with known truth plus white noise).
"""

from __future__ import annotations

import dataclasses
import itertools

import lmfit
import numpy as np
import pytest
from support.synthetic import DEVICE, TRUTH, problem, session

from calib.errors import CalibError
from calib.fit import FitOptions, fit
from calib.parameter_map import ParameterMap
from calib.problem import ChannelOffset, Nuisance, Problem
from models.base import Simulation
from models.errors import ParameterError, ProtocolError
from models.material import ORDERINGS
from models.parameters import ParameterSet, ParamSpec
from models.protocol import Protocol

BLOCKED = {"kind": "blocked", "preload_n": 2.0}
DEAD_WEIGHT = {"kind": "dead_weight", "mass_kg": 0.3}
TRIALS = 400  # random lmfit points per bound pattern in the property test
RECOVERY_SIGMAS = 3.0  # a correct fit lands within 3 standard errors of the truth


class RecordingProblem(Problem):
    """A Problem that records every shared parameter set the optimiser asks for."""

    def __init__(self, base: Problem) -> None:
        super().__init__(
            base.device,
            experiments=base.experiments,
            params=base.params,
            nuisances=base.nuisances,
        )
        self.seen: list[dict[str, float]] = []

    def residual(self, values, per_session=None):  # type: ignore[override]
        self.seen.append(dict(values))
        return super().residual(values, per_session)


class RefusesLowAs:
    """sma_wire that refuses As below a limit, as a model refuses an invalid region."""

    def __init__(self, limit: float) -> None:
        self.limit = limit

    def __getattr__(self, name: str):
        return getattr(DEVICE, name)

    def simulate(self, params, inputs, time, setup, **kws) -> Simulation:
        if params["As"] < self.limit:
            raise ProtocolError(f"As must stay above {self.limit} here, found {params['As']!r}")
        return DEVICE.simulate(params, inputs, time, setup=setup, **kws)


# -- item 1: a model error at a trial point is a failed evaluation, not an abort -------------


def test_a_model_error_at_a_trial_point_is_stepped_back_from(rng: np.random.Generator) -> None:
    # the truth (As 70.5) lies in the refused region: the optimiser must end on valid ground
    limit = 70.9
    sessions = [session(rng, "b", BLOCKED, ("force", "temperature"), duration=15.0)]
    base = problem(sessions, ("As", "Af", "h"))
    start = base.params.with_values({"As": 73.0, "Af": 80.0})  # valid, above the limit
    refusing = Problem(RefusesLowAs(limit), experiments=base.experiments, params=start)  # type: ignore[arg-type]
    result = fit(refusing).result
    assert result.status in ("converged", "failed", "not_identified")  # a result, always
    assert result.parameters["As"].value >= limit
    failed = result.method_info["failed_evaluations"]
    assert failed["count"] >= 1 and "As must stay above" in failed["first"]
    assert any("could not be evaluated" in w for w in result.warnings)


# -- item 2: bounds and orderings hold whatever the parametrisation ------------------------


def _specs(rng: np.random.Generator, lo: str, hi: str) -> list[ParamSpec]:
    """Random overlapping bounds for an ordered pair (lo's range may reach past hi's)."""
    a, b = sorted(rng.uniform(-100.0, 100.0, 2))
    c, d = sorted(rng.uniform(a, b + 50.0, 2))
    return [
        ParamSpec(name=lo, unit="1", default=a, lower=a, upper=b, description="lo", source="test"),
        ParamSpec(name=hi, unit="1", default=d, lower=c, upper=d, description="hi", source="test"),
    ]


@pytest.mark.parametrize(("lo", "hi"), ORDERINGS)
def test_random_bounds_patterns_and_points_stay_inside(
    rng: np.random.Generator, lo: str, hi: str
) -> None:
    for vary_lo, vary_hi in itertools.product((True, False), repeat=2):
        for _ in range(20):
            specs = _specs(rng, lo, hi)
            a, b, c, d = specs[0].lower, specs[0].upper, specs[1].lower, specs[1].upper
            top = min(b, d)
            x_lo = rng.uniform(a, top)
            x_hi = rng.uniform(max(c, x_lo), d)
            if not x_lo < x_hi:
                continue
            params = ParameterSet.from_specs(specs).with_overrides(
                {lo: {"value": x_lo, "vary": vary_lo}, hi: {"value": x_hi, "vary": vary_hi}}
            )
            if not (vary_lo or vary_hi):
                continue
            pmap = ParameterMap(params, sessions=["s"], nuisances=[()], initial_nuisances=[{}])
            lm = pmap.lmfit_parameters()
            shared, _ = pmap.unpack(lm)
            assert shared[lo] == pytest.approx(x_lo) and shared[hi] == pytest.approx(x_hi)
            varying = [p for p in lm.values() if p.vary]
            for _ in range(TRIALS // 20):
                trial = lmfit.Parameters()
                for p in lm.values():
                    corner = rng.random() < 0.2  # the bounds themselves, often
                    top_ = p.max if np.isfinite(p.max) else p.value + 1e3
                    x = (
                        (rng.choice([p.min, top_]) if corner else rng.uniform(p.min, top_))
                        if p in varying
                        else p.value
                    )
                    trial.add(p.name, value=float(x), min=p.min, max=p.max, vary=p.vary)
                values, _ = pmap.unpack(trial)
                assert a <= values[lo] <= b and c <= values[hi] <= d, (values, specs)
                assert values[lo] < values[hi], values


def test_every_trial_point_of_a_fit_keeps_bounds_and_order(rng: np.random.Generator) -> None:
    # Af's maximum below the truth (81): the old width form let Af pass its own maximum
    sessions = [session(rng, "dw", DEAD_WEIGHT, ("displacement", "temperature"), duration=15.0)]
    base = problem(sessions, ("As", "Af", "h"))
    params = base.params.with_overrides({"Af": {"value": 78.0, "max": 79.0}})
    recorder = RecordingProblem(Problem(DEVICE, experiments=base.experiments, params=params))
    result = fit(recorder).result
    assert recorder.seen and all(v["Af"] <= 79.0 and v["As"] < v["Af"] for v in recorder.seen)
    assert result.parameters["Af"].value <= 79.0
    assert any("'Af'" in w and "at a bound" in w for w in result.warnings)


def test_a_fixed_lower_end_bounds_the_free_upper_end(rng: np.random.Generator) -> None:
    # As fixed at 76 (above its truth 70.5), Af free: the fit pulls Af down but never below As
    sessions = [session(rng, "dw", DEAD_WEIGHT, ("displacement", "temperature"), duration=15.0)]
    base = problem(sessions, ("Af", "h"))
    params = base.params.with_values({"As": 76.0, "Af": 79.0})
    recorder = RecordingProblem(Problem(DEVICE, experiments=base.experiments, params=params))
    result = fit(recorder).result
    assert all(v["Af"] > 76.0 for v in recorder.seen)
    assert result.parameters["Af"].value > 76.0


def test_an_unordered_start_is_bad_input(rng: np.random.Generator) -> None:
    sessions = [session(rng, "dw", DEAD_WEIGHT, ("displacement", "temperature"), duration=15.0)]
    base = problem(sessions, ("Af", "h"))
    params = base.params.with_values({"As": 88.0, "Af": 81.0})
    with pytest.raises(ParameterError, match="starting values must satisfy As < Af"):
        fit(Problem(DEVICE, experiments=base.experiments, params=params))


# -- item 3: "converged" means identified --------------------------------------------------


def test_a_parameter_without_effect_that_never_moves_is_not_identified(
    rng: np.random.Generator,
) -> None:
    # a heating-only blocked record never reaches the cooling window: Mf cannot move the force
    heating = [[0.0, 0.0], [1.0, 0.65]]
    sessions = [session(rng, "b", BLOCKED, ("force",), steps=heating, duration=10.0)]
    result = fit(problem(sessions, ("Mf",))).result
    assert result.status == "not_identified" and not result.converged
    info = result.method_info["identification"]
    assert info["unmoved"] and "no free parameter moved" in result.message


def test_a_flat_prediction_is_a_failed_fit_not_a_converged_one(rng: np.random.Generator) -> None:
    # the model is told no current flowed (a wrong protocol): it predicts a constant, and the
    # only free quantity, the displacement offset, settles at the mean of the stroke (R^2 = 0)
    (recorded,) = [session(rng, "dw", DEAD_WEIGHT, ("displacement",), duration=15.0)]
    no_current = {"drive": Protocol.steps("current", [[0.0, 0.0]])}
    wrong = dataclasses.replace(recorded, inputs=no_current)
    offset = Nuisance(ChannelOffset("displacement"), -1.0, 1.0)
    result = fit(problem([wrong], (), (offset,))).result
    assert (
        result.status == "failed" and "reproduces none of the measured variation" in result.message
    )
    assert abs(result.metrics["dw"]["displacement"].r2) < 1e-3


# -- item 6: per-session offsets only where the channel is --------------------------------


def test_a_channel_offset_applies_only_to_sessions_with_that_channel(
    rng: np.random.Generator,
) -> None:
    sessions = [
        session(rng, "blocked", BLOCKED, ("force", "temperature"), duration=15.0,
                offsets={"force": 0.3}),
        session(rng, "weight", DEAD_WEIGHT, ("displacement", "temperature"), duration=15.0),
    ]  # fmt: skip
    offset = Nuisance(ChannelOffset("force"), -5.0, 5.0)
    result = fit(problem(sessions, ("As", "Af", "CA", "h"), (offset,))).result
    assert result.status == "converged", result.message
    assert "offset.force[blocked]" in result.parameters
    assert "offset.force[weight]" not in result.parameters
    fitted = result.parameters["offset.force[blocked]"]
    assert fitted.stderr is not None and abs(fitted.value - 0.3) <= RECOVERY_SIGMAS * fitted.stderr


# -- item 8 and 10: provenance, and emcee's values are the posterior's ----------------------


def test_origins_say_where_each_value_came_from(rng: np.random.Generator) -> None:
    sessions = [session(rng, "b", BLOCKED, ("force", "temperature"), duration=15.0)]
    base = problem(sessions, ("CA", "h"))
    params = base.params.with_values({"h": 120.0}, source="--set", origin="command line")
    result = fit(Problem(DEVICE, experiments=base.experiments, params=params)).result
    h = result.parameters["h"]
    assert (h.origin, h.initial_origin, h.initial, h.initial_source) == (
        "fitted", "command line", 120.0, "--set",
    )  # fmt: skip
    assert h.reference == DEVICE.parameters[[p.name for p in DEVICE.parameters].index("h")].default
    assert result.parameters["Ms"].origin == "default"
    round_trip = type(result).from_json(result.to_json()).parameters["h"]
    assert (round_trip.origin, round_trip.initial_origin) == ("fitted", "command line")


def test_emcee_reports_the_posterior_median_and_its_own_diagnostics(
    rng: np.random.Generator,
) -> None:
    sessions = [session(rng, "b", BLOCKED, ("force", "temperature"), duration=15.0)]
    options = FitOptions(method="emcee", seed=3, emcee_walkers=8, emcee_steps=120, emcee_burn=40)
    result = fit(problem(sessions, ("CA", "h")), options=options).result
    info = result.method_info["emcee"]
    for name in ("CA", "h"):
        assert result.parameters[name].value == info["posterior"][name]["median"]
        assert result.method_info["optimum"][name] != result.parameters[name].value
    # 80 kept steps cannot be 50 autocorrelation times of a correlated chain: said, not hidden
    assert info["long_enough"] is False
    assert any("autocorrelation times" in w for w in result.warnings)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"method": "emcee", "emcee_steps": 100}, "--emcee-burn 200: the burn-in must be shorter"),
        ({"method": "emcee", "emcee_steps": 600, "emcee_burn": 700}, "--emcee-burn 700"),
        ({"method": "emcee", "emcee_walkers": 1}, "--emcee-walkers 1"),
        ({"method": "simplex"}, "--method simplex"),
        ({"max_nfev": 0}, "--max-nfev 0"),
    ],
)
def test_bad_fit_options_are_one_line_calib_errors(options: dict, message: str) -> None:
    with pytest.raises(CalibError, match=message):
        FitOptions(**options)


def test_sampler_options_are_not_checked_without_the_sampler() -> None:
    assert FitOptions(method="least_squares", emcee_steps=100).emcee_steps == 100


def test_truth_is_recovered_with_the_new_parametrisation(rng: np.random.Generator) -> None:
    # both ends of two ordered pairs free, through their positions: the estimates and their
    # Jacobian-propagated standard errors still cover the truth
    free = ("As", "Af", "CA", "Ms", "Mf", "CM", "h")
    sessions = [
        session(
            rng, f"m{m}", {"kind": "dead_weight", "mass_kg": m}, ("displacement", "temperature")
        )
        for m in (0.1, 0.3, 0.5)
    ]
    result = fit(problem(sessions, free)).result
    assert result.status == "converged", result.message
    for name in free:
        p = result.parameters[name]
        assert abs(p.value - TRUTH[name]) <= RECOVERY_SIGMAS * p.stderr, name
