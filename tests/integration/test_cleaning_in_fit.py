"""The Kalman stage inside `calib fit`: logger glitches are flagged and left out of the fit."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import yaml
from smacal_testing import run_calib

RECOVERY_SIGMAS = 3.0  # the bound for the examples
SPIKE_ROWS = (300, 700, 1100)  # data rows of logger.csv hit by a glitch
SPIKE_MM = 5.0  # a glitch far outside the 4 mm stroke


def spiked(example_copy: Callable[[str], Path]) -> Path:
    session = example_copy("wire-bias-spring")
    lines = (session / "logger.csv").read_text().splitlines()
    for row in SPIKE_ROWS:
        cells = lines[row].split(",")
        cells[1] = f"{float(cells[1]) + SPIKE_MM:.3f}"  # x_mm
        lines[row] = ",".join(cells)
    (session / "logger.csv").write_text("\n".join(lines) + "\n")
    return session


def test_glitches_are_flagged_and_do_not_bias_the_fit(example_copy, tmp_path: Path) -> None:
    session = spiked(example_copy)
    truth = yaml.safe_load((session / "truth.yaml").read_text())["parameters"]
    out = tmp_path / "out"
    done = run_calib("fit", session, "--no-sensitivity", "--out", out)
    assert done.returncode == 0, done.stderr
    document = json.loads((out / "fit.json").read_text())
    report = document["cleaning"]["sessions"]["wire-bias-spring"]["channels"]["displacement"]
    assert report["outliers"] == len(SPIKE_ROWS)
    assert document["metrics"]["wire-bias-spring"]["displacement"]["n"] == 1700 - len(SPIKE_ROWS)
    for name, value in truth.items():
        p = document["parameters"][name]
        assert abs(p["value"] - value) <= RECOVERY_SIGMAS * p["stderr"], name
    # without the stage, the glitches pull the fit and inflate its chi-square
    raw = run_calib("fit", session, "--no-clean", "--out", tmp_path / "raw")
    assert (
        json.loads((tmp_path / "raw" / "fit.json").read_text())["redchi"] > 5 * document["redchi"]
    )
    assert raw.returncode in (0, 1)


def test_inspect_and_ingest_on_the_command_line(example_copy, tmp_path: Path) -> None:
    session = example_copy("wire-blocked")
    done = run_calib("inspect", session)
    assert done.returncode == 0 and "force" in done.stdout and "sha256" in done.stdout
    mcap = tmp_path / "rec.mcap"
    assert run_calib("ingest", session, "--out", mcap).returncode == 0
    again = run_calib("inspect", mcap)
    assert again.returncode == 0 and "/smacal/force" in again.stdout
    bad = run_calib("inspect", tmp_path / "missing")
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
