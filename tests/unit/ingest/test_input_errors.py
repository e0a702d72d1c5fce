"""Bad input that used to escape as a bare ValueError (issue 11, item 5): each is now an error
of the ingest family (bad input: exit 2) in one line naming the file and the key or field."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from ingest.errors import DataFormatError, IngestError, ManifestError, TraceError
from ingest.sensor_schema import Sensor
from ingest.session import ProtocolData, load_protocol_file, load_session
from ingest.video_sensor import read_video_sensor

LOG = "t_s,T_C\n0.0,23.0\n0.1,23.1\n0.2,23.2\n"
SUPPLY = "t_s.I_A\n0.0.0.0\n"  # a supply logger that separates fields with '.'
FILE_PROTOCOL = {"kind": "current", "unit": "A", "file": "supply.csv", "column": "I_A",
                 "time": {"column": "t_s", "unit": "s"}, "delimiter": "."}  # fmt: skip


def write_session(folder: Path, protocol: dict, sensor: dict | None = None) -> Path:
    (folder / "log.csv").write_text(LOG, encoding="utf-8")
    (folder / "supply.csv").write_text(SUPPLY, encoding="utf-8")
    logger = {"file": "log.csv", "format": "csv", "time": {"column": "t_s", "unit": "s"},
              "channels": {"temperature": {"column": "T_C", "unit": "degC"}}} | (sensor or {})  # fmt: skip
    manifest = {"session": "s1", "device": "sma_wire", "ambient_c": 23.0, "protocol": protocol,
                "sensors": {"logger": logger}}  # fmt: skip
    (folder / "session.yaml").write_text(yaml.safe_dump(manifest), encoding="utf-8")
    return folder


def test_a_protocol_file_delimited_by_the_decimal_mark_names_the_key(tmp_path: Path) -> None:
    with pytest.raises(ManifestError) as caught:
        load_session(write_session(tmp_path, FILE_PROTOCOL))
    assert caught.value.path == str(tmp_path.resolve() / "session.yaml")
    assert caught.value.key == "protocol.delimiter"
    assert "decimal mark of a protocol file" in caught.value.problem
    assert "\n" not in str(caught.value)


def test_a_standalone_protocol_yaml_delimited_by_the_decimal_mark_names_the_key(
    tmp_path: Path,
) -> None:
    write_session(tmp_path, FILE_PROTOCOL)
    path = tmp_path / "pulse.yaml"
    path.write_text(yaml.safe_dump(FILE_PROTOCOL), encoding="utf-8")
    with pytest.raises(ManifestError) as caught:
        load_protocol_file(path)
    assert (caught.value.path, caught.value.key) == (str(path.resolve()), "delimiter")


def test_a_utf16_encoding_on_a_file_without_bom_names_the_file(tmp_path: Path) -> None:
    # the codec's own "stream does not start with BOM" (a UnicodeError) used to escape
    steps = {"kind": "current", "unit": "A", "steps": [[0.0, 0.0], [1.0, 0.5]]}
    folder = write_session(tmp_path, steps, {"encoding": "utf-16"})
    before = (folder / "log.csv").read_bytes()
    with pytest.raises(DataFormatError) as caught:
        load_session(folder)
    assert str(caught.value).startswith(f"{(folder / 'log.csv').resolve()}: ")
    assert "as utf-16" in str(caught.value) and "\n" not in str(caught.value)
    assert (folder / "log.csv").read_bytes() == before  # raw files are never modified


def test_protocol_data_with_the_wrong_unit_names_its_source() -> None:
    source = "/abs/session.yaml: protocol.steps"
    with pytest.raises(TraceError) as caught:
        ProtocolData(
            kind="current",
            unit="mA",
            time=np.array([0.0, 1.0]),
            values=np.array([0.0, 0.5]),
            interpolation="hold",
            source=source,
        )
    assert str(caught.value) == f"{source}: protocol 'current': expected unit 'A', found 'mA'"
    with pytest.raises(TraceError, match=r"^/abs/session.yaml: protocol.steps: protocol kind"):
        ProtocolData(
            kind="heat",
            unit="W",
            time=np.array([0.0]),
            values=np.array([0.0]),
            interpolation="hold",
            source=source,
        )


def test_protocol_data_of_unequal_lengths_names_its_source() -> None:
    source = "/abs/supply.csv: column 'I_A'"
    with pytest.raises(TraceError) as caught:
        ProtocolData(
            kind="current",
            unit="A",
            time=np.array([0.0, 1.0]),
            values=np.array([0.5]),
            interpolation="linear",
            source=source,
        )
    assert str(caught.value) == (
        f"{source}: protocol 'current': expected time and values 1-D of one length > 0, "
        "found shapes (2,) and (1,)"
    )
    assert isinstance(caught.value, IngestError)


def test_a_video_reader_given_another_format_names_the_file(tmp_path: Path) -> None:
    sensor = Sensor.model_validate(
        {
            "file": "log.csv",
            "format": "csv",
            "time": {"column": "t_s", "unit": "s"},
            "channels": {"temperature": {"column": "T_C", "unit": "degC"}},
        }  # fmt: skip
    )
    with pytest.raises(DataFormatError) as caught:
        read_video_sensor("logger", sensor, tmp_path / "log.csv", sha="0" * 64)
    assert str(caught.value) == (
        f"{tmp_path / 'log.csv'}: sensor 'logger' has format 'csv'; expected 'video' to track it"
    )
