"""Every reader on the real files of ../shared/data/external (see its SOURCES.md).

Row counts and spot values were read by hand from the files (``sed -n Np FILE``, ``cat -A``);
each expected value names its line. Files whose licence allows it are read from their copy in
tests/data/external; the tests of the others skip when ../shared is absent.
"""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest
from unit.ingest.external_paths import (
    CDR_TEST,
    HX711,
    INSTRON,
    MUSCLE,
    REACT,
    ROSBAG,
    TDMS,
    THESIS,
    WRONG_ENCODING,
    requires_shared,
)  # fmt: skip

from ingest.csv_file import read_table_columns
from ingest.errors import DataFormatError
from ingest.readers.base import from_table
from ingest.readers.fluke import read_fluke
from ingest.readers.lvm import read_lvm
from ingest.readers.mcap_file import read_mcap
from ingest.readers.mts import read_mts
from ingest.readers.tdms import read_tdms
from ingest.readers.xlsx import read_xlsx, sheet_names
from ingest.timestamps import check_timestamps

# Values are printed with at most 6 decimals in the files; parsing is exact to float64 rounding.
PARSE_RTOL = 1e-12
# Times rebuilt from integer nanoseconds or a float increment: a few ulps of ~1e2 s.
TIME_ATOL_S = 1e-9


def test_instron_csv_with_units_row_and_quoted_numbers():
    raw = from_table(read_table_columns(INSTRON, ["Time", "Extension", "Load"], units_row=True))
    assert len(raw.lines) == 978  # 980 lines: names, units, 978 rows (wc -l, no final newline)
    assert raw.units == {"Time": "s", "Extension": "mm", "Load": "N"}  # line 2: (s),(mm),(N)
    assert raw.columns["Load"][0] == pytest.approx(0.22508, rel=PARSE_RTOL)  # line 3
    assert raw.columns["Time"][-1] == pytest.approx(540.457, rel=PARSE_RTOL)  # line 980
    assert raw.columns["Load"][-1] == pytest.approx(-1.79504, rel=PARSE_RTOL)


def test_mts_export_start_time_missing_tokens_and_units():
    columns = ["Time (s)", "Load (N)", "_COM1 (C)", "FlexureStrain (mm/mm)"]
    raw = read_mts(REACT / "mts_3cycle.txt", columns)
    assert raw.start == dt.time(9, 32, 3)  # line 1: "MTS Start (HH:MM:SS) 09:32:03
    assert len(raw.lines) == 2882 and raw.lines[0] == 8 and raw.lines[-1] == 2889
    assert raw.columns["Load (N)"][0] == pytest.approx(-1.761, rel=PARSE_RTOL)  # line 8
    assert raw.columns["Time (s)"][-1] == pytest.approx(15780.7, rel=PARSE_RTOL)  # line 2889
    assert np.all(np.isnan(raw.columns["FlexureStrain (mm/mm)"]))  # every row holds ****
    assert raw.units["_COM1 (C)"] == "C" and raw.units["Load (N)"] == "N"


def test_mts_export_with_whole_lines_quoted_has_duplicated_times():
    raw = read_mts(REACT / "isobaric_7cycle.txt", ["Time (h)", "Load (N)", "Crosshead (in)"])
    assert len(raw.lines) == 1176 and raw.lines[0] == 7  # data on lines 7..1182
    assert raw.columns["Load (N)"][-1] == pytest.approx(1095.010, rel=PARSE_RTOL)  # line 1182
    assert raw.units == {"Time (h)": "h", "Load (N)": "N", "Crosshead (in)": "in"}
    report = check_timestamps(raw.columns["Time (h)"] * 3600.0)
    assert report.duplicates[:2] == (1, 2)  # lines 7-9 all read 0.001 h
    assert not report.ok


