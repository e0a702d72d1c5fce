"""The project's YAML loader: YAML 1.2 floats, quoted text kept, duplicate keys refused, and
every place that reads YAML (manifest, protocol YAML, parameter file, truth.yaml) uses it."""

from __future__ import annotations

import math

import pytest
import yaml

import ingest.yaml_loader as yaml_loader
from calib.config import read_params_file
from calib.demo import read_truth
from calib.errors import CalibError
from ingest.errors import ManifestError
from ingest.manifest import load_manifest
from ingest.session import load_protocol_file
from ingest.yaml_loader import FastYamlLoader, YamlLoader, load_yaml

LOADERS = [YamlLoader, FastYamlLoader]

# YAML 1.2 floats that PyYAML's YAML 1.1 resolver reads as text, with their values
YAML12_FLOATS = [
    ("1e-6", 1e-6), ("1E6", 1e6), ("1.5e6", 1.5e6), ("-2.5e3", -2500.0), ("1.e5", 1e5),
    (".5e3", 500.0), ("+1e3", 1000.0), ("-.5", -0.5), ("+.5", 0.5), ("1_000e-3", 1.0),
]  # fmt: skip
# values that read as before: YAML 1.1 floats and integers, and text that only looks numeric
UNCHANGED = [
    ("-2.5e+3", -2500.0), (".5", 0.5), ("6.", 6.0), ("-2.5", -2.5), ("12", 12), ("-3", -3), ("1_000", 1000),
    ("1_000.5", 1000.5), ('"1e-6"', "1e-6"), ("'1E6'", "1E6"), ("1e", "1e"), ("e5", "e5"),
    (".e5", ".e5"), ("1e-6x", "1e-6x"), ("1e_3", "1e_3"), ("1.5e", "1.5e"),
]  # fmt: skip


@pytest.mark.parametrize("loader", LOADERS, ids=lambda c: c.__name__)
@pytest.mark.parametrize(("text", "value"), YAML12_FLOATS)
def test_yaml12_floats_are_numbers(loader: type, text: str, value: float) -> None:
    assert yaml.safe_load(text) == text  # the YAML 1.1 reading this loader corrects
    found = yaml.load(f"x: {text}", Loader=loader)["x"]
    assert isinstance(found, float) and found == value


@pytest.mark.parametrize("loader", LOADERS, ids=lambda c: c.__name__)
@pytest.mark.parametrize(("text", "value"), UNCHANGED)
def test_other_scalars_read_as_before(loader: type, text: str, value: object) -> None:
    found = yaml.load(f"x: {text}", Loader=loader)["x"]
    assert found == yaml.safe_load(text) == value and type(found) is type(value)


@pytest.mark.parametrize("loader", LOADERS, ids=lambda c: c.__name__)
def test_infinities_and_nan_read_as_before(loader: type) -> None:
    found = yaml.load("[.inf, -.inf, .nan, .NaN]", Loader=loader)
    assert found[:2] == [math.inf, -math.inf] and all(math.isnan(v) for v in found[2:])


@pytest.mark.parametrize("loader", LOADERS, ids=lambda c: c.__name__)
def test_a_key_given_twice_is_refused_with_its_line(loader: type) -> None:
    with pytest.raises(yaml.constructor.ConstructorError) as caught:
        yaml.load("a: 1\nb: {c: 2, c: 3}\n", Loader=loader)
    assert caught.value.problem == "duplicate key 'c'"
    assert caught.value.problem_mark.line + 1 == 2


def test_the_resolvers_of_pyyaml_are_left_alone() -> None:
    # the resolver is added to the subclasses only: other users of PyYAML keep YAML 1.1
    assert yaml.safe_load("1e-6") == "1e-6"
    assert yaml.load("1e-6", Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader)) == "1e-6"


@pytest.mark.skipif(not yaml.__with_libyaml__, reason="PyYAML built without libyaml")
def test_valid_text_is_parsed_by_libyaml_only(monkeypatch: pytest.MonkeyPatch) -> None:
    # bench_ingest relies on the C parser: a valid document must never reach the Python one
    assert issubclass(FastYamlLoader, yaml.CSafeLoader)

    class Refuses(yaml.SafeLoader):
        def __init__(self, stream: str) -> None:
            raise AssertionError("the pure-Python loader was used for a valid document")

    monkeypatch.setattr(yaml_loader, "YamlLoader", Refuses)
    assert load_yaml("rho_eA: 1e-6\nsteps: [[0, 0], [1, 6.5e-1]]\n") == {
        "rho_eA": 1e-6, "steps": [[0, 0], [1, 0.65]],
    }  # fmt: skip


