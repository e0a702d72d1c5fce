"""`calib inspect FILE` for every format: the guess, what was found, and the printed
``sensors:`` block, which, pasted into a session.yaml, loads (the round trip)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from nptdms import TdmsFile
from smacal_testing import external, requires_shared
from unit.ingest.external_paths import CDR_TEST, INSTRON, MUSCLE, REACT, TDMS
from unit.ingest.test_graphtec import GL840

from ingest.errors import DataFormatError
from ingest.file_sniffing import sniff_file
from ingest.inspect_report import inspect_report
from ingest.session import load_session

HX711_LOG = external("mvsivaselvan_CIE324-Swing-Project/calibration/LoadCellCalibrationData.txt")  # fmt: skip
ASMADA = external("matthewkuner_ASMADA/Example Test Data.txt")
ENGINE = external("shrouhu_Nitinol_Engine_Experiment_Data/data/58.4.txt")
FLEXINOL = external("maestrolab_calibrating/data/NiTi_flexinol/filtered_data_50MPa.txt")  # fmt: skip
RTOL = 1e-12  # decimals in the file parsed to float64 (and a unit factor): a few ulps
MANIFEST_HEAD = """\
session: pasted
device: sma_wire
ambient_c: 23.0
geometry:
  wire: {diameter_m: 2.54e-4, length_m: 0.1}
  load: {kind: blocked, preload_n: 2.0}