def test_flukeview_log_records_and_clock():
    raw = read_fluke(REACT / "fluke_3cycle.csv")
    assert len(raw.lines) == 499  # "Total readings" 499 in the preamble
    assert raw.start == dt.datetime(2019, 1, 23, 9, 27, 54)
    assert raw.units["Sample"] == "°C"
    assert raw.columns["Sample"][:2] == pytest.approx([99.1, 95.1], rel=PARSE_RTOL)
    # record 2 starts 9:32:04.7, record 499 at 13:54:31.8 (4 h 26 min 37.8 s after 9:27:54.0)
    assert raw.columns["Start Time"][1] == pytest.approx(250.7, abs=TIME_ATOL_S)
    assert raw.columns["Start Time"][-1] == pytest.approx(15997.8, abs=TIME_ATOL_S)


@requires_shared(THESIS)
def test_lvm_with_header_uses_its_decimal_comma_and_units():
    raw = read_lvm(THESIS / "test.lvm", ["Measurement (Gleichspannung)", "Temperature_1"])
    assert raw.meta["Decimal_Separator"] == "," and raw.meta["Date"] == "2015/06/05"
    assert len(raw.lines) == 252 and raw.lines[0] == 24 and raw.lines[-1] == 275
    measured = raw.columns["Measurement (Gleichspannung)"]
    assert measured[0] == pytest.approx(12.806113, rel=PARSE_RTOL)  # line 24: 12,806113
    assert np.isnan(measured[1])  # line 25 leaves the cell empty
    # LabVIEW's default label, even on a temperature: informational, not checked
    assert raw.meta["Y_Unit_Label"]["Temperature_1"] == "Volts" and not raw.units


@requires_shared(THESIS)
def test_lvm_without_header_decimal_comma():
    raw = read_lvm(THESIS / "test2.lvm", ["2"], decimal=",")
    assert len(raw.lines) == 718
    assert raw.columns["2"][0] == pytest.approx(4.482024, rel=PARSE_RTOL)  # line 1
    assert raw.columns["2"][-1] == pytest.approx(-0.003006, rel=PARSE_RTOL)  # line 718


@requires_shared(THESIS)
def test_lvm_data_only_with_cr_line_endings_and_trailing_tabs():
    cr_only = read_lvm(THESIS / "hyd_stp_1.txt", ["2", "3", "4"])
    assert len(cr_only.lines) == 3832
    assert cr_only.columns["3"][0] == pytest.approx(24.477558, rel=PARSE_RTOL)
    assert cr_only.columns["4"][-1] == pytest.approx(34.189775, rel=PARSE_RTOL)
    trailing = read_lvm(THESIS / "hyd_stp_3.txt", ["2"])  # each row ends with a tab
    assert len(trailing.lines) == 2552
    assert trailing.columns["2"][0] == pytest.approx(1.25417, rel=PARSE_RTOL)
    assert trailing.columns["2"][-1] == pytest.approx(0.155016, rel=PARSE_RTOL)


@requires_shared(THESIS)
def test_lvm_column_position_outside_the_file():
    with pytest.raises(DataFormatError, match=r"field '7': expected a column position 1\.\.4"):
        read_lvm(THESIS / "ele_stp_1.txt", ["7"])


@requires_shared(MUSCLE)
def test_workbook_one_test_per_sheet_with_unnamed_column():
    path = MUSCLE / "artificial_muscle_electric" / "Period_21.xlsx"
    assert sheet_names(path)[:2] == ["69%, -25%", "69%, 0%"] and len(sheet_names(path)) == 9
    raw = read_xlsx(path, ["Time (s)", "Load (N)", "Strain (%)", "I"], sheet="69%, -25%",
                    header_rows=4)  # fmt: skip
    assert len(raw.lines) == 1025 and raw.lines[0] == 7 and raw.lines[-1] == 1031
    assert raw.columns["Load (N)"][0] == pytest.approx(37.696, rel=PARSE_RTOL)  # row 7
    assert raw.columns["I"][0] == 2.08 and raw.columns["I"][-1] == 0.0  # heating input, col I
    assert raw.units["Strain (%)"] == "%"


