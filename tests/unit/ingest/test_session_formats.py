"""load_session over every format, conversions declared in the manifest, sync and inputs.

Real files are named by absolute path in manifests written to tmp_path (the raw files are only
read; the tests of the unlicensed ones skip when ../shared is absent).
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from smacal_testing import external
from unit.ingest.external_paths import (
    CDR_TEST,
    MUSCLE,
    REACT,
    TDMS,
    THESIS,
    requires_shared,
)

from ingest.errors import DataFormatError, ManifestError
from ingest.session import load_protocol_inputs, load_session

# Products of short decimals in float64: a few ulps.
RTOL = 1e-12
# Auto sync on a 0.01 s sampled trace: parabolic refinement lands well inside one sample.
AUTO_SYNC_ATOL_S = 0.005

STEPS = {"kind": "current", "unit": "A", "steps": [[0.0, 0.0], [1.0, 0.5], [3.0, 0.0]]}


def write(tmp_path, sensors, protocol=None, sync=None, files=None):
    manifest = {"session": "s1", "device": "sma_wire", "ambient_c": 23.0,
                "protocol": protocol or STEPS, "sensors": sensors}  # fmt: skip
    if sync is not None:
        manifest["sync"] = sync
    for name, text in (files or {}).items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    (tmp_path / "session.yaml").write_text(yaml.safe_dump(manifest), encoding="utf-8")
    return tmp_path


def mts_sensor(**channel):
    return {"file": str(REACT / "mts_3cycle.txt"), "format": "mts",
            "time": {"column": "Time (s)", "unit": "s"},
            "channels": {"force": {"column": "Load (N)", "unit": channel.get("unit", "N")},
                         "temperature": {"column": "_COM1 (C)", "unit": "degC"}}}  # fmt: skip


FLUKE = {"file": str(REACT / "fluke_3cycle.csv"), "format": "fluke",
         "time": {"column": "Start Time", "unit": "s"},
         "channels": {"ambient_temperature": {"column": "Sample", "unit": "degC"}}}  # fmt: skip


def test_two_loggers_aligned_by_their_start_times(tmp_path):
    folder = write(tmp_path, {"mts": mts_sensor(), "fluke": FLUKE},
                   sync={"mts": "start_time", "fluke": "start_time"})  # fmt: skip
    session = load_session(folder)
    rec = session.recording
    # MTS starts 09:32:03, Fluke 09:27:54: the MTS time axis moves by 249 s; first row 0.4 s
    assert rec["force"].time[0] == pytest.approx(249.4, rel=RTOL)
    assert rec["ambient_temperature"].time[0] == 0.0
    assert rec.meta["sync_s"] == {"mts": 249.0, "fluke": 0.0}
    assert rec["force"].values[0] == pytest.approx(-1.761, rel=RTOL)
    assert rec["force"].provenance.locator == "column 'Load (N)'"


def test_unit_stated_by_the_file_must_agree_with_the_manifest(tmp_path):
    folder = write(tmp_path, {"mts": mts_sensor(unit="kN")})
    with pytest.raises(DataFormatError) as caught:
        load_session(folder)
    assert str(caught.value) == (
        f"{REACT / 'mts_3cycle.txt'}: field 'Load (N)': the file gives unit 'N' but "
        "sensors.mts.channels.force.unit is 'kN'; expected them to agree"
    )


@requires_shared(THESIS)
def test_lvm_at_ten_hertz(tmp_path):
    sensor = {"file": str(THESIS / "ele_stp_1.txt"), "format": "lvm", "time": {"rate_hz": 10.0},
              "channels": {"temperature": {"column": "3", "unit": "degC"}}}  # fmt: skip
    trace = load_session(write(tmp_path, {"wire": sensor})).recording["temperature"]
    assert trace.time.size == 90 and trace.time[-1] == pytest.approx(8.9, rel=RTOL)
    assert trace.values[0] == pytest.approx(25.446208, rel=RTOL)  # line 1, column 3


def xlsx_sensor(sheet):
    return {"file": str(MUSCLE / "artificial_muscle_electric" / "Period_21.xlsx"),
            "format": "xlsx", "sheet": sheet, "header_rows": 4,
            "time": {"column": "Time (s)", "unit": "s"},
            "channels": {"strain": {"column": "Strain (%)", "unit": "%"},
                         "current": {"column": "I", "unit": "A"}}}  # fmt: skip


@requires_shared(MUSCLE)
def test_xlsx_sheet_with_a_repeated_row_names_the_row_and_the_key(tmp_path):
    # Excel rows 651 and 652 of this sheet are the same row twice (66.9 s, every cell equal).
    with pytest.raises(DataFormatError) as caught:
        load_session(write(tmp_path, {"mts": xlsx_sensor("69%, -25%")}))
    assert str(caught.value).endswith(
        "line 652: field 'Time (s)': time must be strictly increasing; found 66.9 s after 66.9 s "
        "(line 651); the row repeats the one before it in every column read: give "
        "duplicates: drop"
    )


def test_xlsx_workbook_written_here_round_trips(tmp_path):
    import pandas as pd

    frame = pd.DataFrame({"Time (s)": [0.1, 0.2, 0.3], "Strain (%)": [1.0, 1.5, 2.0],
                          "I": [0.0, 2.08, 2.08]})  # fmt: skip
    with pd.ExcelWriter(tmp_path / "t.xlsx", engine="openpyxl") as writer:
        frame.to_excel(writer, sheet_name="69%, -25%", index=False, startrow=4)
    sensor = {**xlsx_sensor("69%, -25%"), "file": "t.xlsx"}
    rec = load_session(write(tmp_path, {"mts": sensor})).recording
    np.testing.assert_allclose(rec["strain"].values, [0.01, 0.015, 0.02], rtol=RTOL)
    assert rec["current"].values.tolist() == [0.0, 2.08, 2.08]


@requires_shared(TDMS)
def test_tdms_scaled_channel_and_its_own_time(tmp_path):
    sensor = {
        "file": str(TDMS / "raw1.tdms"),
        "format": "tdms",
        "channels": {"voltage": {"column": "Layer Data/First  Channel", "unit": "V"}},
    }
    trace = load_session(write(tmp_path, {"daq": sensor})).recording["voltage"]
    assert trace.time.size == 2000 and trace.time[1] == pytest.approx(2e-5, rel=RTOL)
    assert trace.values[0] == pytest.approx(-603 * 0.0003051850947599719, rel=RTOL)


def test_mcap_topic_field_as_a_channel(tmp_path):
    sensor = {
        "file": str(CDR_TEST),
        "format": "mcap",
        "channels": {"current": {"column": "/test_topic:int32_value", "unit": "mA"}},
    }
    trace = load_session(write(tmp_path, {"bag": sensor})).recording["current"]
    assert trace.values.tolist() == pytest.approx([0.123] * 3, rel=RTOL)


def test_option_of_another_format_is_refused(tmp_path):
    sensor = {**mts_sensor(), "sheet": "Sheet1"}
    with pytest.raises(ManifestError, match=r"sensors\.mts\.sheet: not an option of format 'mts'"):
        load_session(write(tmp_path, {"mts": sensor}))


BRIDGE_CSV = "t_s,bridge_mV,F_V\n0.0,1.0,0.10\n0.1,2.0,0.12\n0.2,3.0,0.11\n0.3,4.0,0.50\n"


def bridge_sensor(**extra):
    return {"file": "g.csv", "format": "csv", "time": {"column": "t_s", "unit": "s"},
            "channels": {"curvature": {"column": "bridge_mV", "unit": "mV", "bridge": {
                "type": "half", "gauge_factor": 2.1, "excitation_v": 5.0, "gain": 100.0,
                "distance_m": 0.005}, **extra}}}  # fmt: skip


def test_half_bridge_to_curvature_by_hand(tmp_path):
    folder = write(tmp_path, {"g": bridge_sensor(sigma=0.5)}, files={"g.csv": BRIDGE_CSV})
    session = load_session(folder)
    # 1 mV / 100 / 5 V = 2e-6; half bridge 2 * 2e-6 / 2.1; / 0.005 m = 3.8095238e-4 1/m per mV
    per_mv = 2 * 2e-6 / 2.1 / 0.005
    np.testing.assert_allclose(session.recording["curvature"].values, per_mv * np.array(
        [1.0, 2.0, 3.0, 4.0]), rtol=RTOL)  # fmt: skip
    assert session.sigmas["curvature"] == pytest.approx(0.5 * per_mv, rel=RTOL)


def test_tare_window_and_known_weight_calibration(tmp_path):
    sensor = {"file": "g.csv", "format": "csv", "time": {"column": "t_s", "unit": "s"},
              "channels": {"force": {"column": "F_V", "unit": "V",
                                     "calibration": [[0.1, 0.0], [0.6, 25.0]],
                                     "tare": {"window": [0.0, 0.25]}}}}  # fmt: skip
    trace = load_session(write(tmp_path, {"g": sensor}, files={"g.csv": BRIDGE_CSV}))
    force = trace.recording["force"].values
    # 50 N/V through (0.1 V, 0 N); tare = median of 0, 1, 0.5 N = 0.5 N
    np.testing.assert_allclose(force, [-0.5, 0.5, 0.0, 19.5], rtol=RTOL, atol=1e-12)


def test_tare_at_the_extreme_of_another_channel(tmp_path):
    text = "t_s,T_C,eps\n0,30,0.040\n1,90,0.030\n2,140,0.012\n3,60,0.035\n"
    sensor = {"file": "iso.csv", "format": "csv", "time": {"column": "t_s", "unit": "s"},
              "channels": {"temperature": {"column": "T_C", "unit": "degC"},
                           "strain": {"column": "eps", "unit": "1",
                                      "tare": {"at": "max", "of": "temperature"}}}}  # fmt: skip
    strain = load_session(write(tmp_path, {"iso": sensor}, files={"iso.csv": text}))
    np.testing.assert_allclose(strain.recording["strain"].values, [0.028, 0.018, 0.0, 0.023],
                               rtol=RTOL, atol=1e-15)  # fmt: skip


def test_multi_input_protocol_with_a_recorded_temperature(tmp_path):
    text = "t_s,T_C,eps\n0,30,0.040\n1,90,0.030\n2,140,0.012\n"
    sensor = {"file": "iso.csv", "format": "csv", "time": {"column": "t_s", "unit": "s"},
              "channels": {"temperature": {"column": "T_C", "unit": "degC"},
                           "strain": {"column": "eps", "unit": "1"}}}  # fmt: skip
    protocol = {
        "inputs": {
            "temperature": {"channel": "temperature"},
            "stress": {"kind": "stress", "unit": "MPa", "steps": [[0, 100.0]]},
        }
    }
    session = load_session(write(tmp_path, {"iso": sensor}, protocol, files={"iso.csv": text}))
    assert session.protocol is None
    assert set(session.inputs_protocols) == {"temperature", "stress"}
    assert session.inputs_protocols["stress"].values.tolist() == [1.0e8]
    recorded = session.inputs_protocols["temperature"]
    assert recorded.values.tolist() == [30.0, 90.0, 140.0] and recorded.interpolation == "linear"


def test_single_protocol_keeps_protocol_and_fills_inputs(tmp_path):
    session = load_session(write(tmp_path, {"g": bridge_sensor()}, files={"g.csv": BRIDGE_CSV}))
    assert session.protocol.kind == "current"
    assert dict(session.inputs_protocols) == {"current": session.protocol}


def test_sync_auto_cross_correlates_the_recorded_current(tmp_path):
    time = np.arange(0.0, 5.0, 0.01)
    delay = 0.37  # the logger started 0.37 s after the supply switched at t = 1 s
    current = np.where((time + delay >= 1.0) & (time + delay < 3.0), 0.5, 0.0)
    text = "t_s,I_A\n" + "".join(f"{t:.2f},{i}\n" for t, i in zip(time, current, strict=True))
    sensor = {
        "file": "i.csv",
        "format": "csv",
        "time": {"column": "t_s", "unit": "s"},
        "channels": {"current": {"column": "I_A", "unit": "A"}},
    }
    session = load_session(write(tmp_path, {"i": sensor}, sync={"i": "auto"},
                                 files={"i.csv": text}))  # fmt: skip
    assert session.recording.meta["sync_s"]["i"] == pytest.approx(delay, abs=AUTO_SYNC_ATOL_S)


def test_standalone_multi_input_protocol_yaml(tmp_path):
    path = tmp_path / "proto.yaml"
    path.write_text(
        yaml.safe_dump(
            {"inputs": {"i1": STEPS, "d": {"kind": "duty", "unit": "%", "steps": [[0, 50.0]]}}}
        ),
        encoding="utf-8",
    )
    inputs = load_protocol_inputs(path)
    assert inputs["d"].values.tolist() == [0.5] and inputs["i1"].kind == "current"


def test_csv_with_a_clock_time_column_in_iso_8859_1(tmp_path):
    text = "Zeit;Temp (°C)\n2026-03-02 10:15:30.25;23,5\n2026-03-02 10:15:31.00;24,0\n"
    (tmp_path / "log.csv").write_bytes(text.encode("iso-8859-1"))
    sensor = {"file": "log.csv", "format": "csv", "delimiter": ";", "decimal": ",",
              "encoding": "iso-8859-1",
              "time": {"column": "Zeit", "unit": "datetime", "format": "%Y-%m-%d %H:%M:%S.%f"},
              "channels": {"temperature": {"column": "Temp (°C)", "unit": "degC"}}}  # fmt: skip
    session = load_session(write(tmp_path, {"log": sensor}, sync={"log": "start_time"}))
    trace = session.recording["temperature"]
    assert trace.time.tolist() == [0.0, 0.75] and trace.values.tolist() == [23.5, 24.0]
    assert session.recording.meta["starts"]["log"] == "2026-03-02T10:15:30.250000"


def test_clock_time_that_does_not_match_its_format_names_the_line(tmp_path):
    text = "t,T\n2026-03-02 10:15:30,23\n02.03.2026 10:15:31,24\n"
    sensor = {"file": "log.csv", "format": "csv",
              "time": {"column": "t", "unit": "datetime", "format": "%Y-%m-%d %H:%M:%S"},
              "channels": {"temperature": {"column": "T", "unit": "degC"}}}  # fmt: skip
    with pytest.raises(DataFormatError, match=r"log\.csv: line 3: field 't': expected a clock "
                       r"time in format '%Y-%m-%d %H:%M:%S', found '02\.03\.2026 10:15:31'$"):  # fmt: skip
        load_session(write(tmp_path, {"log": sensor}, files={"log.csv": text}))


def test_datetime_time_needs_its_format(tmp_path):
    sensor = {
        "file": "log.csv",
        "format": "csv",
        "time": {"column": "t", "unit": "datetime"},
        "channels": {"temperature": {"column": "T", "unit": "degC"}},
    }
    with pytest.raises(ManifestError, match=r"sensors\.log\.time\.format: required key is missing"):
        load_session(write(tmp_path, {"log": sensor}, files={"log.csv": "t,T\n"}))


# --- lab files as they come: position, rows, duplicates, resolution, skip_rows, TDMS pairs ------

ASMADA = external("matthewkuner_ASMADA/Example Test Data.txt")
HX711 = external("mvsivaselvan_CIE324-Swing-Project/calibration/LoadCellCalibrationData.txt")
REACT_CAL = external("maestrolab_SMA-REACT/input/cal_sample_2")
PERIOD_21 = MUSCLE / "artificial_muscle_electric" / "Period_21.xlsx"
DIGITAL = "07/09/2012 06:58:23 PM - Digital Input - All Data"


@requires_shared(ASMADA)
def test_asmada_headerless_tsv_by_position(tmp_path):
    sensor = {"file": str(ASMADA), "format": "tsv", "time": {"rate_hz": 1.0},
              "channels": {"temperature": {"position": 1, "unit": "degC"},
                           "strain": {"position": 2, "unit": "1"}}}  # fmt: skip
    rec = load_session(write(tmp_path, {"asmada": sensor})).recording
    # 26 024 newlines and a last line without one: 26 025 rows (SOURCES.md counts 26 024)
    assert rec["temperature"].values.size == 26025 and rec["strain"].unit == "1"
    assert rec["temperature"].values[0] == 24.18 and rec["strain"].values[0] == 3e-6  # line 1
    assert rec["temperature"].values[-1] == 32.23 and rec["strain"].values[-1] == 0.042646


def test_hx711_log_millis_time_by_position(tmp_path):
    sensor = {"file": str(HX711), "format": "csv", "time": {"position": 1, "unit": "ms"},
              "channels": {"angle": {"position": 8, "unit": "deg"}}}  # fmt: skip
    angle = load_session(write(tmp_path, {"hx711": sensor})).recording["angle"]
    assert angle.values.size == 1324 and angle.unit == "rad"  # SOURCES.md: 1 324 rows
    assert angle.time[0] == pytest.approx(23.682, rel=RTOL)  # line 1: 23682 ms
    assert angle.time[-1] == pytest.approx(155.981, rel=RTOL)  # line 1324: 155981 ms
    assert angle.values[0] == pytest.approx(np.deg2rad(359.94), rel=RTOL)  # line 1, field 8
    assert angle.provenance.locator == "position 8"


@pytest.mark.parametrize("stress_mpa", [7, 50, 100, 200, 300, 400])
def test_sma_react_calibration_curves_by_position(tmp_path, stress_mpa):
    sensor = {"file": str(REACT_CAL / f"{stress_mpa} MPa.txt"), "format": "tsv",
              "time": {"rate_hz": 1.0},
              "channels": {"temperature": {"position": 1, "unit": "degC"},
                           "strain": {"position": 2, "unit": "%"},
                           "stress": {"position": 3, "unit": "MPa"}}}  # fmt: skip
    rec = load_session(write(tmp_path, {"react": sensor})).recording
    assert rec["strain"].values.size == 400  # 400 lines (wc -l), no header
    assert rec["stress"].unit == "Pa" and np.all(rec["stress"].values == stress_mpa * 1e6)
    if stress_mpa == 100:  # line 1 of "100 MPa.txt": 3.0608452e+01  1.5921646e+00  1.0e+02
        assert rec["temperature"].values[0] == pytest.approx(30.608452, rel=1e-8)
        assert rec["strain"].values[0] == pytest.approx(0.015921646223178203, rel=RTOL)


# Each data sheet of Period_21.xlsx: data rows (rows 7.. of the sheet), the rows that repeat the
# row before them, and Load (N) in C7. The repeats were found by scanning each sheet's time
# column for steps <= 0 and comparing the two rows cell by cell (`test_readers_real` names rows
# 652, 694, 878 of the first sheet).
PERIOD_21_SHEETS = {
    "69%, -25%": (1025, 3, 37.696),
    "69%, 0%": (1026, 2, 27.948),
    "69%, 25%": (1024, 2, 32.69),
    "69%, 50%": (1019, 1, 36.33),
    "50%, -25%": (1028, 4, 37.202),
    "50%, 0%": (1027, 3, 35.856),
    "50%, 25%": (1026, 4, 35.836),
    "50%, 50%": (1182, 1, 0.627),
}


def period_sensor(sheet, **keys):
    return {"file": str(PERIOD_21), "format": "xlsx", "sheet": sheet, "header_rows": 4,
            "skip_rows": 1, "duplicates": "drop", "time": {"column": "Time (s)", "unit": "s"},
            "channels": {"force": {"column": "Load (N)", "unit": "N"},
                         "strain": {"column": "Strain (%)", "unit": "%"},
                         "current": {"position": "I", "unit": "A"}}, **keys}  # fmt: skip


@requires_shared(PERIOD_21)
@pytest.mark.parametrize("sheet", list(PERIOD_21_SHEETS))
def test_period_21_every_data_sheet(tmp_path, sheet):
    n_rows, n_repeats, first_load = PERIOD_21_SHEETS[sheet]
    keys = {}
    if sheet == "50%, -25%":
        keys["duplicates"] = "first"  # row 315 repeats 31.3 s while the input I switches to 0
    if sheet == "50%, 50%":
        keys["rows"] = [1, 151]  # the clock restarts at row 158 (data row 152): a second test
        n_rows = 151
    session = load_session(write(tmp_path, {"mts": period_sensor(sheet, **keys)}))
    force = session.recording["force"]
    assert force.values.size == n_rows - n_repeats and force.unit == "N"
    assert force.values[0] == first_load  # C7
    assert session.recording["strain"].unit == "1"
    assert session.recording.meta["quality"]["force"]["duplicated rows dropped"] == n_repeats


@requires_shared(PERIOD_21)
def test_period_21_area_row_needs_skip_rows(tmp_path):
    sensor = period_sensor("69%, 0%")
    del sensor["skip_rows"]
    with pytest.raises(DataFormatError, match=r"line 6: field 'Time \(s\)': time is missing"):
        load_session(write(tmp_path, {"mts": sensor}))  # F6 holds the area 0.125664 alone


@requires_shared(PERIOD_21)
def test_period_21_second_test_suggests_rows(tmp_path):
    with pytest.raises(DataFormatError) as caught:
        load_session(write(tmp_path, {"mts": period_sensor("50%, 50%")}))
    assert str(caught.value).endswith(
        "line 158: field 'Time (s)': time must be strictly increasing; found 0.2 s after 15.1 s "
        "(line 156); the time goes back at data row 152: if a second test was appended, read "
        "one test at a time with rows: [1, 150] (or rows: [152, 1182] for the next)"
    )


ISOBARIC = {"file": str(REACT / "isobaric_7cycle.txt"), "format": "mts",
            "time": {"column": "Time (h)", "unit": "h", "resolution": 0.001},
            "channels": {"force": {"column": "Load (N)", "unit": "N"}}}  # fmt: skip


def test_mts_time_in_hours_rounded_to_a_thousandth_is_spread(tmp_path):
    force = load_session(write(tmp_path, {"mts": ISOBARIC})).recording["force"]
    assert force.values.size == 1176  # lines 7..1182
    # lines 7-10 all read 0.001 h = 3.6 s: four samples spread over 1.8..5.4 s
    np.testing.assert_allclose(force.time[:4], [2.25, 3.15, 4.05, 4.95], rtol=RTOL)
    assert force.values[-1] == pytest.approx(1095.010, rel=RTOL)  # line 1182
    assert np.all(np.diff(force.time) > 0)


def test_mts_rounded_hours_without_resolution_says_what_to_give(tmp_path):
    sensor = {**ISOBARIC, "time": {"column": "Time (h)", "unit": "h"}}
    with pytest.raises(DataFormatError) as caught:
        load_session(write(tmp_path, {"mts": sensor}))
    message = str(caught.value)
    assert (
        "line 8: field 'Time (h)': time must be strictly increasing; found 3.6 s after 3.6 s"
        in (message)
    )
    assert "give time: {..., resolution: STEP}" in message and "smallest step is 0.001" in message


@pytest.mark.parametrize(
    "column", [f"{DIGITAL}/Dev1_port3_line7 - line 0",
               {"group": DIGITAL, "channel": "Dev1_port3_line7 - line 0"}], ids=["text", "pair"],
)  # fmt: skip
@requires_shared(TDMS)
def test_tdms_digital_input_group_with_slashes(tmp_path, column):
    sensor = {"file": str(TDMS / "Digital_Input.tdms"), "format": "tdms",
              "channels": {"command": {"column": column, "unit": "1"}}}  # fmt: skip
    command = load_session(write(tmp_path, {"daq": sensor})).recording["command"]
    assert command.values.size == 20000  # SOURCES.md: 20 000 samples
    # wf_increment 0.0005 s (`calib inspect` of the file); the line toggles every sample
    # (npTDMS' TdmsFile.read(...)[group][channel][:4] of the file)
    assert command.time[-1] == pytest.approx(19999 * 0.0005, rel=RTOL)
    assert command.values[:4].tolist() == [0.0, 1.0, 0.0, 1.0]
