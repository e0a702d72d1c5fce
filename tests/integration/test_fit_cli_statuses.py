"""Issue 11 through the command line: statuses and their exit codes, options checked only where
they apply, provenance and the chosen defaults in fit.json."""

from __future__ import annotations

import json
from pathlib import Path

import yaml
from smacal_testing import run_calib

NO_SENSITIVITY = "--no-sensitivity"  # the cleaning refits are not what these tests are about


def _edit_manifest(session: Path, **changes: object) -> None:
    manifest = session / "session.yaml"
    document = yaml.safe_load(manifest.read_text())
    document.update(changes)
    manifest.write_text(yaml.safe_dump(document))


def test_sampler_options_without_the_sampler_are_ignored_with_a_warning(
    example_copy, tmp_path: Path
) -> None:
    session = example_copy("wire-blocked")
    out = tmp_path / "out"
    done = run_calib("fit", session, "--free", "h", "--emcee-steps", "100", NO_SENSITIVITY,
                     "--out", out)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "--emcee-steps apply only to --method emcee; ignored" in done.stderr
    assert "Traceback" not in done.stderr


def test_a_burn_in_longer_than_the_chain_is_one_line_and_exit_2(
    example_copy, tmp_path: Path
) -> None:
    session = example_copy("wire-blocked")
    out = tmp_path / "out"
    done = run_calib("fit", session, "--method", "emcee", "--emcee-burn", "700", "--out", out)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "--emcee-burn 700" in lines[0] and "--emcee-steps (600)" in lines[0]
    assert not out.exists()


def test_a_parameter_the_data_cannot_see_is_not_identified_with_exit_1(
    example_copy, tmp_path: Path
) -> None:
    # the model is told the current never switches off: Mf (cooling) cannot change its force
    session = example_copy("wire-blocked")
    _edit_manifest(
        session, protocol={"kind": "current", "unit": "A", "steps": [[0.0, 0.0], [1.0, 0.65]]}
    )
    out = tmp_path / "out"
    done = run_calib("fit", session, "--free", "Mf", NO_SENSITIVITY, "--out", out)
    assert done.returncode == 1, done.stderr
    document = json.loads((out / "fit.json").read_text())
    assert document["status"] == "not_identified"
    assert "Mf" in document["message"] and document["parameters"]["Mf"]["stderr"] is None
    assert "NOT IDENTIFIED" in (out / "report.html").read_text()


def test_set_values_keep_their_origin_and_the_reference_its_source(
    example_copy, tmp_path: Path
) -> None:
    session = example_copy("wire-blocked")
    out = tmp_path / "out"
    done = run_calib("fit", session, "--free", "h", "--set", "h=120", "--set", "As=70.5",
                     NO_SENSITIVITY, "--out", out)  # fmt: skip
    assert done.returncode == 0, done.stderr
    parameters = json.loads((out / "fit.json").read_text())["parameters"]
    h, a = parameters["h"], parameters["As"]
    assert (h["initial"], h["initial_origin"], h["origin"]) == (120.0, "command line", "fitted")
    assert h["reference"] != 120.0 and "--set" not in h["source"]  # the default's literature
    assert (a["value"], a["origin"], a["vary"]) == (70.5, "command line", False)
    assert parameters["Mf"]["origin"] == "default"


def test_the_start_and_defaults_chosen_are_in_fit_json(example_copy, tmp_path: Path) -> None:
    session = example_copy("wire-bias-spring")
    out = tmp_path / "out"
    done = run_calib("fit", session, NO_SENSITIVITY, "--out", out)
    assert done.returncode == 0, done.stderr
    info = json.loads((out / "fit.json").read_text())["method_info"]
    # one session with a temperature-displacement loop: the tangent start is the default
    assert info["start"]["requested"] == "auto" and info["start"]["method"] == "tangent"
    assert "temperature-deformation loops" in info["start"]["why"]
    assert any("one stress level" in n for n in info["defaults"]["notes"])
    assert info["defaults"]["free"] == ["As", "Af", "CA", "h"]
