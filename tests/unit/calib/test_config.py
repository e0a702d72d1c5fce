"""Parameter files and --set / --free options."""

from __future__ import annotations

from pathlib import Path

import pytest

from calib.config import apply_overrides, parse_free_option, parse_set_options, read_params_file
from calib.errors import CalibError
from models.devices.sma_wire import SmaWire
from models.errors import ParameterError
from models.parameters import ParameterSet

DEVICE = SmaWire()


def defaults() -> ParameterSet:
    return ParameterSet.from_specs(DEVICE.parameters, DEVICE.default_free)


def test_short_and_long_forms(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text("As: 66.5\nh: {value: 90.0, min: 10.0, max: 300.0, vary: false}\n")
    params = apply_overrides(defaults(), path, ["CA=9.5e6"], None)
    assert params["As"] == 66.5 and params["CA"] == 9.5e6
    h = params.parameter("h")
    assert (h.value, h.lower, h.upper, h.vary) == (90.0, 10.0, 300.0, False)
    assert (params.parameter("As").origin, params.parameter("As").source) == ("file", str(path))
    assert (params.parameter("CA").origin, params.parameter("CA").source) == (
        "command line",
        "--set",
    )
    assert params.parameter("Af").origin == "default"


def test_unknown_parameter_is_named(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text("Ass: 66.5\n")
    with pytest.raises(ParameterError, match="unknown parameter 'Ass'"):
        apply_overrides(defaults(), path, [], None)


def test_inverted_bounds_in_a_file_are_an_error(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text("h: {min: 300.0, max: 10.0}\n")
    with pytest.raises(
        ParameterError, match=r"'h': lower bound \(300.0\) must be less than upper bound \(10.0\)"
    ):
        apply_overrides(defaults(), path, [], None)


def test_bad_files_and_options(tmp_path: Path) -> None:
    with pytest.raises(CalibError, match="parameter file not found"):
        read_params_file(tmp_path / "missing.yaml")
    (tmp_path / "a.yaml").write_text("As: {value: 1, step: 2}\n")
    with pytest.raises(CalibError, match=r"As.step: unknown field"):
        read_params_file(tmp_path / "a.yaml")
    (tmp_path / "b.yaml").write_text("As: hot\n")
    with pytest.raises(CalibError, match=r"As.value: expected a number, found 'hot'"):
        read_params_file(tmp_path / "b.yaml")
    with pytest.raises(CalibError, match="expected NAME=NUMBER"):
        parse_set_options(["h"])
    with pytest.raises(CalibError, match="comma-separated"):
        parse_free_option(" , ")


def test_free_option_fixes_the_others() -> None:
    params = apply_overrides(defaults(), None, [], parse_free_option("h,Ms"))
    assert params.free == ("Ms", "h")


def test_per_session_section_and_option(tmp_path: Path) -> None:
    from calib.config import parse_per_session_option, read_nuisances

    path = tmp_path / "p.yaml"
    path.write_text(
        "h: 90.0\nper_session:\n  ambient_c: {min: 10.0, max: 40.0}\n  offset.force:\n  geometry.load.preload_n: {max: 20}\n"
    )
    nuisances = {n.name: n for n in read_nuisances(path)}
    assert (
        nuisances["ambient_c"].unit,
        nuisances["ambient_c"].lower,
        nuisances["ambient_c"].upper,
    ) == ("degC", 10.0, 40.0)
    assert (
        nuisances["offset.force"].unit == "N" and nuisances["geometry.load.preload_n"].unit == "N"
    )
    assert (
        apply_overrides(defaults(), path, [], None)["h"] == 90.0
    )  # the section is not a parameter
    assert [n.name for n in parse_per_session_option("time_offset")] == ["time_offset"]
    with pytest.raises(CalibError, match="'forse' is not a channel"):
        parse_per_session_option("offset.forse")
    with pytest.raises(CalibError, match="cannot tell the unit"):
        parse_per_session_option("geometry.wire.diameter")
    with pytest.raises(CalibError, match="expected time_offset, ambient_c"):
        parse_per_session_option("humidity")


def test_a_duplicate_key_in_a_parameter_file_names_its_line(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text("As: 66.5\nh: 90.0\nAs: 67.0\n")
    with pytest.raises(
        CalibError, match=r"p\.yaml: line 3, column 1: not a valid YAML file: duplicate key 'As'"
    ):
        apply_overrides(defaults(), path, [], None)
