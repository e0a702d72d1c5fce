"""load_session over every format, conversions declared in the manifest, sync and inputs.

Real files are named by absolute path in manifests written to tmp_path (the raw files are only
read; the tests of the unlicensed ones skip when ../shared is absent).
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from unit.ingest.external_paths import CDR_TEST, MUSCLE, REACT, TDMS, THESIS, requires_shared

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
def test_xlsx_sheet_with_a_repeated_time_stamp_names_the_row(tmp_path):
    # MTS rounds time to 0.1 s: Excel rows 651 and 652 of this sheet both read 66.9 s.
    with pytest.raises(DataFormatError) as caught:
        load_session(write(tmp_path, {"mts": xlsx_sensor("69%, -25%")}))
    assert str(caught.value).endswith(
        "line 652: field 'Time (s)': time must be strictly increasing; found 66.9 s after 66.9 s "
        "(line 651); the time stamp repeats: if the file rounds time more coarsely than it "
        "samples, give time: {rate_hz: ...} instead"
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
