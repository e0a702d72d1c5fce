"""calib plan: the Fisher prediction against analytic cases and against an actual refit.

A blocked sma_wire session (force and temperature, synthetic with known truth) is fitted; the
plan then predicts the standard errors after each candidate. A repeat of the identical
experiment (same samples, same noise, its own force offset) must halve the covariance, so
every standard error shrinks by 1/sqrt(2) exactly; the same experiment at half the noise
carries four times the information, so they shrink by 1/sqrt(1 + 4). A second stress level
(preload 4 N) must rank above the repeat (it separates CA from the transformation
temperatures, SEED_NOTES B 1.6), and a 0.5 s record before the current starts must add nothing.
The top candidate is then generated with noise and refitted with the first session.
"""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from smacal_testing import EXAMPLES
from support import synthetic

from calib.cleaning_stage import CleaningChoice
from calib.cli import main
from calib.config import nuisance_of
from calib.fit import fit
from calib.pipeline import fit_sessions
from calib.plan import plan
from calib.plan_candidates import read_candidates
from calib.plan_model import Calibrated, calibrated_from
from calib.problem import ChannelOffset, ExperimentData, Nuisance
from models.parameters import ParameterSet

FREE = ("As", "Af", "CA", "h")
CHANNELS = ("force", "temperature")
FORCE_OFFSET = (Nuisance(ChannelOffset("force"), -1.0, 1.0),)
# the repeat and the quieter repeat are identities of the Fisher information (same samples,
# same finite differences): equal up to rounding
ANALYTIC = 1e-9
# the refit's standard errors, with its reduced chi-square taken out, against the prediction
# with the first fit's taken out: both are J^T J of the same residuals, the refit's at its own
# optimum (about one standard error away); over seeds 1-10 they agreed within 0.5 %
# (benchmarks/bench_plan.py), so 2 % is four times the largest seen
PREDICTION_UNSCALED = 0.02
# as reported (each scaled by its fit's reduced chi-square): that chi-square's sampling spread
# is sqrt(2 / N) (N = 1200 and 2400 samples), about 2 % on a standard error; seen within 3.7 %
# over seeds 1-10 (benchmarks/bench_plan.py); 10 % is about four spreads of the ratio
PREDICTION_REPORTED = 0.10
# fit.json's standard errors (lmfit's two-point Jacobian) against the plan's "now" (central
# differences): two difference quotients of the same residuals; they agreed to 2e-6
FIT_AGREEMENT = 1e-3

CANDIDATES = """\
candidates:
  - {name: repeat, like: s1}
  - {name: quieter-repeat, like: s1, channels: {force: 0.01, temperature: 0.15}}
  - {name: preload-4N, like: s1, geometry: {load: {preload_n: 4.0}}}
  - {name: idle-0.5s, like: s1, duration_s: 0.5}
"""


def _session(rng: np.random.Generator, name: str, preload: float) -> ExperimentData:
    """A synthetic session whose meta holds what fit.json's sessions hold (geometry, ambient)."""
    e = synthetic.session(rng, name, {"kind": "blocked", "preload_n": preload}, CHANNELS)
    return dataclasses.replace(e, meta={"geometry": e.geometry, "ambient_c": e.ambient_c})


@pytest.fixture
def planned(rng: np.random.Generator, tmp_path: Path) -> tuple:
    first = _session(rng, "s1", 2.0)
    outcome = fit(synthetic.problem([first], FREE, FORCE_OFFSET))
    assert outcome.result.converged
    path = tmp_path / "candidates.yaml"
    path.write_text(CANDIDATES, encoding="utf-8")
    calibrated = calibrated_from(outcome.result, synthetic.DEVICE, {"s1": first.inputs})
    return first, outcome.result, plan(calibrated, read_candidates(path))


def test_plan_agrees_with_the_fits_covariance(planned: tuple) -> None:
    _, result, found = planned
    for name in FREE:
        assert found.before[name] == pytest.approx(
            result.parameters[name].stderr, rel=FIT_AGREEMENT
        )


def test_a_repeat_halves_the_covariance(planned: tuple) -> None:
    _, _, found = planned
    by_name = {c.name: c for c in found.candidates}
    for name in FREE:
        before = found.before[name]
        assert by_name["repeat"].after[name] == pytest.approx(before / math.sqrt(2), rel=ANALYTIC)
        assert by_name["quieter-repeat"].after[name] == pytest.approx(
            before / math.sqrt(5), rel=ANALYTIC
        )
    # halving a 4 x 4 covariance lowers log det by 4 ln 2 and each variance by half
    assert by_name["repeat"].d_gain == pytest.approx(4 * math.log(2), rel=ANALYTIC)
    assert by_name["repeat"].a_gain == pytest.approx(0.5, rel=ANALYTIC)
    assert by_name["idle-0.5s"].d_gain == pytest.approx(0.0, abs=1e-6)


