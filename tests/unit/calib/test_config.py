"""Parameter files and --set / --free options."""

from __future__ import annotations

from pathlib import Path

import pytest

from calib.config import (
    apply_overrides,
    parse_free_option,
    parse_per_session_option,
    parse_set_options,
    per_session_nuisances,
    per_session_quantity,
    read_parameter_file,
    read_params_file,
)
from calib.errors import CalibError
from calib.problem import Ambient, ChannelOffset, GeometryValue, Nuisance, TimeOffset
from models.devices.sma_wire import SmaWire
from models.errors import ParameterError
from models.parameters import ParameterSet
from models.registry import get_device

DEVICE = SmaWire()


def defaults() -> ParameterSet:
    return ParameterSet.from_specs(DEVICE.parameters, DEVICE.default_free)


def test_short_and_long_forms(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text("As: 66.5\nh: {value: 90.0, min: 10.0, max: 300.0, vary: false}\n")
    params = apply_overrides(
        defaults(), params_file=read_parameter_file(path), set_items=["CA=9.5e6"], free=None
    )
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
        apply_overrides(defaults(), params_file=read_parameter_file(path), set_items=[], free=None)


def test_inverted_bounds_in_a_file_are_an_error(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text("h: {min: 300.0, max: 10.0}\n")
    with pytest.raises(
        ParameterError, match=r"'h': lower bound \(300.0\) must be less than upper bound \(10.0\)"
    ):
        apply_overrides(defaults(), params_file=read_parameter_file(path), set_items=[], free=None)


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
    params = apply_overrides(
        defaults(), params_file=None, set_items=[], free=parse_free_option("h,Ms")
    )
    assert params.free == ("Ms", "h")


def test_per_session_section_and_option(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text(
        "h: 90.0\nper_session:\n  ambient_c: {min: 10.0, max: 40.0}\n  offset.force:\n  geometry.load.preload_n: {max: 20}\n"
    )
    params_file = read_parameter_file(path)
    nuisances = {n.name: n for n in per_session_nuisances(DEVICE, params_file, ())}
    assert nuisances["ambient_c"] == Nuisance(Ambient(), 10.0, 40.0)
    assert nuisances["offset.force"] == Nuisance(ChannelOffset("force"), -1e6, 1e6)
    assert nuisances["geometry.load.preload_n"] == Nuisance(
        GeometryValue(("load", "preload_n"), "N"), 0.0, 20.0
    )
    assert (nuisances["offset.force"].unit, nuisances["geometry.load.preload_n"].unit) == ("N", "N")
    assert (
        apply_overrides(defaults(), params_file=params_file, set_items=[], free=None)["h"] == 90.0
    )  # not a parameter
    # the option adds names after the file's; one given in both keeps its place, the option's bounds
    both = per_session_nuisances(
        DEVICE, params_file, parse_per_session_option("time_offset,ambient_c")
    )
    assert [n.name for n in both] == [
        "ambient_c", "offset.force", "geometry.load.preload_n", "time_offset",
    ]  # fmt: skip
    assert (both[0].lower, both[-1]) == (-30.0, Nuisance(TimeOffset(), -10.0, 10.0))


def test_per_session_names_that_are_errors() -> None:
    def parse(text: str) -> tuple[Nuisance, ...]:
        return per_session_nuisances(DEVICE, None, parse_per_session_option(text))

    assert [n.name for n in parse("time_offset")] == ["time_offset"]
    with pytest.raises(CalibError, match="--per-session: offset.forse: 'forse' is not a channel"):
        parse("offset.forse")
    with pytest.raises(CalibError, match="expected time_offset, ambient_c"):
        parse("humidity")
    with pytest.raises(CalibError, match="comma-separated"):
        parse_per_session_option(" , ")


def test_a_geometry_key_takes_the_unit_its_device_declares_never_one_read_from_its_name() -> None:
    assert per_session_quantity("geometry.wire.diameter_m", DEVICE, "--per-session") == (
        GeometryValue(("wire", "diameter_m"), "m")
    )
    knee = get_device("knee_orthosis")  # "turns" says nothing of a unit; the device does
    assert per_session_quantity("geometry.spring.turns", knee, "P.yaml").unit == "1"
    with pytest.raises(
        CalibError,
        match=r"^--per-session: geometry.wire.diameter: model 'sma_wire' declares no unit for "
        r"the geometry key 'wire.diameter'; its geometry numbers: wire.diameter_m \[m\], ",
    ):
        per_session_quantity("geometry.wire.diameter", DEVICE, "--per-session")
    with pytest.raises(
        CalibError, match="'isobaric' declares no unit .*; its geometry numbers: none"
    ):
        per_session_quantity("geometry.strain_zero", get_device("isobaric"), "--per-session")


def test_bounds_of_a_per_session_parameter_are_checked(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text("per_session:\n  time_offset: {min: 1.0, max: -1.0, step: 2}\n")
    with pytest.raises(CalibError, match=r"p\.yaml: time_offset.step: unknown field"):
        per_session_nuisances(DEVICE, read_parameter_file(path), ())
    path.write_text("per_session:\n  time_offset: {min: 1.0, max: -1.0}\n")
    with pytest.raises(CalibError, match=r"'time_offset': lower bound \(1.0\) must be less"):
        per_session_nuisances(DEVICE, read_parameter_file(path), ())
    path.write_text("per_session:\n  time_offset: 2.0\n")
    with pytest.raises(CalibError, match=r"time_offset: expected a mapping \{min, max\}"):
        per_session_nuisances(DEVICE, read_parameter_file(path), ())


def test_a_duplicate_key_in_a_parameter_file_names_its_line(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text("As: 66.5\nh: 90.0\nAs: 67.0\n")
    with pytest.raises(
        CalibError, match=r"p\.yaml: line 3, column 1: not a valid YAML file: duplicate key 'As'"
    ):
        apply_overrides(defaults(), params_file=read_parameter_file(path), set_items=[], free=None)
