"""The ``calib`` command end to end, in a subprocess, on copies of the example sessions."""

from __future__ import annotations

import json
from pathlib import Path

import yaml
from smacal_testing import file_hashes, run_calib

FIT_JSON_KEYS = {
    "status",
    "message",
    "model",
    "parameters",
    "correlation",
    "metrics",
    "validation",
    "chisqr",
    "redchi",
    "aic",
    "bic",
    "nfev",
    "wall_s",
    "warnings",
    "inputs",
    "versions",
    "command",
}  # DESIGN.md, fit.json contract
PARAMETER_KEYS = {"value", "stderr", "ci95", "min", "max", "vary", "initial", "reference", "source"}


def test_fit_writes_results_and_leaves_raw_files_alone(example_copy, tmp_path: Path) -> None:
    session = example_copy("wire-bias-spring")
    before = file_hashes(session)
    out = tmp_path / "out"
    done = run_calib("fit", session, "--model", "sma_wire", "--out", out)
    assert done.returncode == 0, done.stderr
    document = json.loads((out / "fit.json").read_text())
    assert FIT_JSON_KEYS <= set(document)
    assert document["status"] == "converged"
    for name in ("As", "Af", "CA", "h"):
        assert PARAMETER_KEYS <= set(document["parameters"][name])
        assert document["parameters"][name]["vary"] is True
    assert set(document["metrics"]["wire-bias-spring"]) == {"displacement", "temperature"}
    hashes = {Path(i["path"]).name: i["sha256"] for i in document["inputs"]}
    assert hashes == {k: v for k, v in before.items() if k in ("session.yaml", "logger.csv")}
    assert document["command"].startswith("calib fit")
    html = (out / "report.html").read_text()
    assert "wire-bias-spring" in html and before["logger.csv"] in html
    assert file_hashes(session) == before  # raw files unchanged


def test_report_is_rewritten_from_fit_json(example_copy, tmp_path: Path) -> None:
    session = example_copy("wire-blocked")
    out = tmp_path / "out"
    assert run_calib("fit", session, "--free", "h", "--out", out).returncode == 0
    done = run_calib("report", out / "fit.json", "--out", tmp_path / "again.html")
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "again.html").read_text() == (out / "report.html").read_text()


def test_a_fit_that_does_not_converge_exits_1_and_still_writes(
    example_copy, tmp_path: Path
) -> None:
    session = example_copy("wire-blocked")
    out = tmp_path / "out"
    done = run_calib("fit", session, "--max-nfev", "3", "--out", out)
    assert done.returncode == 1
    assert json.loads((out / "fit.json").read_text())["status"] == "failed"
    assert "failed" in (out / "report.html").read_text()


def test_typo_in_a_manifest_key_exits_2_naming_the_key(example_copy, tmp_path: Path) -> None:
    session = example_copy("wire-bias-spring")
    text = (session / "session.yaml").read_text().replace("channels:", "chanels:")
    (session / "session.yaml").write_text(text)
    done = run_calib("fit", session, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert "sensors.logger.chanels" in done.stderr and len(done.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_missing_raw_file_exits_2_naming_the_file(example_copy, tmp_path: Path) -> None:
    session = example_copy("wire-bias-spring")
    (session / "logger.csv").unlink()
    done = run_calib("fit", session, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert "logger.csv" in done.stderr and "sensors.logger.file" in done.stderr


def test_unknown_parameter_and_inverted_bounds_exit_2(example_copy, tmp_path: Path) -> None:
    session = example_copy("wire-blocked")
    done = run_calib("fit", session, "--free", "As,hh", "--out", tmp_path / "out")
    assert done.returncode == 2 and "'hh'" in done.stderr
    params = tmp_path / "p.yaml"
    params.write_text(yaml.safe_dump({"CA": {"min": 2e7, "max": 1e6}}))
    done = run_calib("fit", session, "--params", params, "--out", tmp_path / "out")
    assert done.returncode == 2 and "'CA'" in done.stderr and "lower bound" in done.stderr


def test_models_json_lists_sma_wire_with_units() -> None:
    done = run_calib("models", "--json")
    assert done.returncode == 0
    (wire,) = [m for m in json.loads(done.stdout) if m["name"] == "sma_wire"]
    units = {p["name"]: p["unit"] for p in wire["parameters"]}
    assert units["As"] == "degC" and units["CA"] == "Pa/degC" and units["h"] == "W/(m^2*K)"
    assert wire["default_free"] == ["As", "Af", "CA", "h"]


def test_simulate_writes_the_csv_contract(tmp_path: Path) -> None:
    out = tmp_path / "sim.csv"
    done = run_calib(
        "simulate", "sma_wire", "--set", "h=120", "--t-end", "5", "--dt", "0.5", "--out", out
    )
    assert done.returncode == 0, done.stderr
    lines = out.read_text().splitlines()
    assert lines[0].split(",")[:3] == ["time [s]", "temperature [degC]", "martensite_fraction [1]"]
    assert "displacement [m]" in lines[0] and "force [N]" in lines[0]
    assert len(lines) == 1 + 11  # 0, 0.5, ..., 5 s


def test_simulate_from_a_protocol_file(tmp_path: Path) -> None:
    protocol = tmp_path / "p.yaml"
    protocol.write_text(
        yaml.safe_dump({"kind": "current", "unit": "mA", "steps": [[0, 0], [1, 700], [6, 0]]})
    )
    out = tmp_path / "sim.csv"
    done = run_calib("simulate", "sma_wire", "--protocol", protocol, "--dt", "0.1", "--out", out)
    assert done.returncode == 0, done.stderr
    rows = [line.split(",") for line in out.read_text().splitlines()[1:]]
    current = [float(r[7]) for r in rows]
    assert max(current) == 0.7 and float(rows[-1][0]) == 16.0  # mA -> A; 10 s after the last step


def test_version_and_usage_errors() -> None:
    assert run_calib("--version").stdout.startswith("calib (smacal)")
    assert run_calib("fit").returncode == 2
    done = run_calib("simulate", "no_such_model", "--out", "x.csv")
    assert done.returncode == 2 and "unknown model 'no_such_model'; available: " in done.stderr
    assert "sma_wire" in done.stderr.split("available: ")[1]


def test_demo_fits_every_example_and_links_the_reports(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    done = run_calib("demo", "--out", out)
    assert done.returncode == 0, done.stderr
    index = (out / "index.html").read_text()
    for name in ("wire-bias-spring", "wire-blocked"):
        assert json.loads((out / name / "fit.json").read_text())["status"] == "converged"
        assert f'href="{name}/report.html"' in index
    assert "truth" in done.stdout  # the recovered values are printed against truth.yaml


def test_validate_predicts_held_out_sessions_and_per_session_offsets(
    example_copy, tmp_path: Path
) -> None:
    fitted, held_out = example_copy("wire-blocked"), example_copy("wire-bias-spring")
    out = tmp_path / "out"
    done = run_calib(
        "fit", fitted, "--per-session", "offset.force", "--validate", held_out, "--out", out
    )
    assert done.returncode == 0, done.stderr
    document = json.loads((out / "fit.json").read_text())
    assert set(document["validation"]["wire-bias-spring"]) == {"displacement", "temperature"}
    assert document["sessions"]["wire-bias-spring"]["role"] == "validation"
    offset = document["parameters"]["offset.force[wire-blocked]"]
    assert (
        offset["unit"] == "N" and abs(offset["value"]) < 3 * offset["stderr"]
    )  # no zero error left
    assert "Validation" in (out / "report.html").read_text()
