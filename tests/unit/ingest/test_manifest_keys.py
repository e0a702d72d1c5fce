"""The manifest keys for lab files as they come: ``position``, ``rows``, ``duplicates``, a time
``resolution``, the session ``window``, xlsx ``units_row``/``skip_rows`` and TDMS
``{group, channel}``; on the fixtures of tests/data/manifest_keys (see its README.md).

Expected values were worked out by hand from those small files; each names its row.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from ingest.errors import DataFormatError, ManifestError
from ingest.inspect_report import inspect_report
from ingest.session import load_session
from ingest.timestamps import spread_rounded

DATA = Path(__file__).resolve().parents[2] / "data" / "manifest_keys"
# Sums and products of short decimals in float64: a few ulps.
RTOL = 1e-12
STEPS = {"kind": "current", "unit": "A", "steps": [[0.0, 0.0], [1.0, 0.5]]}


def session_of(tmp_path: Path, sensors: dict, **top) -> Path:
    """A session folder in tmp_path: copies of the fixtures and a manifest with ``sensors``."""
    for path in DATA.iterdir():
        shutil.copy(path, tmp_path / path.name)
    manifest = {"session": "s1", "device": "sma_wire", "ambient_c": 23.0, "protocol": STEPS,
                "sensors": sensors, **top}  # fmt: skip
    (tmp_path / "session.yaml").write_text(yaml.safe_dump(manifest), encoding="utf-8")
    return tmp_path


def hx711(**keys) -> dict:
    """two_tests.csv, headerless: millis in field 1, the angle [deg] in field 3."""
    return {"file": "two_tests.csv", "format": "csv", "time": {"position": 1, "unit": "ms"},
            "channels": {"angle": {"position": 3, "unit": "deg"}}, **keys}  # fmt: skip


def error_of(tmp_path: Path, sensors: dict, kind: type[Exception] = DataFormatError, **top) -> str:
    with pytest.raises(kind) as caught:
        load_session(session_of(tmp_path, sensors, **top))
    message = str(caught.value)
    assert "\n" not in message
    return message


# --- position: columns of a headerless table -------------------------------------------------


def test_headerless_csv_by_position_with_rows_and_duplicates(tmp_path):
    session = load_session(session_of(tmp_path, {"log": hx711(rows=[1, 5], duplicates="drop")}))
    angle = session.recording["angle"]
    # rows 1..5 are the first test; row 3 repeats row 2 (1100 ms) and is dropped
    np.testing.assert_allclose(angle.time, [1.0, 1.1, 1.2, 1.3], rtol=RTOL)
    np.testing.assert_allclose(
        angle.values, np.deg2rad([359.94, 359.94, 0.06, 0.12]), rtol=RTOL
    )  # field 3 of rows 1, 2, 4, 5
    assert angle.provenance.locator == "position 3"
    assert session.recording.meta["quality"]["angle"]["duplicated rows dropped"] == 1


def test_second_test_is_read_by_its_rows(tmp_path):
    angle = load_session(session_of(tmp_path, {"log": hx711(rows=[6, 7])})).recording["angle"]
    np.testing.assert_allclose(angle.time, [0.2, 0.3], rtol=RTOL)  # rows 6, 7: 200, 300 ms
    np.testing.assert_allclose(angle.values, np.deg2rad([0.18, 0.24]), rtol=RTOL)


def test_position_outside_the_row_names_the_field(tmp_path):
    sensor = hx711(channels={"angle": {"position": 5, "unit": "deg"}})
    message = error_of(tmp_path, {"log": sensor})
    assert message.endswith(
        "two_tests.csv: line 1: field 'position 5': expected a column position 1..3 "
        "(the row has 3 fields)"
    )


def test_a_named_column_and_a_position_in_one_file(tmp_path):
    sensor = {"file": "rounded_hours.csv", "format": "csv",
              "time": {"column": "Time (h)", "unit": "h", "resolution": 0.001},
              "channels": {"force": {"position": 2, "unit": "N"}}}  # fmt: skip
    force = load_session(session_of(tmp_path, {"mts": sensor})).recording["force"]
    assert force.values[0] == 10.0 and force.values[-1] == 13.0  # lines 2 and 8, field 2


# --- rows and duplicates -----------------------------------------------------------------------


def test_an_exact_repeat_suggests_duplicates_drop(tmp_path):
    message = error_of(tmp_path, {"log": hx711()})
    assert message.endswith(
        "line 3: field 'position 1': time must be strictly increasing; found 1.1 s after 1.1 s "
        "(line 2); the row repeats the one before it in every column read: give duplicates: drop"
    )


def test_a_restarting_time_names_the_line_and_suggests_rows(tmp_path):
    message = error_of(tmp_path, {"log": hx711(duplicates="drop")})
    # row 6 reads 200 ms after row 5's 1300 ms; row 3 (a repeat) is dropped, rows keep counting
    assert message.endswith(
        "line 6: field 'position 1': time must be strictly increasing; found 0.2 s after 1.3 s "
        "(line 5); the time goes back at data row 6: if a second test was appended, read one "
        "test at a time with rows: [1, 5] (or rows: [6, 7] for the next)"
    )


def test_rows_past_the_end_of_the_file(tmp_path):
    message = error_of(tmp_path, {"log": hx711(rows=[1, 9])})
    assert message.endswith("sensors.log.rows is [1, 9] but the file has 7 data rows")


def test_duplicates_first_keeps_the_first_row_of_a_repeated_stamp(tmp_path):
    (tmp_path / "event.csv").write_text("t,I\n0.1,2.08\n0.2,2.08\n0.2,0\n0.4,0\n", encoding="utf-8")
    sensor = {"file": "event.csv", "format": "csv", "time": {"column": "t", "unit": "s"},
              "duplicates": "first", "channels": {"current": {"column": "I", "unit": "A"}}}  # fmt: skip
    current = load_session(session_of(tmp_path, {"log": sensor})).recording["current"]
    assert current.time.tolist() == [0.1, 0.2, 0.4] and current.values.tolist() == [2.08, 2.08, 0]
    sensor["duplicates"] = "drop"  # the rows at 0.2 s differ in I: not a repeat
    message = error_of(tmp_path, {"log": sensor})
    assert "the time stamp repeats with other values in field 'I'" in message
    assert "give duplicates: first" in message


def test_inspect_counts_the_dropped_rows(tmp_path):
    report = inspect_report(session_of(tmp_path, {"log": hx711(rows=[1, 5], duplicates="drop")}))
    line = next(ln for ln in report.splitlines() if ln.startswith("angle"))
    assert line.endswith(", 1 duplicated rows dropped")


# --- time rounded to a coarse step: resolution -------------------------------------------------


def rounded(**time) -> dict:
    return {"file": "rounded_hours.csv", "format": "csv",
            "time": {"column": "Time (h)", "unit": "h", **time},
            "channels": {"force": {"column": "Load (N)", "unit": "N"}}}  # fmt: skip


def test_rounded_time_is_spread_over_each_step(tmp_path):
    force = load_session(session_of(tmp_path, {"mts": rounded(resolution=0.001)})).recording
    # 0.001 h = 3.6 s. 0.000 alone: 0 s; 0.001 x3: 3.6 + 3.6 * (-1/3, 0, 1/3); 0.002: 7.2 s;
    # 0.003 x2: 10.8 + 3.6 * (-1/4, 1/4)
    expected = [0.0, 2.4, 3.6, 4.8, 7.2, 9.9, 11.7]
    np.testing.assert_allclose(force["force"].time, expected, rtol=RTOL)


def test_a_repeated_stamp_with_other_values_suggests_resolution(tmp_path):
    message = error_of(tmp_path, {"mts": rounded()})
    assert (
        "line 4: field 'Time (h)': time must be strictly increasing; found 3.6 s after 3.6 s"
        in (message)
    )
    assert "cannot be recovered: give time: {..., resolution: STEP}" in message
    assert "(its smallest step is 0.001)" in message
    assert "rate_hz" not in message  # a constant rate is wrong for irregular sampling


def test_stamps_off_the_resolution_grid_are_refused(tmp_path):
    message = error_of(tmp_path, {"mts": rounded(resolution=0.002)})
    assert message.endswith(
        "line 3: field 'Time (h)': time stamp 0.001 is not a multiple of the resolution 0.002 "
        "(sensors.mts.time.resolution)"
    )


def test_spread_times_stay_in_the_rounding_step_of_the_true_time(rng):
    step = 0.1
    true = np.cumsum(rng.uniform(0.001, 0.12, size=2000))  # irregular, often several per step
    spread = spread_rounded(np.round(true / step) * step, step)
    assert np.all(np.diff(spread) > 0)
    # the true and the spread time lie in the same step: never a full step apart
    assert np.max(np.abs(spread - true)) < step


# --- the session window ------------------------------------------------------------------------


def test_window_crops_every_channel_after_sync_and_keeps_the_protocol(tmp_path):
    sensors = {"log": hx711(rows=[1, 5], duplicates="drop"), "mts": rounded(resolution=0.001)}
    session = load_session(session_of(tmp_path, sensors, sync={"log": 2.0}, window=[3.15, 7.2]))
    rec = session.recording
    # log: 1.0..1.3 s + 2 s sync = 3.0..3.3 s, of which 3.2 and 3.3 are inside
    np.testing.assert_allclose(rec["angle"].time, [3.2, 3.3], rtol=RTOL)
    np.testing.assert_allclose(rec["force"].time, [3.6, 4.8, 7.2], rtol=RTOL)  # t_end included
    assert session.protocol.time.tolist() == [0.0, 1.0]  # the protocol is not shifted or cut
    assert rec.meta["window_s"] == [3.15, 7.2]


def test_window_that_leaves_a_channel_empty(tmp_path):
    sensors = {"log": hx711(rows=[1, 2])}
    message = error_of(tmp_path, sensors, ManifestError, window=[5.0, 6.0])
    assert message.endswith(
        "session.yaml: window: [5, 6] s keeps 0 samples of channel 'angle', whose time runs "
        "1..1.1 s after sync; expected at least 2"
    )


# --- xlsx: units row and rows between the header and the data ---------------------------------


def workbook(**keys) -> dict:
    return {"file": "units_and_area.xlsx", "format": "xlsx", "header_rows": 2,
            "time": {"column": "Time", "unit": "s"},
            "channels": {"force": {"column": "Load", "unit": "kN"},
                         "current": {"position": "I", "unit": "A"}}, **keys}  # fmt: skip


def test_xlsx_units_row_and_skip_rows(tmp_path):
    rec = load_session(session_of(tmp_path, {"wb": workbook(units_row=True, skip_rows=1)}))
    force = rec.recording["force"]
    np.testing.assert_allclose(force.values, [30.5, 32.0, 33.5], rtol=RTOL)  # B6, B7, B9 in kN
    assert rec.recording["current"].values.tolist() == [2.08, 2.08, 0.0]  # I6, I7, I9


def test_xlsx_units_row_must_agree_with_the_manifest(tmp_path):
    sensor = workbook(units_row=True, skip_rows=1)
    sensor["channels"]["force"]["unit"] = "N"
    message = error_of(tmp_path, {"wb": sensor})
    assert message.endswith(
        "field 'Load': the file gives unit 'kN' but sensors.wb.channels.force.unit is 'N'; "
        "expected them to agree"
    )


def test_xlsx_area_row_without_skip_rows_names_its_row(tmp_path):
    message = error_of(tmp_path, {"wb": workbook(units_row=True)})
    assert "line 5: field 'Time': time is missing or not finite; expected a number; if" in message
    assert message.endswith("read it with units_row: true, or skip it with skip_rows: N")


def test_xlsx_position_by_letter_and_by_number_agree(tmp_path):
    by_number = workbook(units_row=True, skip_rows=1)
    by_number["channels"]["current"]["position"] = 9
    rec = load_session(session_of(tmp_path, {"wb": by_number})).recording
    assert rec["current"].values.tolist() == [2.08, 2.08, 0.0]


# --- TDMS groups whose name holds '/' ---------------------------------------------------------

GROUP = "07/09/2012 06:58:23 PM - Digital Input - All Data"
CHANNEL = "Dev1_port3_line7 - line 0"


@pytest.mark.parametrize(
    "column", [f"{GROUP}/{CHANNEL}", {"group": GROUP, "channel": CHANNEL}], ids=["text", "pair"]
)
def test_tdms_group_with_slashes(tmp_path, column):
    sensor = {"file": "slash_group.tdms", "format": "tdms",
              "channels": {"command": {"column": column, "unit": "1"}}}  # fmt: skip
    command = load_session(session_of(tmp_path, {"daq": sensor})).recording["command"]
    assert command.values.tolist() == [0, 1, 1, 0, 1]
    assert command.time[-1] == pytest.approx(4 * 0.0005, rel=RTOL)  # wf_increment


def test_tdms_text_that_two_channels_fit_asks_for_the_pair(tmp_path):
    from nptdms import ChannelObject, TdmsWriter

    path = tmp_path / "two.tdms"
    props = {"wf_increment": 0.1}
    with TdmsWriter(path) as writer:
        writer.write_segment([ChannelObject("a", "b/c", np.zeros(3), properties=props),
                              ChannelObject("a/b", "c", np.ones(3), properties=props)])  # fmt: skip
    sensor = {"file": "two.tdms", "format": "tdms",
              "channels": {"command": {"column": "a/b/c", "unit": "1"}}}  # fmt: skip
    message = error_of(tmp_path, {"daq": sensor})
    assert message.endswith(
        "field 'a/b/c': names more than one channel; give column: {group: 'a', channel: 'b/c'} "
        "or {group: 'a/b', channel: 'c'}"
    )
    sensor["channels"]["command"]["column"] = {"group": "a/b", "channel": "c"}
    (tmp_path / "session.yaml").unlink()
    values = load_session(session_of(tmp_path, {"daq": sensor})).recording["command"].values
    assert values.tolist() == [1.0, 1.0, 1.0]


def test_window_leaves_a_recorded_input_whole(tmp_path):
    sensor = rounded(resolution=0.001)
    sensor["channels"] = {"temperature": {"column": "Load (N)", "unit": "degC"}}  # any numbers
    protocol = {"inputs": {"temperature": {"channel": "temperature"},
                           "stress": {"kind": "stress", "unit": "MPa", "steps": [[0, 100.0]]}}}  # fmt: skip
    folder = session_of(tmp_path, {"mts": sensor}, window=[3.0, 8.0])
    manifest = yaml.safe_load((folder / "session.yaml").read_text(encoding="utf-8"))
    (folder / "session.yaml").write_text(yaml.safe_dump({**manifest, "protocol": protocol}))
    session = load_session(folder)
    assert session.recording["temperature"].time.size == 3  # 3.6, 4.8, 7.2 s
    assert session.inputs_protocols["temperature"].time.size == 7  # every row of the file


def test_xlsx_headerless_when_every_column_is_a_position(tmp_path):
    sensor = {"file": "units_and_area.xlsx", "format": "xlsx", "header_rows": 4, "skip_rows": 1,
              "time": {"position": "A", "unit": "s"},
              "channels": {"force": {"position": 2, "unit": "kN"}}}  # fmt: skip
    force = load_session(session_of(tmp_path, {"wb": sensor})).recording["force"]
    # rows 1-4 (preamble, blank, names, units) and row 5 (the area) skipped: B6, B7, B9
    np.testing.assert_allclose(force.values, [30.5, 32.0, 33.5], rtol=RTOL)
    np.testing.assert_allclose(force.time, [0.1, 0.2, 0.3], rtol=RTOL)


def test_a_restart_under_resolution_still_suggests_rows(tmp_path):
    (tmp_path / "restart.csv").write_text("t_h,F\n0.001,1\n0.001,2\n0.002,3\n0.001,4\n")
    sensor = {**rounded(resolution=0.001), "file": "restart.csv"}
    sensor["time"]["column"] = "t_h"
    sensor["channels"] = {"force": {"column": "F", "unit": "N"}}
    message = error_of(tmp_path, {"mts": sensor})
    assert "line 5: field 't_h': time must be strictly increasing" in message
    assert message.endswith("rows: [1, 3] (or rows: [4, 4] for the next)")