def test_a_second_stress_level_ranks_above_a_repeat(planned: tuple) -> None:
    _, _, found = planned
    order = [c.name for c in found.candidates]
    assert order.index("preload-4N") < order.index("repeat") < order.index("idle-0.5s")
    # CA is what the second stress level separates: it shrinks much more than by the repeat
    top = {c.name: c for c in found.candidates}["preload-4N"]
    assert top.after["CA"] < 0.6 * found.before["CA"]


def test_the_prediction_matches_a_refit_with_the_candidate(
    planned: tuple, rng: np.random.Generator
) -> None:
    first, result, found = planned
    best = next(c for c in found.candidates if c.name == "preload-4N")
    second = _session(rng, "preload-4N", 4.0)
    refit = fit(synthetic.problem([first, second], FREE, FORCE_OFFSET)).result
    assert refit.converged
    for name in FREE:
        reported = refit.parameters[name].stderr
        assert reported == pytest.approx(best.after[name], rel=PREDICTION_REPORTED)
        unscaled = reported / math.sqrt(refit.redchi)
        predicted = best.after[name] / math.sqrt(result.redchi)
        assert unscaled == pytest.approx(predicted, rel=PREDICTION_UNSCALED)


def test_every_kind_of_per_session_value_is_rebuilt_from_the_fit(
    rng: np.random.Generator, tmp_path: Path
) -> None:
    # time offset, channel offset, ambient and preload per session, read back from fit.json's
    # names (``geometry.load.preload_n[s1]``): "before" is still fit.json's covariance, and a
    # repeat (with its own four values) still halves it
    first = synthetic.session(rng, "s1", {"kind": "blocked", "preload_n": 2.0}, CHANNELS,
                              time_offset=0.2)  # fmt: skip
    first = dataclasses.replace(first, meta={"geometry": first.geometry, "ambient_c": 23.0})
    names = ("time_offset", "offset.force", "ambient_c", "geometry.load.preload_n")
    nuisances = tuple(nuisance_of(n, None, device=synthetic.DEVICE, where="test") for n in names)
    result = fit(synthetic.problem([first], FREE, nuisances)).result
    assert result.converged
    path = tmp_path / "candidates.yaml"
    path.write_text("candidates:\n  - {name: repeat, like: s1}\n", encoding="utf-8")
    calibrated = calibrated_from(result, synthetic.DEVICE, {"s1": first.inputs})
    found = plan(calibrated, read_candidates(path))
    for name in FREE:
        assert found.before[name] == pytest.approx(
            result.parameters[name].stderr, rel=FIT_AGREEMENT
        )
        after = found.candidates[0].after[name]
        assert after == pytest.approx(found.before[name] / math.sqrt(2), rel=ANALYTIC)


def test_a_heating_record_learns_which_experiment_would_give_ms(
    rng: np.random.Generator, tmp_path: Path
) -> None:
    # an 8 s record that only heats never forms martensite: Ms does not move the force at all,
    # so the fit cannot determine it (no "before"); a repeat cannot either, a record that goes
    # on to cool (30 s) can
    load = {"kind": "blocked", "preload_n": 2.0}
    heating = synthetic.session(rng, "heating", load, ("force",), duration=8.0)
    free = ("As", "Af", "CA", "h", "Ms")
    params = ParameterSet.from_specs(synthetic.DEVICE.parameters, free)
    calibrated = Calibrated(
        device=synthetic.DEVICE,
        params=params.with_values(synthetic.TRUTH),
        experiments=(heating,),
        nuisances=(),
        per_session=({},),
        stderr={},
        units={},
        redchi=1.0,
    )
    path = tmp_path / "candidates.yaml"
    path.write_text(
        "candidates:\n  - {name: repeat, like: heating}\n"
        "  - {name: with-cooling, like: heating, duration_s: 30}\n",
        encoding="utf-8",
    )
    found = plan(calibrated, read_candidates(path))
    assert found.before is None
    document = found.to_dict()
    assert [c["name"] for c in document["candidates"]] == ["with-cooling", "repeat"]
    assert [c["determines_targets"] for c in document["candidates"]] == [True, False]
    assert [c["chosen"] for c in document["candidates"]] == [True, False]
    assert document["candidates"][0]["after"]["Ms"] > 0


# ---- the command line, on the bundled blocked example --------------------------------------

CLI_CANDIDATES = """\
candidates:
  - name: current-0.8A
    like: wire-blocked
    protocol: {kind: current, unit: A, steps: [[0, 0], [1, 0.8], [9, 0]]}
  - name: preload-4N
    like: wire-blocked
    geometry: {load: {preload_n: 4.0}}
  - name: with-voltage
    like: wire-blocked
    channels: {force: null, temperature: null, voltage: 0.01}
"""