def test_a_refused_document_gets_the_python_loaders_message() -> None:
    text = "a: 1\nb: [1, 2\n"
    with pytest.raises(yaml.YAMLError) as python:
        yaml.load(text, Loader=YamlLoader)
    with pytest.raises(yaml.YAMLError) as shared:
        load_yaml(text)
    assert str(shared.value) == str(python.value)


MANIFEST = """\
session: s1
device: sma_wire
ambient_c: 2.3e1
description: "1e-6"
geometry:
  wire: {diameter_m: 2.54e-4, length_m: 1e-1}
  load: {kind: bias_spring, stiffness_n_per_m: 1E3, preload_n: 3}
protocol: {kind: current, unit: A, steps: [[0, 0], [1, 6.5e-1], [9, 0]]}
sensors:
  logger:
    file: log.csv
    format: csv
    time: {column: t_s, unit: s}
    channels:
      temperature: {column: T_C, unit: degC, sigma: 5e-2}
"""


def test_the_manifest_reads_1e_numbers_everywhere(tmp_path) -> None:
    (tmp_path / "log.csv").write_text("t_s,T_C\n0,23\n1,24\n", encoding="utf-8")
    (tmp_path / "session.yaml").write_text(MANIFEST, encoding="utf-8")
    manifest = load_manifest(tmp_path / "session.yaml")
    # geometry is passed on as read (no schema coerces it): the loader alone makes these numbers
    assert manifest.geometry["wire"]["length_m"] == 0.1
    assert manifest.geometry["load"]["stiffness_n_per_m"] == 1000.0
    assert manifest.ambient_c == 23.0
    assert manifest.sensors["logger"].channels["temperature"].sigma == 0.05
    assert manifest.description == "1e-6"  # quoted: text, where text is expected


def test_a_quoted_number_in_the_geometry_stays_text(tmp_path) -> None:
    (tmp_path / "log.csv").write_text("t_s,T_C\n0,23\n1,24\n", encoding="utf-8")
    text = MANIFEST.replace("length_m: 1e-1", 'length_m: "1e-1"')
    (tmp_path / "session.yaml").write_text(text, encoding="utf-8")
    assert load_manifest(tmp_path / "session.yaml").geometry["wire"]["length_m"] == "1e-1"


def test_the_manifest_still_refuses_a_duplicate_key_naming_the_line(tmp_path) -> None:
    (tmp_path / "log.csv").write_text("t_s,T_C\n0,23\n1,24\n", encoding="utf-8")
    (tmp_path / "session.yaml").write_text(MANIFEST + "ambient_c: 24\n", encoding="utf-8")
    with pytest.raises(ManifestError) as caught:
        load_manifest(tmp_path / "session.yaml")
    line = MANIFEST.count("\n") + 1
    assert caught.value.problem == f"line {line}, column 1: invalid YAML: duplicate key 'ambient_c'"


def test_a_protocol_yaml_reads_yaml12_floats(tmp_path) -> None:
    # +.65 is text in YAML 1.1 and matches no exponent: only the loader makes it a number
    path = tmp_path / "pulse.yaml"
    path.write_text("kind: current\nunit: A\nsteps: [[0, 0], [1e0, +.65], [9, 0]]\n", "utf-8")
    protocol = load_protocol_file(path)
    assert protocol.time.tolist() == [0.0, 1.0, 9.0]
    assert protocol.values.tolist() == [0.0, 0.65, 0.0]


def test_a_parameter_file_reads_1e_6_as_a_number(tmp_path) -> None:
    path = tmp_path / "P.yaml"
    path.write_text("rho_eA: 1e-6\nh: {value: 1.2E2, min: 5e1, max: 2e+2}\n", encoding="utf-8")
    assert read_params_file(path) == {
        "rho_eA": {"value": 1e-6}, "h": {"value": 120.0, "min": 50.0, "max": 200.0},
    }  # fmt: skip


def test_a_quoted_number_in_a_parameter_file_is_still_refused(tmp_path) -> None:
    path = tmp_path / "P.yaml"
    path.write_text('rho_eA: "1e-6"\n', encoding="utf-8")
    with pytest.raises(CalibError, match=r"P.yaml: rho_eA.value: expected a number, found '1e-6'"):
        read_params_file(path)


def test_truth_yaml_reads_1e_numbers(tmp_path) -> None:
    (tmp_path / "truth.yaml").write_text("parameters: {rho_eA: 1e-6, h: 9.5E1}\n", "utf-8")
    assert read_truth(tmp_path) == {"rho_eA": 1e-6, "h": 95.0}
