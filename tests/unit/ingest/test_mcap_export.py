"""Recording -> MCAP -> Recording is lossless; the file is a plain JSON-channel MCAP."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from mcap.reader import make_reader
from unit.ingest.external_paths import CDR_TEST, REPO

from ingest.errors import DataFormatError
from ingest.mcap_export import (
    ingest_to_mcap,
    read_protocol_mcap,
    read_recording_mcap,
    write_recording_mcap,
)
from ingest.readers.mcap_file import read_mcap
from ingest.recording import Provenance, Recording, Trace
from ingest.session import load_session

PROVENANCE = Provenance("/raw/log.csv", "ab" * 32, "column 'F_V'")


def random_recording(rng) -> Recording:
    time = np.cumsum(rng.uniform(1e-4, 1e-2, 500))  # irregular, arbitrary float64 times
    force = rng.standard_normal(500) * 3.0
    force[17] = np.nan  # a missing sample survives as NaN
    angle = rng.standard_normal(200)
    traces = {
        "force": Trace(channel="force", unit="N", time=time, values=force, provenance=PROVENANCE),
        "angle": Trace(
            channel="angle",
            unit="rad",
            time=time[:200],
            values=angle,
            provenance=PROVENANCE,
            sigma=rng.uniform(0.01, 0.02, 200),
        ),
    }
    meta = {"device": "sma_wire", "ambient_c": 23.0, "geometry": {"wire": {"length_m": 0.1}},
            "inputs": [{"path": "/raw/log.csv", "sha256": "ab" * 32}]}  # fmt: skip
    return Recording("run-04", traces, meta)


def assert_same(a: Recording, b: Recording) -> None:
    assert a.session == b.session and dict(a.meta) == dict(b.meta)
    assert set(a.traces) == set(b.traces)
    for name, trace in a.traces.items():
        other = b[name]
        assert (trace.unit, trace.provenance) == (other.unit, other.provenance)
        np.testing.assert_array_equal(trace.time, other.time)  # bit for bit
        np.testing.assert_array_equal(trace.values, other.values)
        if trace.sigma is None:
            assert other.sigma is None
        else:
            np.testing.assert_array_equal(trace.sigma, other.sigma)


def test_round_trip_is_lossless(tmp_path, rng):
    recording = random_recording(rng)
    path = write_recording_mcap(recording, tmp_path / "rec.mcap")
    assert_same(recording, read_recording_mcap(path))
    assert os.listdir(tmp_path) == ["rec.mcap"]  # no temporary file left


def test_session_round_trip(tmp_path):
    session = load_session(REPO / "examples" / "wire-bias-spring")
    path = write_recording_mcap(session.recording, tmp_path / "rec.mcap")
    assert_same(session.recording, read_recording_mcap(path))


def test_file_is_json_channels_with_metadata_for_foxglove(tmp_path, rng):
    recording = random_recording(rng)
    path = write_recording_mcap(recording, tmp_path / "rec.mcap")
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        topics = {c.topic: c for c in summary.channels.values()}
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    assert set(topics) == {"/smacal/force", "/smacal/angle"}
    assert all(c.message_encoding == "json" for c in topics.values())
    schema = summary.schemas[topics["/smacal/force"].schema_id]
    assert schema.encoding == "jsonschema" and "value" in json.loads(schema.data)["properties"]
    assert topics["/smacal/force"].metadata["unit"] == "N"
    assert metadata["smacal.inputs"] == {"/raw/log.csv": "ab" * 32}
    assert summary.statistics.message_count == 700
    # the generic reader (any JSON MCAP) sees the same samples on the log-time axis
    raw = read_mcap(path, ["/smacal/force:value"])
    np.testing.assert_array_equal(raw.columns["/smacal/force:value"], recording["force"].values)


def test_failed_write_leaves_no_file(tmp_path, rng):
    recording = random_recording(rng)
    bad = Recording("run-04", dict(recording.traces), {"geometry": {"bad": object()}})
    with pytest.raises(TypeError, match="not JSON"):
        write_recording_mcap(bad, tmp_path / "rec.mcap")
    assert os.listdir(tmp_path) == []


def test_foreign_mcap_is_not_a_recording():
    with pytest.raises(DataFormatError, match="MCAP profile is 'ros2'; expected 'smacal'"):
        read_recording_mcap(CDR_TEST)


def test_truncated_mcap_is_one_line_error(tmp_path, rng):
    path = write_recording_mcap(random_recording(rng), tmp_path / "rec.mcap")
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[:400])
    with pytest.raises(DataFormatError) as caught:
        read_recording_mcap(cut)
    assert str(caught.value).startswith(f"{cut}: not a readable MCAP file")
    assert "\n" not in str(caught.value)


def test_ingest_to_mcap_writes_the_session_recording(tmp_path):
    out = ingest_to_mcap(REPO / "examples" / "wire-blocked", tmp_path / "rec.mcap")
    assert_same(load_session(REPO / "examples" / "wire-blocked").recording,
                read_recording_mcap(out))  # fmt: skip


def test_protocol_is_a_channel_read_back_by_both_readers(tmp_path):
    example = REPO / "examples" / "wire-bias-spring"
    out = ingest_to_mcap(example, tmp_path / "rec.mcap")
    # session.yaml: protocol steps [[0, 0], [1, 0.68], [9, 0], [17, 0.68], [21, 0]] (A, held)
    steps_s, steps_a = [0.0, 1.0, 9.0, 17.0, 21.0], [0.0, 0.68, 0.0, 0.68, 0.0]
    protocol = read_protocol_mcap(out)
    assert set(protocol) == {"current"}
    current = protocol["current"]
    assert (current.kind, current.unit, current.interpolation) == ("current", "A", "hold")
    assert current.source.endswith("session.yaml: protocol.steps")
    np.testing.assert_array_equal(current.time, steps_s)
    np.testing.assert_array_equal(current.values, steps_a)
    assert_same(load_session(example).recording, read_recording_mcap(out))  # not a Trace
    # the project's generic MCAP reader (any JSON MCAP) sees the steps on the log-time axis
    raw = read_mcap(out, ["/smacal/protocol/current:value"])
    np.testing.assert_array_equal(raw.columns["/smacal/protocol/current:value"], steps_a)
    np.testing.assert_array_equal(raw.times["/smacal/protocol/current:value"], steps_s)
    # and the mcap library: one schema per message kind, documented, every channel using one
    with open(out, "rb") as stream:
        summary = make_reader(stream).get_summary()
    schemas = {s.name: json.loads(s.data) for s in summary.schemas.values()}
    assert sorted(schemas) == ["smacal.ProtocolPoint", "smacal.Sample"]
    assert schemas["smacal.Sample"]["required"] == ["t", "value"]
    assert "sigma" in schemas["smacal.Sample"]["properties"]
    used = {c.schema_id for c in summary.channels.values()}
    assert used == set(summary.schemas)  # no schema registered and left unused
    topic = next(c for c in summary.channels.values() if c.topic == "/smacal/protocol/current")
    assert summary.schemas[topic.schema_id].name == "smacal.ProtocolPoint"
    assert topic.metadata["unit"] == "A" and topic.metadata["interpolation"] == "hold"
    assert summary.statistics.channel_message_counts[topic.id] == len(steps_s)


def test_one_sample_schema_serves_traces_with_and_without_sigma(tmp_path, rng):
    path = write_recording_mcap(random_recording(rng), tmp_path / "rec.mcap")
    with open(path, "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert [s.name for s in summary.schemas.values()] == ["smacal.Sample"]
    assert read_protocol_mcap(path) == {}