@pytest.fixture(scope="module")
def example_fit(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """fit.json of the blocked example (a copy; no cleaning, to keep it fast), once per module."""
    folder = tmp_path_factory.mktemp("example") / "wire-blocked"
    shutil.copytree(EXAMPLES / "wire-blocked", folder)
    result = fit_sessions([folder], cleaning=CleaningChoice(enabled=False, sensitivity=False))
    path = folder.parent / "fit.json"
    path.write_text(result.to_json(), encoding="utf-8")
    return path


def test_cli_writes_a_ranked_plan(example_fit: Path, tmp_path: Path, capsys) -> None:
    candidates = tmp_path / "candidates.yaml"
    candidates.write_text(CLI_CANDIDATES, encoding="utf-8")
    out = tmp_path / "plan.json"
    code = main(["plan", str(example_fit), "--candidates", str(candidates), "--out", str(out),
                 "--target", "Af,CA", "--criterion", "A"])  # fmt: skip
    assert code == 0
    plan_json = json.loads(out.read_text(encoding="utf-8"))
    assert plan_json["criterion"] == "A" and plan_json["targets"] == ["Af", "CA"]
    gains = [c["a_gain"] for c in plan_json["candidates"]]
    assert gains == sorted(gains, reverse=True)
    assert [c["chosen"] for c in plan_json["candidates"]] == [True, False, False]
    for name in ("Af", "CA"):
        assert plan_json["check"][name]["ratio"] == pytest.approx(1.0, abs=FIT_AGREEMENT)
        for c in plan_json["candidates"]:
            assert 0 < c["after"][name] <= plan_json["before"][name]
    printed = capsys.readouterr().out
    assert "se CA [Pa/degC]" in printed and "chosen" in printed


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("candidates:\n  - {name: a, like: wire-blocked, preload: 3}\n", "candidates.0.preload"),
        ("candidates:\n  - {name: a, like: nowhere}\n", "candidates.0.like: 'nowhere'"),
        (
            "candidates:\n  - {name: a, like: wire-blocked, channels: {voltage: null}}\n",
            "candidates.0.channels.voltage",
        ),
        (
            "candidates:\n  - {name: a, like: wire-blocked, rate_hz: -5}\n",
            "candidates.0.rate_hz",
        ),
        (
            "candidates:\n  - {name: a, like: wire-blocked,"
            " protocol: {kind: current, unit: A, steps: [[1, 0], [0, 1]]}}\n",
            "candidates.0.protocol.steps.1",
        ),
        (
            "candidates:\n  - {name: a, like: wire-blocked}\n  - {name: a, like: wire-blocked}\n",
            "candidates.1.name",
        ),
        (
            "candidates:\n  - {name: a, like: wire-blocked, protocol: {kind: current, unit: A,"
            " file: nothere.csv, column: I, time: {column: t, unit: s}}}\n",
            "candidates.0.protocol.file: file not found",
        ),
        ("candidates:\n  - {name: a, like: wire-blocked, rate_hz: [1\n", "invalid YAML"),
    ],
)
def test_cli_bad_candidates_exit_2_naming_the_key(
    example_fit: Path, tmp_path: Path, capsys, text: str, expected: str
) -> None:
    candidates = tmp_path / "candidates.yaml"
    candidates.write_text(text, encoding="utf-8")
    out = tmp_path / "plan.json"
    code = main(["plan", str(example_fit), "--candidates", str(candidates), "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1
    assert str(candidates) in err and expected in err
    assert not out.exists()


def test_cli_bad_fit_or_target_exit_2(example_fit: Path, tmp_path: Path, capsys) -> None:
    candidates = tmp_path / "candidates.yaml"
    candidates.write_text("candidates:\n  - {name: a, like: wire-blocked}\n", encoding="utf-8")
    out = tmp_path / "plan.json"
    moved = json.loads(example_fit.read_text(encoding="utf-8"))
    moved["sessions"]["wire-blocked"]["path"] = str(tmp_path / "gone")
    moved_fit = tmp_path / "moved.json"
    moved_fit.write_text(json.dumps(moved), encoding="utf-8")
    cases = [
        ([str(example_fit), "--target", "Ms"], "--target Ms: not a free parameter"),
        ([str(moved_fit)], "sessions.wire-blocked.path"),
        ([str(tmp_path / "none.json")], "none.json: file not found"),
    ]
    for args, expected in cases:
        code = main(["plan", *args, "--candidates", str(candidates), "--out", str(out)])
        err = capsys.readouterr().err.strip()
        assert code == 2 and expected in err and len(err.splitlines()) == 1, err
        assert not out.exists()