@requires_shared(MUSCLE)
def test_workbook_row_count_of_constant_load_test():
    path = MUSCLE / "artificial_muscle" / "pseudoelastic_40C.xlsx"
    raw = read_xlsx(path, ["Time (s)", "Temperature"], header_rows=4)
    assert len(raw.lines) == 2087  # SOURCES.md: 2 087 rows
    assert raw.columns["Time (s)"][0] == 2.0 and raw.columns["Temperature"][0] == 40.0


@requires_shared(TDMS)
def test_tdms_daqmx_raw_data_is_scaled_linearly():
    column = "Layer Data/First  Channel"
    raw = read_tdms(TDMS / "raw1.tdms", [column])
    slope = 0.0003051850947599719  # NI_Scale[1]_Linear_Slope of the channel, intercept 0
    counts = np.array([-603, 485, -803])  # the first raw int16 samples of the channel
    np.testing.assert_allclose(raw.columns[column][:3], counts * slope, rtol=PARSE_RTOL)
    assert raw.columns[column].size == 2000 and raw.units[column] == "Volts"
    assert raw.times[column][1] == pytest.approx(2e-5, rel=PARSE_RTOL)  # wf_increment
    assert raw.start == dt.datetime(2016, 12, 15, 22, 35, 21)


@requires_shared(TDMS)
def test_tdms_waveform_start_time_and_labview_zero_time():
    stamped = read_tdms(TDMS / "raw_timestamps.tdms", ["Untitled/Untitled"])
    assert stamped.start == dt.datetime(2024, 1, 24, 1, 48, 43, 68614)
    assert stamped.times["Untitled/Untitled"][-1] == pytest.approx(0.127, abs=TIME_ATOL_S)
    relative = read_tdms(TDMS / "big_endian.tdms", ["Measured Data/Phase sweep"])
    assert relative.start is None  # wf_start_time is 1904-01-01: LabVIEW's "relative"
    assert relative.columns["Measured Data/Phase sweep"].size == 3500


@requires_shared(TDMS)
def test_tdms_unknown_channel_lists_the_group():
    with pytest.raises(DataFormatError, match="group 'Layer Data' has no such channel"):
        read_tdms(TDMS / "raw1.tdms", ["Layer Data/Nope"])


def test_mcap_ros2_cdr_fields_and_log_times():
    raw = read_mcap(CDR_TEST, ["/test_topic:int32_value", "/array_topic:float64_values_default[0]"])
    assert raw.columns["/test_topic:int32_value"].tolist() == [123.0, 123.0, 123.0]
    assert raw.columns["/array_topic:float64_values_default[0]"].tolist() == [3.1415] * 4
    # log times 1586406456763032325 and 1586406456812989925 ns (mcap cat of the file)
    assert raw.times["/test_topic:int32_value"][1] == pytest.approx(0.0499576, abs=TIME_ATOL_S)
    assert raw.start == dt.datetime(2020, 4, 9, 4, 27, 36, 763032, tzinfo=dt.UTC)


def test_mcap_zstd_chunked_go_writer():
    path = ROSBAG / "rosbag2_py" / "test" / "resources" / "mcap" / "convert_a" / "rewriter_a_0.mcap"
    raw = read_mcap(path, ["b_basictypes:int32_value"])
    assert raw.columns["b_basictypes:int32_value"].size == 50  # metadata.yaml: 50 messages


def test_mcap_wrong_message_encoding_is_refused():
    path = WRONG_ENCODING
    with pytest.raises(DataFormatError) as caught:
        read_mcap(path, ["/test_topic:int32_value"])
    message = str(caught.value)
    assert "message encoding 'wrong_format'" in message and "expected one of: json, cdr" in message
    assert message.startswith(str(path)) and "\n" not in message


