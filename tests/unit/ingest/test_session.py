"""Session folder -> Recording: conversions, sync, time checks, hashes, protocol."""

from __future__ import annotations

import copy
import hashlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from ingest.errors import DataFormatError, ManifestError
from ingest.recording import Recording
from ingest.session import InputFile, ProtocolData, Session, load_protocol_file, load_session

# Every expected value is a product of two short decimals computed in float64: a few ulps.
RTOL = 1e-12
REPO = Path(__file__).resolve().parents[3]

LOG = "t_s,x_mm,T_C,F_V\n0.0,1.5,23.0,0.10\n0.1,NA,24.0,0.20\n0.2,2.5,25.0,0.30\n"

WIRE = {
    "session": "wire-bias-450mA",
    "device": "sma_wire",
    "ambient_c": 23.0,
    "description": "bias spring, 450 mA",
    "geometry": {"wire": {"diameter_m": 2.54e-4, "length_m": 0.10}},
    "protocol": {"kind": "current", "unit": "A", "steps": [[0.0, 0.0], [1.0, 0.45], [6.0, 0.0]]},
    "sensors": {
        "logger": {
            "file": "log.csv",
            "format": "csv",
            "na_values": ["NA"],
            "time": {"column": "t_s", "unit": "s"},
            "channels": {
                "displacement": {"column": "x_mm", "unit": "mm"},
                "temperature": {"column": "T_C", "unit": "degC"},
            },
        }
    },
}


def make_session(tmp_path, change=None, files=None) -> Path:
    """Write a session folder: the manifest (WIRE, changed) and its raw files."""
    manifest = copy.deepcopy(WIRE)
    if change is not None:
        change(manifest)
    for name, text in (files or {"log.csv": LOG}).items():
        (tmp_path / name).write_text(text, encoding="utf-8", newline="")
    (tmp_path / "session.yaml").write_text(yaml.safe_dump(manifest), encoding="utf-8")
    return tmp_path


def channels(manifest: dict) -> dict:
    return manifest["sensors"]["logger"]["channels"]


def test_wire_session_loads_in_si_units(tmp_path):
    session = load_session(make_session(tmp_path))
    assert isinstance(session, Session)
    assert isinstance(session.recording, Recording)
    displacement = session.recording["displacement"]
    assert displacement.unit == "m"
    # mm -> m by hand; the 'NA' row (t = 0.1 s) is dropped from this channel only.
    np.testing.assert_allclose(displacement.values, [1.5e-3, 2.5e-3], rtol=RTOL)
    np.testing.assert_allclose(displacement.time, [0.0, 0.2], rtol=RTOL)
    np.testing.assert_allclose(session.recording["temperature"].values, [23.0, 24.0, 25.0])
    assert displacement.provenance.locator == "column 'x_mm'"
    assert displacement.provenance.path == str((tmp_path / "log.csv").resolve())


def test_recording_meta_comes_from_the_manifest(tmp_path):
    session = load_session(make_session(tmp_path) / "session.yaml")
    meta = session.recording.meta
    assert session.recording.session == "wire-bias-450mA"
    assert meta["device"] == "sma_wire"
    assert meta["ambient_c"] == 23.0
    assert meta["geometry"] == {"wire": {"diameter_m": 2.54e-4, "length_m": 0.10}}
    assert meta["description"] == "bias spring, 450 mA"
    assert meta["manifest"] == str((tmp_path / "session.yaml").resolve())
    assert session.folder == tmp_path.resolve()


def test_steps_protocol_holds_in_si(tmp_path):
    session = load_session(
        make_session(
            tmp_path,
            lambda m: m.update(
                protocol={"kind": "current", "unit": "mA", "steps": [[0.0, 0.0], [1.0, 450.0]]}
            ),
        )
    )
    protocol = session.protocol
    assert isinstance(protocol, ProtocolData)
    assert (protocol.kind, protocol.unit, protocol.interpolation) == ("current", "A", "hold")
    np.testing.assert_allclose(protocol.values, [0.0, 0.45], rtol=RTOL)
    np.testing.assert_array_equal(protocol.time, [0.0, 1.0])


def test_input_hashes_match_hashlib_and_raw_files_are_unchanged(tmp_path):
    folder = make_session(tmp_path)
    before = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.iterdir()}
    session = load_session(folder)
    after = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.iterdir()}
    assert after == before
    assert session.inputs == (
        InputFile(str(folder.resolve() / "session.yaml"), before["session.yaml"]),
        InputFile(str(folder.resolve() / "log.csv"), before["log.csv"]),
    )
    assert session.recording["displacement"].provenance.sha256 == before["log.csv"]


def test_scale_offset_and_sigma_go_straight_to_si(tmp_path):
    force = {"column": "F_V", "unit": "V", "scale": 50.0, "offset": -1.0, "sigma": 0.002}
    session = load_session(make_session(tmp_path, lambda m: channels(m).update(force=force)))
    # 50 N/V * [0.1, 0.2, 0.3] V - 1 N, by hand; sigma 0.002 V * 50 N/V = 0.1 N.
    np.testing.assert_allclose(session.recording["force"].values, [4.0, 9.0, 14.0], rtol=RTOL)
    assert session.sigmas["force"] == pytest.approx(0.1, rel=RTOL)


def test_sigma_converts_like_a_difference(tmp_path):
    def change(manifest):
        channels(manifest)["temperature"].update(unit="degF", sigma=0.9)
        channels(manifest)["displacement"]["sigma"] = 0.01

    session = load_session(make_session(tmp_path, change))
    # A 0.9 degF spread is 0.5 degC (no -32 offset); 0.01 mm is 1e-5 m.
    assert dict(session.sigmas) == pytest.approx({"temperature": 0.5, "displacement": 1e-5})
    # The values themselves are affine: 23 degF = -5 degC.
    assert session.recording["temperature"].values[0] == pytest.approx(-5.0, rel=RTOL)


