"""The bad-input corpus (tests/data/bad/): each session fails with one line naming the file and
the line or field, and `ingest_to_mcap` leaves no output behind."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from unit.ingest.external_paths import REPO, WRONG_ENCODING

from ingest.errors import IngestError
from ingest.mcap_export import ingest_to_mcap
from ingest.session import load_session

BAD = REPO / "tests" / "data" / "bad"

# case -> (data file, where: "line N" / "field 'X'", what the message must say was expected)
CASES = {
    "truncated_csv": ("log.csv", "line 5", "expected a complete row (truncated file?)"),
    "wrong_delimiter": ("log.csv", "line 1", "one field only: wrong delimiter?"),
    "text_in_numeric": ("log.csv", "line 3: field 'x_mm'", "expected a number, found '1.6 mm'"),
    "empty_file": ("log.csv", "", "file is empty; expected a column-name row"),
    "binary_garbage": ("log.csv", "line 2", "expected a text table"),
    "non_monotonic_time": (
        "log.csv",
        "line 4: field 't_s'",
        "strictly increasing; found 0.1 s after 0.2 s (line 3)",
    ),
    "duplicated_time": ("log.csv", "line 4: field 't_s'", "found 0.1 s after 0.1 s"),
    "missing_column": ("log.csv", "line 1: field 'x_mm'", "did you mean 'x_m'?"),
    "unit_mismatch": (
        "mts.txt",
        "field 'Load (kN)'",
        "the file gives unit 'kN' but "
        "sensors.logger.channels.force.unit is 'N'; expected them to agree",
    ),
    "corrupt_mcap": ("corrupt.mcap", "", "not a readable MCAP file"),
    "wrong_message_encoding": (
        WRONG_ENCODING,
        "field '/test_topic:int32_value'",
        "message encoding 'wrong_format'; expected one of: json, cdr",
    ),
    "graphtec_bad_cell": ("gl.csv", "line 6: field 'CH1'", "found '0.01?3'"),
    "lvm_header_without_end": ("run.lvm", "line 1", "no '***End_of_Header***' line"),
    "xlsx_not_a_workbook": ("notes.xlsx", "", "(expected an .xlsx)"),
    "tdms_garbage": ("daq.tdms", "", "not a readable TDMS file"),
    # issue 14 item 11: cases that escaped (a MemoryError, an "ok", an empty reason, FFmpeg's
    # own line on stderr, "file not found" for a device)
    "time_jump": (
        "log.csv",
        "line 5: field 't_s'",
        "time jumps to 1e+12 s after 0.2 s (line 4); expected seconds since the start",
    ),
    "epoch_nanoseconds": (
        "log.csv",
        "line 2: field 't_s'",
        "(as ns since 1970: 2025-12-17 00:00:00 UTC); expected seconds since the start",
    ),
    "inf_in_data": ("log.csv", "line 4: field 'x_mm'", "found inf; expected a finite number"),
    "inf_in_protocol": ("supply.csv", "line 3: field 'I_A'", "found -inf; expected a finite"),
    "device_file": (
        "session.yaml",
        "sensors.logger.file",
        "not a regular file (a folder or device): /dev/zero; expected a data file",
    ),
    "empty_tdms": ("daq.tdms", "", "file is empty (0 bytes); expected a TDMS file"),
    "empty_mcap": ("rec.mcap", "", "file is empty (0 bytes); expected an MCAP file"),
    "unreadable_video": ("top.mp4", "", "expected a video OpenCV/FFmpeg can decode"),
}


def test_every_case_of_the_corpus_is_listed():
    assert sorted(p.name for p in BAD.iterdir()) == sorted(CASES)


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_gives_one_line_naming_file_and_place(case, capfd):
    data_file, where, expected = CASES[case]
    # a case names its data file in its folder, or a real file by path (the copies of
    # tests/data/external, which its manifest names relative to itself)
    path = Path(data_file) if Path(data_file).is_absolute() else BAD / case / data_file
    session = BAD / case
    before = path.read_bytes()
    with pytest.raises(IngestError) as caught:
        load_session(session)
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(f"{path.resolve()}: {where + ': ' if where else ''}"), message
    assert expected in message
    assert path.read_bytes() == before  # raw files are never modified
    assert capfd.readouterr().err == ""  # nothing else printed (npTDMS, FFmpeg logs silenced)


@pytest.mark.parametrize("case", ["truncated_csv", "corrupt_mcap", "unit_mismatch"])
def test_failed_ingest_leaves_no_output(case, tmp_path):
    out = tmp_path / "rec.mcap"
    with pytest.raises(IngestError):
        ingest_to_mcap(BAD / case, out)
    assert os.listdir(tmp_path) == []
