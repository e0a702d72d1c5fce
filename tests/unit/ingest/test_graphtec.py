"""Graphtec GL CSV: header block, NO. row, units row, clock + ms time, logger tokens -> NaN.

No real GL export was available (SOURCES.md), so the fixture is written here in the layout
that pygraphtec and the GraphtecDataStore docstring describe; its values are hand-chosen.
"""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest

from ingest.errors import DataFormatError
from ingest.readers.graphtec import parse_graphtec, read_graphtec

# Hand-chosen decimals parsed to float64: a few ulps.
RTOL = 1e-12

GL840 = """\
"Format Version",1.02
"Memory Data"
"Title","run04"
"Amp settings"
"CH","Signal name","Input","Range","Filter","Span"
"CH1","force","DC","1V","Off","-1.0000,1.0000,V"
"CH2","wire","TEMP","TC_K","Off","0.0,200.0,degC"
"CH3","spare","DC","1V","Off","-1.0000,1.0000,V"
"Data"
NO.,Time,ms,CH1,CH2,CH3,Alarm1-10,AlarmOut
,,,V,degC,V,,
1,2026/03/02 10:15:30,000,+0.0123,+23.4,+0.001,LLLLLLLLLL,LLLL
2,2026/03/02 10:15:30,500,+0.0250,BURNOUT,+++++++,LLLLLLLLLL,LLLL
3,2026/03/02 10:15:31,000,-0.0100,+23.6,-------,LLHLLLLLLL,LLLL
"""


def test_header_block_is_skipped_and_clock_time_becomes_seconds():
    raw = parse_graphtec(GL840, "gl.csv", ["CH1", "CH2"])
    np.testing.assert_allclose(raw.columns["Time"], [0.0, 0.5, 1.0], rtol=RTOL)
    assert raw.start == dt.datetime(2026, 3, 2, 10, 15, 30)
    np.testing.assert_allclose(raw.columns["CH1"], [0.0123, 0.0250, -0.0100], rtol=RTOL)
    assert raw.units == {"CH1": "V", "CH2": "degC", "Time": "s"}
    assert raw.lines.tolist() == [12, 13, 14]
    assert raw.meta["marker"] == '"Data"'


def test_burnout_and_over_range_tokens_become_flagged_nan():
    raw = parse_graphtec(GL840, "gl.csv", ["CH2", "CH3"])
    assert np.isnan(raw.columns["CH2"][1]) and raw.flags["CH2"].tolist() == [False, True, False]
    assert raw.flags["CH3"].tolist() == [False, True, True]  # +++++++ and -------
    assert raw.columns["CH3"][0] == pytest.approx(0.001, rel=RTOL)


def test_shift_jis_file(tmp_path):
    path = tmp_path / "gl_sjis.csv"
    path.write_bytes(GL840.replace('"Memory Data"', '"メモリデータ"').encode("shift_jis"))
    raw = read_graphtec(path, ["CH1"], encoding="shift_jis")
    assert raw.columns["CH1"].size == 3
    with pytest.raises(DataFormatError, match="cannot decode byte"):
        read_graphtec(path, ["CH1"])  # as UTF-8


def test_text_that_is_not_a_token_names_the_line():
    bad = GL840.replace("+23.6", "23.6x")
    with pytest.raises(DataFormatError) as caught:
        parse_graphtec(bad, "gl.csv", ["CH2"])
    assert str(caught.value).startswith(
        "gl.csv: line 14: field 'CH2': expected a number or a logger"
    )


def test_decimal_comma_splits_the_row_and_names_the_line():
    bad = GL840.replace("+23.6", "23,6")
    with pytest.raises(DataFormatError, match=r"^gl\.csv: line 14: row has 9 fields, but the "
                       r"column-name row \(line 10\) has 8$"):  # fmt: skip
        parse_graphtec(bad, "gl.csv", ["CH2"])


def test_missing_names_row():
    with pytest.raises(DataFormatError, match="no column row starting with 'NO.'"):
        parse_graphtec("a,b\n1,2\n", "gl.csv", ["CH1"])


def test_bad_clock_time_names_the_line():
    bad = GL840.replace("2026/03/02 10:15:31", "2026-03-02T10:15:31")
    with pytest.raises(DataFormatError, match=r"line 14: field 'Time': expected a clock time"):
        parse_graphtec(bad, "gl.csv", ["CH1"])


def test_session_drops_flagged_samples_and_counts_them(tmp_path):
    import yaml

    from ingest.session import load_session

    (tmp_path / "gl.csv").write_text(GL840, encoding="utf-8")
    manifest = {"session": "gl", "device": "sma_wire", "ambient_c": 23.0,
                "protocol": {"kind": "current", "unit": "A", "steps": [[0, 0.0]]},
                "sensors": {"gl": {"file": "gl.csv", "format": "graphtec-gl",
                                   "time": {"column": "Time", "unit": "s"},
                                   "channels": {"force": {"column": "CH1", "unit": "V",
                                                          "scale": 50.0},
                                                "temperature": {"column": "CH2",
                                                                "unit": "degC"}}}}}  # fmt: skip
    (tmp_path / "session.yaml").write_text(yaml.safe_dump(manifest), encoding="utf-8")
    rec = load_session(tmp_path).recording
    assert rec["temperature"].time.tolist() == [0.0, 1.0]  # the BURNOUT row is dropped
    np.testing.assert_allclose(rec["force"].values, [0.615, 1.25, -0.5], rtol=RTOL)  # 50 N/V
    assert rec.meta["quality"]["temperature"] == {"missing": 1, "flagged": 1}
    assert rec.meta["starts"]["gl"] == "2026-03-02T10:15:30"