def test_sync_offset_is_added_to_the_sensor_time(tmp_path):
    session = load_session(make_session(tmp_path, lambda m: m.update(sync={"logger": 0.5})))
    np.testing.assert_allclose(session.recording["temperature"].time, [0.5, 0.6, 0.7], rtol=RTOL)


def test_rate_time_base(tmp_path):
    def change(manifest):
        manifest["sensors"]["logger"]["time"] = {"rate_hz": 4.0}

    session = load_session(make_session(tmp_path, change))
    np.testing.assert_array_equal(session.recording["temperature"].time, [0.0, 0.25, 0.5])


def test_tsv_with_decimal_comma_and_units_row(tmp_path):
    def change(manifest):
        manifest["sensors"]["logger"].update(
            file="log.tsv",
            format="tsv",
            decimal=",",
            units_row=True,
            na_values=[],
            time={"column": "t_ms", "unit": "ms"},
        )

    text = "t_ms\tx_mm\tT_C\nms\tmm\tdegC\n0\t1,5\t23\n500\t2\t24,5\n"
    session = load_session(make_session(tmp_path, change, {"log.tsv": text}))
    np.testing.assert_allclose(session.recording["temperature"].time, [0.0, 0.5], rtol=RTOL)
    np.testing.assert_allclose(session.recording["temperature"].values, [23.0, 24.5])
    np.testing.assert_allclose(session.recording["displacement"].values, [1.5e-3, 2e-3], rtol=RTOL)


def test_time_not_increasing_names_file_and_line(tmp_path):
    log = "t_s,x_mm,T_C\n0.0,1,23\n0.2,2,24\n0.2,3,25\n"
    with pytest.raises(DataFormatError) as caught:
        load_session(make_session(tmp_path, files={"log.csv": log}))
    assert caught.value.path == str((tmp_path / "log.csv").resolve())
    assert caught.value.line == 4
    assert "time must be strictly increasing" in str(caught.value)


def test_missing_time_value_names_its_line(tmp_path):
    log = "t_s,x_mm,T_C\n0.0,1,23\nNA,2,24\n0.2,3,25\n"
    with pytest.raises(DataFormatError, match=r"log\.csv: line 3: field 't_s': time is missing"):
        load_session(make_session(tmp_path, files={"log.csv": log}))


def test_text_in_a_channel_column_names_file_line_and_token(tmp_path):
    log = "t_s,x_mm,T_C\n0.0,1,23\n0.1,2,hot\n"
    with pytest.raises(DataFormatError, match=r"log\.csv: line 3: field 'T_C': .*found 'hot'"):
        load_session(make_session(tmp_path, files={"log.csv": log}))


def test_missing_column_names_file_and_columns_present(tmp_path):
    log = "t_s,x,T_C\n0.0,1,23\n0.1,2,24\n"
    with pytest.raises(DataFormatError, match=r"log\.csv: line 1: field 'x_mm'.*present: 't_s'"):
        load_session(make_session(tmp_path, files={"log.csv": log}))


def test_folder_without_manifest(tmp_path):
    with pytest.raises(ManifestError, match="no session.yaml in this folder"):
        load_session(tmp_path)


def test_protocol_from_a_file_is_linear_and_converted(tmp_path):
    def change(manifest):
        manifest["protocol"] = {
            "kind": "current",
            "unit": "mA",
            "file": "supply.csv",
            "column": "I_mA",
            "time": {"column": "t_ms", "unit": "ms"},
        }

    files = {"log.csv": LOG, "supply.csv": "t_ms,I_mA\n0,0\n500,450\n1000,\n1500,0\n"}
    session = load_session(make_session(tmp_path, change, files))
    protocol = session.protocol
    assert protocol.interpolation == "linear"
    np.testing.assert_allclose(protocol.time, [0.0, 0.5, 1.5], rtol=RTOL)
    np.testing.assert_allclose(protocol.values, [0.0, 0.45, 0.0], rtol=RTOL)
    supply = (tmp_path / "supply.csv").resolve()
    assert session.inputs[-1] == InputFile(
        str(supply), hashlib.sha256(supply.read_bytes()).hexdigest()
    )


def test_standalone_protocol_yaml(tmp_path):
    (tmp_path / "supply.csv").write_text("t,V\n0,0\n1,2.5\n", encoding="utf-8")
    path = tmp_path / "proto.yaml"
    path.write_text(
        "kind: voltage\nunit: V\nfile: supply.csv\ncolumn: V\ntime: {column: t, unit: s}\n",
        encoding="utf-8",
    )
    protocol = load_protocol_file(path)
    np.testing.assert_array_equal(protocol.values, [0.0, 2.5])
    assert protocol.source == f"{(tmp_path / 'supply.csv').resolve()}: column 'V'"


def test_standalone_protocol_yaml_error_names_file_and_key(tmp_path):
    path = tmp_path / "proto.yaml"
    path.write_text("kind: current\nunit: A\nstep: [[0, 1]]\n", encoding="utf-8")
    with pytest.raises(ManifestError) as caught:
        load_protocol_file(path)
    assert caught.value.path == str(path.resolve())
    assert caught.value.key == "step"


def test_ingest_session_does_not_import_models_or_calib():
    code = (
        "import sys, ingest.session\n"
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('models', 'calib'))\n"
        "assert not bad, bad\n"
    )
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stderr
