"""``calib dsc`` end to end on the real SMA-REACT DSC export and on bad inputs.

SLM NiTi 50.3 (at. % Ni, as-built powder; SOURCES.md 1.6). Nothing in the file or in SMA-REACT
documents its transformation temperatures (its preprocessor only plots the curves), so the
numbers are checked for plausibility and consistency here; their correctness rests on the
analytic tests of tests/unit/calib/test_dsc_analysis.py.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import yaml
from smacal_testing import run_calib
from support.dsc_export import Bump, pyris_text, scan
from unit.ingest.external_paths import REACT

from calib.cli import main
from calib.pipeline import initial_parameters
from models.registry import get_device

DSC = REACT / "DSC.txt"
# Ni-rich NiTi near 50.3 at. % transforms around room temperature to ~100 degC (the curves of
# DSC.txt: heating peak ~63 degC, cooling peak ~34 degC); these windows only catch gross errors.
PLAUSIBLE_C = {"As": (40, 70), "Af": (60, 100), "Ms": (30, 60), "Mf": (10, 40)}
PLAUSIBLE_DH_J_PER_G = (10.0, 45.0)  # NiTi: ~15-35 J/g, the R-phase included
# The 10 and 5 K/min cooling scans agree this well on Ms, Mf (thermal lag ~ rate x 0.1 min).
RATE_AGREEMENT_K = 1.5
TANGENT_TOL_K = 0.02  # as in test_dsc_analysis: the tangent is stationary at the inflection
NOISY_TANGENT_TOL_K = 0.3  # noise of 0.3 % of the peak height moves the steepest point


def test_real_export_gives_plausible_temperatures_figure_and_params(tmp_path) -> None:
    out, params, figure = tmp_path / "DSC.json", tmp_path / "P.yaml", tmp_path / "DSC.svg"
    done = run_calib("dsc", DSC, "--out", out, "--params-out", params, "--figure", figure)
    assert done.returncode == 0, done.stderr
    document = json.loads(out.read_text())
    for name, (low, high) in PLAUSIBLE_C.items():
        assert low < document[name] < high, (name, document[name])
    assert document["Mf"] < document["Ms"] and document["As"] < document["Af"]
    assert PLAUSIBLE_DH_J_PER_G[0] < document["dH"] < PLAUSIBLE_DH_J_PER_G[1]
    assert document["dH_heating"] > 0 > document["dH_cooling"]
    assert document["headline"]["rate_k_per_min"] == 5.0  # the slower of 10 and 5 K/min
    assert document["heat_flow_convention"] == "endothermic up"
    scans = {s["segment"]: s for s in document["scans"]}
    assert set(scans) == {2, 4, 6, 8}
    assert "does not settle" in scans[4]["error"]  # 10 K/min heating ends before a flat baseline
    assert abs(scans[2]["Ms"] - scans[6]["Ms"]) < RATE_AGREEMENT_K
    assert abs(scans[2]["Mf"] - scans[6]["Mf"]) < RATE_AGREEMENT_K
    assert len(scans[6]["peaks"]) == 2  # the R-phase peak above the martensite peak
    assert scans[6]["peaks"][1]["temperature_c"] > scans[6]["peaks"][0]["temperature_c"]
    svg = figure.read_text()
    assert svg.startswith("<?xml") and "heat flow [W/g]" in svg and "As 55" in svg
    loaded = initial_parameters(get_device("sma_wire"), params_file=params)  # calib fit's loader
    for name in ("As", "Af", "Ms", "Mf"):
        assert loaded[name] == document[name]
        assert loaded.parameter(name).origin == "file"
    assert loaded["dH"] == document["dH"] * 1e3  # J/g -> J/kg, the model's unit
    assert "calib has no priors" in params.read_text()


def test_params_file_keeps_only_the_models_names(tmp_path) -> None:
    params = tmp_path / "P.yaml"
    done = run_calib("dsc", DSC, "--params-out", params, "--model", "isobaric")
    assert done.returncode == 0, done.stderr
    entries = yaml.safe_load(params.read_text())
    assert set(entries) == {"As", "Af", "Ms", "Mf"}  # isobaric has no dH
    assert "not a parameter of model 'isobaric'" in params.read_text()
    initial_parameters(get_device("isobaric"), params_file=params)


def _export(tmp_path, bumps, name="flat.txt"):
    _, _, heating = scan(
        start_c=-10, end_c=120, rate_k_per_s=1 / 6, bumps=bumps, baseline=(0, -300)
    )
    _, _, cooling = scan(
        start_c=120, end_c=-10, rate_k_per_s=1 / 6, bumps=bumps, baseline=(0, -300), sign=-1
    )
    noise = np.random.default_rng(1).normal(0, 0.01, heating.shape)  # mW; fixed, not a test rng
    text = pyris_text([("heat", -10, 120, 10, heating + noise), ("cool", 120, -10, 10, cooling)])
    path = tmp_path / name
    path.write_bytes(text.encode("iso-8859-1"))
    return path


def test_synthetic_export_through_the_command(tmp_path) -> None:
    bump = Bump(centre_c=50.0, half_width_k=10.0, height=3.0)  # mW
    out = tmp_path / "DSC.json"
    done = run_calib("dsc", _export(tmp_path, [bump], "peak.txt"), "--out", out)
    assert done.returncode == 0, done.stderr
    document = json.loads(out.read_text())
    # the heating carries noise of 0.3 % of the height, the cooling none
    assert abs(document["As"] - bump.tangent_low_c) < NOISY_TANGENT_TOL_K
    assert abs(document["Af"] - bump.tangent_high_c) < NOISY_TANGENT_TOL_K
    assert abs(document["Mf"] - bump.tangent_low_c) < TANGENT_TOL_K
    assert abs(document["Ms"] - bump.tangent_high_c) < TANGENT_TOL_K


def test_bad_inputs_exit_2_with_one_line_and_write_nothing(tmp_path, capsys) -> None:
    # in this process (calib.cli.main), as the subprocess runs above cost seconds each
    out = tmp_path / "DSC.json"
    not_dsc = tmp_path / "logger.csv"
    not_dsc.write_text("t_s,T_C\n0,20\n")
    holds = tmp_path / "holds.txt"
    holds.write_bytes(pyris_text([("hold", 20, 20, 0.5, np.zeros(30))]).encode("iso-8859-1"))
    cases = {
        not_dsc: "logger.csv: no data block found",
        holds: "holds.txt: no heating or cooling scan",
        _export(tmp_path, []): "flat.txt: no heating scan with a transformation peak",
    }
    for path, message in cases.items():
        code = main(["dsc", str(path), "--out", str(out), "--figure", str(tmp_path / "f.svg")])
        stderr = capsys.readouterr().err
        assert code == 2, stderr
        assert message in stderr and len(stderr.strip().splitlines()) == 1
        assert not out.exists() and not (tmp_path / "f.svg").exists()
    assert main(["dsc", str(DSC), "--out", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err


def test_outer_flanks_and_rate_choice(tmp_path, capsys) -> None:
    out = tmp_path / "DSC.json"
    assert main(["dsc", str(DSC), "--out", str(out), "--flanks", "outer"]) == 0
    document = json.loads(out.read_text())
    heating = next(s for s in document["scans"] if s["segment"] == 8)
    assert (
        document["Af"] == heating["peaks"][-1]["tangent_high"]["temperature_c"]
    )  # the last peak's
    assert (
        document["Af"] > heating["peaks"][0]["tangent_high"]["temperature_c"]
    )  # beyond the main one's
    assert document["headline"]["flanks"] == "outer"
    capsys.readouterr()
    assert main(["dsc", str(DSC), "--rate", "10"]) == 2  # the 10 K/min heating has no result
    assert "--rate 10: expected a rate [K/min] with both" in capsys.readouterr().err


def test_figure_type_follows_its_suffix(tmp_path, capsys) -> None:
    # file signatures: PNG's 8-byte magic, "%PDF-"; an unknown suffix is refused before any work
    for name, magic in (("f.png", b"\x89PNG\r\n\x1a\n"), ("f.pdf", b"%PDF-")):
        assert main(["dsc", str(DSC), "--figure", str(tmp_path / name)]) == 0
        assert (tmp_path / name).read_bytes().startswith(magic)
    capsys.readouterr()
    assert main(["dsc", str(DSC), "--figure", str(tmp_path / "f.txt")]) == 2
    stderr = capsys.readouterr().err
    assert "--figure" in stderr and ".svg, .png, .pdf" in stderr
    assert not (tmp_path / "f.txt").exists()


def test_dsc_parameters_start_a_campaign_group(tmp_path, capsys) -> None:
    # calib dsc --params-out P.yaml, named as a group's params: in campaign.yaml, gives that
    # group's starting values (through the loader calib fit uses)
    from smacal_testing import EXAMPLES

    from calib.campaign_file import load_campaign
    from calib.cleaning_stage import CleaningChoice
    from calib.fit import FitOptions
    from calib.pipeline import ParameterChoices

    root = tmp_path / "root"
    for name in ("wire-bias-spring", "wire-blocked"):
        shutil.copytree(EXAMPLES / name, root / name)
    assert main(["dsc", str(DSC), "--params-out", str(root / "dsc-start.yaml")]) == 0
    capsys.readouterr()
    (root / "campaign.yaml").write_text(
        "groups:\n  wire:\n    sessions: [wire-bias-spring, wire-blocked]\n"
        "    params: dsc-start.yaml\n"
    )
    campaign = load_campaign(
        root,
        ["wire-bias-spring", "wire-blocked"],
        model=None,
        choices=ParameterChoices(),
        options=FitOptions(),
        cleaning=CleaningChoice(),
    )
    (group,) = campaign.groups
    start = initial_parameters(get_device("sma_wire"), params_file=group.choices.params_file)
    document = yaml.safe_load((root / "dsc-start.yaml").read_text())
    for name in ("As", "Af", "Ms", "Mf"):
        assert start[name] == document[name]["value"]  # the DSC's tangent temperatures
