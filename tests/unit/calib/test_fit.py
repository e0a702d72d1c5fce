"""fit(): recovery of known parameters, loud failure, and the identifiability warnings."""

from __future__ import annotations

import numpy as np
import pytest

from calib.errors import CalibError
from calib.fit import FitOptions, fit
from calib.problem import ExperimentData, Problem, Target
from models.devices.sma_wire import SmaWire
from models.parameters import ParameterSet
from models.protocol import Protocol

RECOVERY_SIGMAS = 3.0  # a correct fit lands within 3 standard errors of the truth
TRUTH = {"As": 70.5, "Af": 81.0, "CA": 9.2e6, "h": 96.0}
NOISE = {"force": 0.02, "temperature": 0.3}  # N, degC
DEVICE = SmaWire()
GEOMETRY = {
    "wire": {"diameter_m": 2.54e-4, "length_m": 0.1},
    "load": {"kind": "blocked", "preload_n": 2.0},
}
HEATING = Protocol.steps("current", [[0.0, 0.0], [1.0, 0.65], [9.0, 0.0]])


def blocked_problem(
    rng: np.random.Generator,
    free: tuple[str, ...],
    protocol: Protocol = HEATING,
    overrides: dict | None = None,
) -> Problem:
    """A blocked-wire session simulated at a 1 ms step, with white noise."""
    setup = DEVICE.setup(GEOMETRY, 23.0)
    truth = ParameterSet.from_specs(DEVICE.parameters).with_values(TRUTH)
    time = np.arange(0.0, 18.0, 0.04)
    sim = DEVICE.simulate(truth, {"drive": protocol}, time, setup=setup, max_step=1e-3)
    targets = tuple(
        Target(
            channel=c,
            unit=sim.units[c],
            time=time,
            values=sim[c] + rng.normal(0.0, s, time.size),
            sigma=np.full(time.size, s),
            sigma_method="known",
        )
        for c, s in NOISE.items()
    )
    params = ParameterSet.from_specs(DEVICE.parameters, free)
    if overrides:
        params = params.with_values(overrides)
    return Problem(
        DEVICE,
        experiments=(
            ExperimentData(
                session="synthetic",
                setup=setup,
                inputs={"drive": protocol},
                targets=targets,
                meta={},
                geometry=GEOMETRY,
                ambient_c=23.0,
            ),
        ),
        params=params,
    )


def test_recovers_known_parameters(rng: np.random.Generator) -> None:
    outcome = fit(blocked_problem(rng, DEVICE.default_free))
    result, fitted = outcome.result, outcome.params
    assert result.status == "converged"
    for name, true_value in TRUTH.items():
        p = result.parameters[name]
        assert abs(p.value - true_value) <= RECOVERY_SIGMAS * p.stderr, name
        assert p.ci95[0] < p.value < p.ci95[1]
    assert 0.7 < result.redchi < 1.3  # white noise of the stated sigma
    assert fitted["As"] == result.parameters["As"].value
    assert set(result.metrics["synthetic"]) == {"force", "temperature"}
    assert result.metrics["synthetic"]["force"].r2 > 0.99


def test_too_few_evaluations_is_a_failed_fit(rng: np.random.Generator) -> None:
    result = fit(blocked_problem(rng, DEVICE.default_free), options=FitOptions(max_nfev=3)).result
    assert result.status == "failed" and "did not converge" in result.message
    assert result.parameters["As"].value == pytest.approx(68.0)  # still the starting value


def test_starting_values_the_model_refuses_are_bad_input(rng: np.random.Generator) -> None:
    # detected before the first evaluation: a one-line CalibError (exit 2) that names the start
    problem = blocked_problem(rng, ("h",), overrides={"As": 90.0, "Af": 80.0})
    with pytest.raises(
        CalibError, match=r"starting values \(h=85 \(default\)\).*As must be below Af"
    ):
        fit(problem)


def test_parameters_the_data_cannot_see_give_a_warning(rng: np.random.Generator) -> None:
    # a heating-only record never reaches the cooling window: Ms has no effect
    heating_only = Protocol.steps("current", [[0.0, 0.0], [1.0, 0.65]])
    result = fit(blocked_problem(rng, ("Ms", "h"), heating_only)).result
    assert result.status == "not_identified" and "Ms do(es) not change" in result.message
    assert result.method_info["identification"]["insensitive"] == ["Ms"]
    assert result.parameters["Ms"].stderr is None and result.parameters["h"].stderr is None


def test_strongly_correlated_parameters_give_a_warning(rng: np.random.Generator) -> None:
    result = fit(blocked_problem(rng, DEVICE.default_free)).result
    r = result.correlation["Af"]["CA"]
    assert abs(r) > 0.95
    assert any("'Af' and 'CA' are correlated" in w for w in result.warnings)
    assert not any("'As' and 'h'" in w for w in result.warnings)