def test_mcap_string_field_is_not_numeric():
    path = ROSBAG / "rosbag2_py" / "test" / "resources" / "mcap" / "talker" / "talker.mcap"
    with pytest.raises(DataFormatError, match="expected a numeric field, found str"):
        read_mcap(path, ["/topic:data"])


@requires_shared(MUSCLE)
def test_workbook_time_stamps_repeat_and_restart():
    # MTS rounds time to 0.1 s: rows 651/652 both read 66.9 s, 693/694 71.0 s, 877/878 89.8 s.
    period = read_xlsx(MUSCLE / "artificial_muscle_electric" / "Period_21.xlsx", ["Time (s)"],
                       sheet="69%, -25%", header_rows=4)  # fmt: skip
    report = check_timestamps(period.columns["Time (s)"])
    assert period.lines[list(report.duplicates)].tolist() == [652, 694, 878]
    # the constant-load sheet restarts its clock twice: 1551 s -> 2 s (row 1555), 428 s -> 2 s
    load = read_xlsx(MUSCLE / "artificial_muscle" / "pseudoelastic_40C.xlsx", ["Time (s)"],
                     header_rows=4)  # fmt: skip
    restarts = check_timestamps(load.columns["Time (s)"]).backwards
    assert load.lines[list(restarts)].tolist() == [1555, 1981]


def test_headerless_hx711_counts_by_position():
    path = HX711 / "LoadCellCalibrationData.txt"
    table = read_table_columns(path, ["position 1", "position 11"], names_row=False)
    assert len(table) == 1324 and table.lines[0] == 1  # SOURCES.md: 1 324 rows, no header
    assert table["position 11"][0] == 5864.0 and table["position 1"][0] == 23682.0  # line 1
    assert table["position 11"][-1] == 5807.0  # line 1324: 155981,...,5807,12533,...


@requires_shared(THESIS)
def test_lvm_without_header_by_position_equals_its_number():
    by_number = read_lvm(THESIS / "ele_stp_1.txt", ["3"])
    by_position = read_lvm(THESIS / "ele_stp_1.txt", ["position 3"])
    np.testing.assert_array_equal(by_number.columns["3"], by_position.columns["position 3"])
    assert by_position.columns["position 3"][0] == pytest.approx(25.446208, rel=PARSE_RTOL)


@requires_shared(MUSCLE)
def test_workbook_units_row_skip_rows_and_position():
    path = MUSCLE / "artificial_muscle_electric" / "Period_21.xlsx"
    raw = read_xlsx(path, ["Time (s)", "position 9"], sheet="69%, 0%", header_rows=4, skip_rows=1)
    assert raw.lines[0] == 7 and len(raw.lines) == 1026  # F6 (the area alone) is skipped
    assert raw.columns["position 9"][0] == 0.0 and raw.units == {"Time (s)": "s"}  # I7


@requires_shared(TDMS)
def test_tdms_group_name_with_slashes_by_text_and_by_pair():
    group = "07/09/2012 06:58:23 PM - Digital Input - All Data"
    text = f"{group}/Dev1_port3_line7 - line 0"
    by_text = read_tdms(TDMS / "Digital_Input.tdms", [text])
    by_pair = read_tdms(TDMS / "Digital_Input.tdms", ["key"],
                        channels={"key": (group, "Dev1_port3_line7 - line 0")})  # fmt: skip
    np.testing.assert_array_equal(by_text.columns[text], by_pair.columns["key"])
    assert by_pair.columns["key"].size == 20000
    assert by_pair.times["key"][1] == pytest.approx(0.0005, rel=PARSE_RTOL)  # wf_increment


@requires_shared(THESIS)
def test_lvm_with_header_by_position_counts_x_value_as_the_first():
    raw = read_lvm(THESIS / "test.lvm", ["position 2"])  # line 23: X_Value, Measurement (...)
    assert len(raw.lines) == 252
    assert raw.columns["position 2"][0] == pytest.approx(12.806113, rel=PARSE_RTOL)  # line 24