protocol: {kind: current, unit: A, steps: [[0.0, 0.0]]}
"""


def block_of(report: str) -> str:
    """The printed ``sensors:`` block: from its first line to the end of the report."""
    lines = report.splitlines()
    start = lines.index("sensors:")
    return "\n".join(lines[start:]) + "\n"


def pasted(tmp_path, target) -> tuple[str, object]:
    """Inspect ``target``, paste its block under a manifest head, load the session."""
    report = inspect_report(target)
    (tmp_path / "session.yaml").write_text(MANIFEST_HEAD + block_of(report), encoding="utf-8")
    return report, load_session(tmp_path).recording


def test_mts_export_round_trip(tmp_path):
    report, rec = pasted(tmp_path, REACT / "mts_3cycle.txt")
    assert "format mts (an MTS TestSuite header" in report
    assert 'time: {column: "Time (s)", unit: s}' in report
    # line 8 of the file: 0.400,-1.761,-0.003,104.100,-0.132,**** (Time, Load, Extension,
    # _COM1 (C), FlexureStress); FlexureStrain is **** on every row: no values, left out
    assert rec["force"].values[0] == pytest.approx(-1.761, rel=RTOL)
    assert rec["displacement"].values[0] == pytest.approx(-0.003e-3, rel=RTOL)
    assert rec["temperature"].values[0] == pytest.approx(104.1, rel=RTOL)
    assert rec["stress"].values[0] == pytest.approx(-0.132e6, rel=RTOL)
    assert rec["force"].time[0] == pytest.approx(0.4, rel=RTOL)
    assert rec["force"].values.size == 2882  # rows 8..2889
    assert "strain" not in rec.traces and '# column "FlexureStrain (mm/mm)": no values' in report


def test_instron_csv_with_units_row_round_trip(tmp_path):
    report, rec = pasted(tmp_path, INSTRON)
    assert "units_row: true" in report
    row = next(line.split() for line in report.splitlines() if line.startswith("Load "))
    assert row[:3] == ["Load", "N", "978"]
    # line 3: "0.00000","0.00000","0.22508" (Time (s), Extension (mm), Load (N))
    assert rec["force"].values[0] == pytest.approx(0.22508, rel=RTOL)
    assert rec["displacement"].values.size == 978


def test_xlsx_workbook_round_trip(tmp_path):
    book = tmp_path / "book.xlsx"
    rows = [["Test", "Method", None], [None, None, None], ["Time (s)", "Load (N)", None]]
    rows += [[0.1 * i, 2.0 + i, 0.5] for i in range(1, 11)]  # column C has no header
    pd.DataFrame(rows).to_excel(book, header=False, index=False)
    report, rec = pasted(tmp_path, book)
    assert "header_rows: 2" in report and "# CHANNEL: {column: C, unit: UNIT}" in report
    # Excel row 4 (written above): 0.1 s, 3.0 N
    assert rec["force"].time[0] == pytest.approx(0.1, rel=RTOL)
    assert rec["force"].values[0] == 3.0 and rec["force"].values.size == 10


@requires_shared(MUSCLE)
def test_real_workbook_block_keeps_the_first_of_its_repeated_stamps(tmp_path):
    report = inspect_report(MUSCLE / "artificial_muscle_electric" / "Period_21.xlsx")
    assert "header_rows: 4" in report and "sheets: 69%, -25%, 69%, 0%" in report
    assert 'strain: {column: "Strain (%)", unit: "%"}' in report
    assert "# CHANNEL: {column: I, unit: UNIT}  # 0 .. 2.08" in report  # the unnamed input
    assert "duplicates: first  # 3 rows repeat the time stamp before them" in report
    (tmp_path / "session.yaml").write_text(MANIFEST_HEAD + block_of(report), encoding="utf-8")
    # sheet '69%, -25%', Excel rows 651 and 652: both 66.9 s; the block as pasted now loads,
    # keeping one sample at 66.9 s
    time = load_session(tmp_path).recording["force"].time
    assert np.all(np.diff(time) > 0)
    assert np.sum(np.isclose(time, 66.9, rtol=0, atol=1e-9)) == 1


def test_coarse_time_stamps_get_their_resolution_in_the_block(tmp_path):
    report, rec = pasted(tmp_path, REACT / "isobaric_7cycle.txt")
    assert 'time: {column: "Time (h)", unit: h, resolution: 0.001}' in report
    assert "does not increase everywhere" not in report  # it only repeats: the block loads
    # the file's four rows stamped 0.001 h (3.6 s) spread over the stamp's step: 3.6 s +
    # 3.6 s * ((j + 1/2) / 4 - 1/2), j = 0..3 (the resolution rule, ingest.timestamps)
    time = rec["force"].time
    first = int(np.argmin(np.abs(time - 2.25)))
    assert time[first : first + 4] == pytest.approx([2.25, 3.15, 4.05, 4.95], rel=RTOL)


def test_fluke_export_round_trip(tmp_path):
    report, rec = pasted(tmp_path, REACT / "fluke_3cycle.csv")
    assert "format fluke" in report
    # line 11: record 1, Sample 99.1 °C at 1/23/2019 9:27:54.0 (the first Start Time)
    assert rec["temperature"].values[0] == pytest.approx(99.1, rel=RTOL)
    assert rec["temperature"].time[0] == 0.0 and rec["temperature"].values.size == 499


@requires_shared(ENGINE)
def test_tsv_with_a_title_line_round_trip(tmp_path):
    report, rec = pasted(tmp_path, ENGINE)
    assert "format tsv" in report and "header_rows: 1" in report
    assert "unit not stated in the file: assumed rad" in report
    # line 3: 0.0, -142.23682651973422, 29.4413651977502, -1.3666903243747528 (t, y, x, angle)
    assert rec["angle"].values[0] == pytest.approx(-1.3666903243747528, rel=RTOL)
    assert rec["angle"].values.size == 1501


def test_decimal_comma_semicolons_preamble_and_units_row_round_trip(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    (data / "log.csv").write_text(
        "Messung 7;Prüfstand 2\n\nZeit;Kraft;Weg;Temperatur\ns;N;mm;°C\n"
        + "".join(f"{i * 0.5:.1f};{10 + i},25;{i},5;2{i},0\n".replace(".", ",") for i in range(8)),
        encoding="utf-8",
    )
    guess = sniff_file(data / "log.csv")
    assert (guess.format, dict(guess.options)) == (
        "csv", {"delimiter": ";", "decimal": ",", "header_rows": 2, "units_row": True})  # fmt: skip
    report, rec = pasted(tmp_path, data / "log.csv")
    # row 2 of the data (line 6): 0,5;11,25;1,5;21,0
    assert rec["force"].values[1] == pytest.approx(11.25, rel=RTOL)
    assert rec["displacement"].values[1] == pytest.approx(1.5e-3, rel=RTOL)
    assert rec["temperature"].values[1] == pytest.approx(21.0, rel=RTOL)
    assert rec["force"].time[1] == pytest.approx(0.5, rel=RTOL)


def test_graphtec_export_round_trip(tmp_path):
    (tmp_path / "gl.csv").write_text(GL840, encoding="utf-8")
    report = inspect_report(tmp_path / "gl.csv")
    assert "format graphtec-gl" in report
    assert "voltage: {column: CH1, unit: V}" in report
    assert "temperature: {column: CH2, unit: degC}" in report
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / "session.yaml").write_text(MANIFEST_HEAD + block_of(report).replace(
        "file: " + str(tmp_path / "gl.csv"), "file: ../gl.csv"), encoding="utf-8")  # fmt: skip
    rec = load_session(tmp_path / "s").recording
    # row NO. 1: +0.0123 V on CH1, +23.4 degC on CH2 (row 2 is BURNOUT: dropped)
    assert rec["voltage"].values[0] == pytest.approx(0.0123, rel=RTOL)
    assert rec["temperature"].values.tolist() == [23.4, 23.6]


@requires_shared(TDMS)
def test_tdms_round_trip(tmp_path):
    report, rec = pasted(tmp_path, TDMS / "raw1.tdms")
    assert 'voltage: {column: "Layer Data/First  Channel", unit: V}' in report
    # npTDMS (a second reader) on the same channel: 2000 samples, wf_increment 2e-5 s
    expected = TdmsFile.read(TDMS / "raw1.tdms")["Layer Data"]["First  Channel"][:]
    np.testing.assert_array_equal(rec["voltage"].values, expected)
    assert rec["voltage"].time[1] == pytest.approx(2e-5, rel=RTOL)


def test_headerless_hx711_log_gives_positions():
    report = inspect_report(HX711_LOG)
    assert "format csv (a table separated by commas, without a column-name row)" in report
    assert "time: {position: 1, unit: s}  # unit not stated in the file: assumed s" in report
    # column 11: its smallest value is -8387142 counts (line 74, an HX711 glitch), the largest
    # 45974; 1324 rows (SOURCES.md 3.2)
    assert "# CHANNEL: {position: 11, unit: UNIT}  # -8.38714e+06 .. 45974" in report
    row = next(line.split() for line in report.splitlines() if line.startswith("11 "))
    assert row[:3] == ["11", "-", "1324"]


@requires_shared(ASMADA)
def test_headerless_tsv_without_time():
    report = inspect_report(ASMADA)
    assert "format tsv (a table separated by tabs, without a column-name row)" in report
    # line 1: 24.18 (temperature) and 0.000003 (strain); 26025 rows; no increasing column
    assert "# no time column found" in report
    assert "# CHANNEL: {position: 1, unit: UNIT}  # 24.18 .. 310.07" in report


@requires_shared(FLEXINOL)
def test_names_without_units_are_assumed_and_said_so():
    report = inspect_report(FLEXINOL)
    assert 'delimiter: " "' in report
    assert "temperature: {column: Temperature, unit: degC}  # unit not stated" in report
    assert 'strain: {column: Strain, unit: "1"}' in report


def test_mcap_of_another_profile_lists_its_numeric_fields():
    report = inspect_report(CDR_TEST)
    assert "format: mcap" in report
    # cdr_test: /test_topic BasicTypes, its int32_value (decoded by mcap-ros2-support)
    assert '{column: "/test_topic:int32_value", unit: UNIT}' in report


def test_video_gives_its_entry():
    video = external("paroj_aruco/testdata/single/video.avi")
    report = inspect_report(video)
    # SOURCES.md 4.1: 145 frames, about 5 fps, 640 x 480
    assert "640 x 480 px" in report and "145 frames" in report
    assert "    format: video" in report


def test_text_that_no_reader_takes_is_one_line(tmp_path):
    path = tmp_path / "notes.txt"
    path.write_text("a lab note\nwith words only\n", encoding="utf-8")
    with pytest.raises(DataFormatError) as caught:
        inspect_report(path)
    assert str(caught.value).startswith(f"{path}: expected a table of numbers")
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize(
    ("text", "suffix", "expected"),
    [
        # a preamble line with as many fields as the table is not a units row
        ("Sample,7\nt_s,F_N\n" + "0,1\n1,2\n2,3\n3,4\n4,5\n", ".csv",
         ("csv", {"header_rows": 1}, ("t_s", "F_N"), False)),
        # tabs and decimal commas, no names: positions
        ("0,0\t1,5\n0,1\t1,6\n0,2\t1,7\n0,3\t1,8\n0,4\t1,9\n", ".txt",
         ("tsv", {"decimal": ","}, ("1", "2"), True)),
        # LabVIEW data-only file: lvm by its extension, columns by position
        ("0.0\t1.5\n0.1\t1.6\n0.2\t1.7\n0.3\t1.8\n0.4\t1.9\n", ".lvm",
         ("lvm", {}, ("1", "2"), True)),
    ],
)  # fmt: skip
def test_layouts_are_guessed(tmp_path, text, suffix, expected):
    path = tmp_path / f"f{suffix}"
    path.write_text(text, encoding="utf-8")
    guess = sniff_file(path)
    assert (guess.format, dict(guess.options), guess.columns, guess.positional) == expected
