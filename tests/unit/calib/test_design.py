"""calib design: the objective/constraint grammar, the optimum against a root find and a grid,
the active constraint, shadow prices, and the command's DESIGN.json and exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from calib.cli import main
from calib.design import Problem, optimise, parse_constraint, parse_objective
from calib.design_command import _to_si
from calib.errors import CalibError
from calib.sweep import StudyCase, evaluate
from calib.sweep_spec import resolve_variable
from models.parameters import ParameterSet
from models.registry import get_device

ROOT_XTOL = 1e-9  # A; brentq's tolerance on the current of the reference root
OPTIMUM_RTOL = 1e-3  # SLSQP ends within its constraint tolerance (1e-4 of 90 degC) of the root
SENSITIVITY_RTOL = 0.02  # central differences (step 1e-3 of the range) against a wide secant

WIRE = get_device("sma_wire")


def case(*names: str) -> StudyCase:
    seed = WIRE.seed_experiment()
    return StudyCase(
        model="sma_wire",
        params=ParameterSet.from_specs(WIRE.parameters),
        geometry=seed.geometry,
        ambient_c=seed.ambient_c,
        inputs=seed.inputs,
        time=np.arange(0.0, 12.0 + 0.005, 0.01),
        variables=tuple(
            resolve_variable(WIRE, n, seed.geometry, seed.inputs, "--vary") for n in names
        ),
    )


def outputs() -> dict:
    return {o.name: o for o in case().outputs}


def test_grammar_and_units() -> None:
    objective = parse_objective("Maximise  stroke", outputs())
    assert (objective.sense, objective.output, objective.unit) == ("maximize", "stroke", "m")
    assert parse_objective("min energy", outputs()).sense == "minimize"
    c = parse_constraint("peak temperature <= 194 degF", outputs(), _to_si)
    assert (c.output, c.op, c.unit) == ("peak_temperature", "<=", "degC")
    assert c.limit == pytest.approx(90.0, rel=1e-12)  # (194 - 32) / 1.8
    assert parse_constraint("stroke >= 3 mm", outputs(), _to_si).limit == pytest.approx(3e-3)
    assert parse_constraint("peak_force>=2", outputs(), _to_si).limit == 2.0  # the output's unit
    for text, message in [
        ("stroke", "expected 'maximize OUTPUT'"),
        ("maximize strok", "'strok' is not a headline output"),
    ]:
        with pytest.raises(CalibError, match=message):
            parse_objective(text, outputs())
    for text, message in [
        ("stroke = 3 mm", "expected 'OUTPUT <= VALUE"),
        ("stroke >= 3 degC", "unit 'degC' is a temperature unit, not a length unit"),
    ]:
        with pytest.raises(CalibError if "OUTPUT" in message else ValueError, match=message):
            parse_constraint(text, outputs(), _to_si)


def test_temperature_limit_is_met_at_the_root() -> None:
    # stroke rises with the drive current; so does the peak temperature: the best stroke under
    # peak_temperature <= 90 degC is at the current where the peak is exactly 90 (a root find of
    # the same simulation is the independent reference), and the constraint is active
    problem = Problem(
        case=case("input.drive.peak"),
        lower=np.array([0.3]),
        upper=np.array([1.0]),
        objective=parse_objective("maximize stroke", outputs()),
        constraints=(parse_constraint("peak_temperature <= 90 degC", outputs(), _to_si),),
    )

    def peak(current: float) -> float:
        return evaluate(problem.case, {"input.drive.peak": current})["peak_temperature"] - 90.0

    root = brentq(peak, 0.3, 1.0, xtol=ROOT_XTOL)
    result = optimise(problem, starts=3, seed=0)
    assert result.status == "optimal"
    assert result.optimum["input.drive.peak"] == pytest.approx(root, rel=OPTIMUM_RTOL)
    assert result.active_constraints == ["peak_temperature <= 90 degC"]
    assert result.outputs["peak_temperature"] <= 90.0 * (1 + 1e-4)
    # no grid point that meets the limit has a longer stroke
    for current in np.linspace(0.3, 1.0, 15):
        point = evaluate(problem.case, {"input.drive.peak": current})
        if point["peak_temperature"] <= 90.0:
            assert point["stroke"] <= result.outputs["stroke"] * (1 + 1e-6)
    # sensitivities against a wide secant, and the shadow price is their ratio (one variable)
    d = 1e-3
    lo, hi = (evaluate(problem.case, {"input.drive.peak": root + s}) for s in (-d, d))
    dT = (hi["peak_temperature"] - lo["peak_temperature"]) / (2 * d)
    dS = (hi["stroke"] - lo["stroke"]) / (2 * d)
    sens = result.sensitivities
    assert sens["peak_temperature"]["input.drive.peak"] == pytest.approx(dT, rel=SENSITIVITY_RTOL)
    price = result.shadow_prices["peak_temperature <= 90 degC"]
    assert price == pytest.approx(dS / dT, rel=2 * SENSITIVITY_RTOL)


def test_design_command_writes_design_json(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    out, figure = tmp_path / "design.json", tmp_path / "design.svg"
    code = main(
        ["design", "sma_wire", "--objective", "maximize stroke",
         "--constraint", "peak temperature <= 90 degC", "--vary", "input.drive.peak=0.3:1.0",
         "--vary", "geometry.load.stiffness_n_per_m=300:3000", "--t-end", "12", "--starts", "2",
         "--workers", "1", "--out", str(out), "--figure", str(figure)]
    )  # fmt: skip
    assert code == 0, capsys.readouterr().err
    document = json.loads(out.read_text())
    assert document["status"] == "optimal"
    assert set(document["optimum"]) == {"input.drive.peak", "geometry.load.stiffness_n_per_m"}
    assert document["outputs"]["peak_temperature"] <= 90.0 * (1 + 1e-4)
    assert document["active_constraints"] == ["peak temperature <= 90 degC"]
    assert document["units"]["geometry.load.stiffness_n_per_m"] == "N/m"
    assert figure.read_text().startswith("<?xml")


def test_an_impossible_limit_is_infeasible_and_exits_1(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    out = tmp_path / "design.json"
    code = main(
        ["design", "sma_wire", "--objective", "maximize stroke",
         "--constraint", "peak_temperature <= 10 degC", "--vary", "input.drive.peak=0.3:1.0",
         "--t-end", "12", "--starts", "2", "--workers", "1", "--out", str(out)]
    )  # fmt: skip
    assert code == 1
    assert json.loads(out.read_text())["status"] == "infeasible"


def test_bad_design_input_exits_2(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    out = tmp_path / "design.json"
    code = main(
        ["design", "sma_wire", "--objective", "maximize stroke", "--vary", "h=100:50",
         "--workers", "1", "--out", str(out)]
    )  # fmt: skip
    assert code == 2 and "--vary h=100:50: LO must be below HI" in capsys.readouterr().err
    assert not out.exists()


PROBABILITY_ATOL = 0.25  # 40 samples: the binomial standard deviation of 0.5 is 0.08; 3 sd


def test_probability_that_an_active_limit_is_met_is_one_half(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    # the optimum sits on peak_temperature = 90 degC; the peak temperature falls monotonically
    # with h, and h is sampled symmetrically about the fitted value, so about half the samples
    # meet the limit (independent expectation: P(h >= h_fit) = 1/2)
    from unit.calib.test_sweep import write_fit

    fit = write_fit(tmp_path / "fit.json")
    out = tmp_path / "design.json"
    code = main(
        ["design", "sma_wire", "--objective", "maximize stroke",
         "--constraint", "peak_temperature <= 90 degC", "--vary", "input.drive.peak=0.3:1.0",
         "--material", str(fit), "--samples", "40", "--t-end", "12", "--starts", "2",
         "--workers", "1", "--out", str(out)]
    )  # fmt: skip
    assert code == 0, capsys.readouterr().err
    uncertainty = json.loads(out.read_text())["uncertainty"]
    assert uncertainty["sampled_parameters"] == ["h"]
    p = uncertainty["probability_met"]["peak_temperature <= 90 degC"]
    assert p == pytest.approx(0.5, abs=PROBABILITY_ATOL)
    spread = uncertainty["outputs"]["peak_temperature"]
    assert spread["p5"] < 90.0 < spread["p95"]
