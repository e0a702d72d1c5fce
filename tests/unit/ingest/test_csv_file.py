"""Generic CSV/TSV reader: columns, line numbers, dialects and one-line errors."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from ingest.csv_fast import read_numeric_table
from ingest.csv_file import Table, read_table_columns
from ingest.errors import DataFormatError

# Values are parsed from short decimal text; the parse is correctly rounded, so exact equality
# with the same literals holds and no tolerance is needed.


def write(tmp_path, name: str, text: str | bytes):
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8", newline="")
    return path


def test_reads_requested_columns_with_line_numbers(tmp_path):
    path = write(tmp_path, "log.csv", "t_s,x_mm,T_C\n0.0,1.5,23\n0.1,1.75,23.5\n")
    table = read_table_columns(path, ["x_mm", "t_s"])
    assert isinstance(table, Table)
    assert list(table.columns) == ["x_mm", "t_s"]
    np.testing.assert_array_equal(table["x_mm"], [1.5, 1.75])
    np.testing.assert_array_equal(table["t_s"], [0.0, 0.1])
    assert table.first_data_line == 2
    np.testing.assert_array_equal(table.lines, [2, 3])
    assert table.path == str(path)
    assert not table["x_mm"].flags.writeable


def test_preamble_blank_and_comment_lines_keep_file_line_numbers(tmp_path):
    text = "Logger GL240\nexported 2026-03-02\nt_s, x_mm\n\n0.0, 1.0\n# paused\n0.1, 2.0\r\n"
    path = write(tmp_path, "log.csv", text)
    table = read_table_columns(path, ["t_s", "x_mm"], header_rows=2, comment="#")
    np.testing.assert_array_equal(table["x_mm"], [1.0, 2.0])
    np.testing.assert_array_equal(table.lines, [5, 7])


def test_units_row_is_skipped_and_kept(tmp_path):
    path = write(tmp_path, "log.csv", "t,x\ns,mm\n0,4\n1,5\n")
    table = read_table_columns(path, ["t", "x"], units_row=True)
    np.testing.assert_array_equal(table["x"], [4.0, 5.0])
    assert dict(table.units) == {"t": "s", "x": "mm"}
    assert table.first_data_line == 3


def test_tsv(tmp_path):
    path = write(tmp_path, "log.tsv", "t_s\tforce_N\n0.0\t1.25\n0.5\t-2.5\n")
    table = read_table_columns(path, ["force_N"], delimiter="\t")
    np.testing.assert_array_equal(table["force_N"], [1.25, -2.5])


def test_decimal_comma_with_semicolon_delimiter(tmp_path):
    path = write(tmp_path, "de.csv", "Zeit;Weg\n0,0;1,5\n0,25;-0,75\n")
    table = read_table_columns(path, ["Zeit", "Weg"], delimiter=";", decimal=",")
    np.testing.assert_array_equal(table["Zeit"], [0.0, 0.25])
    np.testing.assert_array_equal(table["Weg"], [1.5, -0.75])


def test_decimal_comma_refuses_a_dotted_number(tmp_path):
    # '1.234' in a decimal-comma file is a thousands separator or a mistake, never 1.234.
    path = write(tmp_path, "de.csv", "Zeit;Weg\n0,0;1,5\n0,25;1.234\n")
    with pytest.raises(DataFormatError, match=r"de\.csv: line 3: field 'Weg': .*found '1\.234'"):
        read_table_columns(path, ["Zeit", "Weg"], delimiter=";", decimal=",")


def test_na_values_and_empty_cells_become_nan(tmp_path):
    path = write(tmp_path, "log.csv", "t,x\n0,1\n1,NA\n2,\n3,-9999\n4,5\n")
    table = read_table_columns(path, ["t", "x"], na_values=["NA", "-9999"])
    np.testing.assert_array_equal(table["t"], [0, 1, 2, 3, 4])
    np.testing.assert_array_equal(np.isnan(table["x"]), [False, True, True, True, False])


def test_byte_order_mark_is_ignored(tmp_path):
    path = write(tmp_path, "bom.csv", "\ufefft,x\n0,1\n1,2\n".encode())
    np.testing.assert_array_equal(read_table_columns(path, ["t"])["t"], [0.0, 1.0])


def test_missing_column_names_file_column_and_lists_present(tmp_path):
    path = write(tmp_path, "log.csv", "t_s,X_mm,T_C\n0,1,2\n")
    with pytest.raises(DataFormatError) as caught:
        read_table_columns(path, ["t_s", "x_mm"])
    message = str(caught.value)
    assert message.startswith(f"{path}: line 1: field 'x_mm': column 'x_mm' not found")
    assert "columns present: 't_s', 'X_mm', 'T_C'" in message
    assert "did you mean 'X_mm'?" in message


def test_text_in_numeric_column_names_line_and_token(tmp_path):
    path = write(tmp_path, "log.csv", "# rig 2\nt,x\n0,1\n\n1,2\n2,overload\n")
    with pytest.raises(DataFormatError) as caught:
        read_table_columns(path, ["t", "x"], header_rows=1)
    assert str(caught.value) == f"{path}: line 6: field 'x': expected a number, found 'overload'"
    assert caught.value.line == 6


@pytest.mark.parametrize("content", [b"", b"  \n\n"])
def test_empty_file(tmp_path, content):
    path = write(tmp_path, "empty.csv", content)
    with pytest.raises(DataFormatError, match=r"empty\.csv: file is empty"):
        read_table_columns(path, ["t"])


def test_binary_garbage_is_refused(tmp_path):
    garbage = bytes([0x89, 0x50, 0x4E, 0x47, 0x0D, 0x0A, 0x1A, 0x0A]) + bytes(range(256))
    path = write(tmp_path, "image.csv", garbage)
    with pytest.raises(DataFormatError, match=r"image\.csv: line \d+: cannot decode byte 0x89"):
        read_table_columns(path, ["t"])


def test_nul_bytes_are_refused_even_when_decodable(tmp_path):
    path = write(tmp_path, "nul.csv", b"t,x\n0,1\n\x00\x00\x00\n")
    with pytest.raises(DataFormatError, match=r"nul\.csv: line 3: found a NUL character"):
        read_table_columns(path, ["t"], encoding="latin-1")


@pytest.mark.parametrize(("text", "units_row"), [("t,x\n", False), ("t,x\ns,mm\n", True)])
def test_header_only(tmp_path, text, units_row):
    path = write(tmp_path, "head.csv", text)
    with pytest.raises(DataFormatError, match=r"head\.csv: line \d: no data rows after"):
        read_table_columns(path, ["t"], units_row=units_row)


def test_preamble_longer_than_file(tmp_path):
    path = write(tmp_path, "short.csv", "a\nb\n")
    with pytest.raises(DataFormatError, match="file ends before the column-name row"):
        read_table_columns(path, ["t"], header_rows=5)


def test_row_with_too_many_fields_names_its_line(tmp_path):
    path = write(tmp_path, "log.csv", "t,x\n0,1\n\n1,2,3\n")
    with pytest.raises(DataFormatError, match=r"log\.csv: line 4: row has 3 fields"):
        read_table_columns(path, ["t"])


def test_duplicate_column_name_is_ambiguous(tmp_path):
    path = write(tmp_path, "log.csv", "t,x,x\n0,1,2\n")
    with pytest.raises(DataFormatError, match=r"field 'x': column name appears 2 times"):
        read_table_columns(path, ["x"])


def test_raw_file_is_not_changed(tmp_path):
    path = write(tmp_path, "log.csv", "t,x\r\n0,1\r\n1,NA\r\n")
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    read_table_columns(path, ["t", "x"], na_values=["NA"])
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before


def test_headerless_table_by_position_fast_and_careful_paths_agree(tmp_path):
    path = write(tmp_path, "log.csv", "1000,5864,359.94\n1100,5780,0.06\n1200,5815,0.12\n")
    columns = ["position 3", "position 1"]
    assert read_numeric_table(path, columns, ",", header_rows=0, units_row=False,
                              encoding="utf-8", na_values=(), names_row=False)  # fmt: skip
    fast = read_table_columns(path, columns, names_row=False)
    careful = read_table_columns(path, columns, names_row=False, comment="#")  # no fast path
    for table in (fast, careful):
        np.testing.assert_array_equal(table["position 1"], [1000, 1100, 1200])
        np.testing.assert_array_equal(table["position 3"], [359.94, 0.06, 0.12])
        np.testing.assert_array_equal(table.lines, [1, 2, 3])  # the first line is data


def test_headerless_table_after_a_preamble(tmp_path):
    path = write(tmp_path, "log.txt", "CoolTerm capture\n1.5\t2\n2.5\t3\n")
    table = read_table_columns(path, ["position 2"], delimiter="\t", header_rows=1, names_row=False)
    np.testing.assert_array_equal(table["position 2"], [2.0, 3.0])
    np.testing.assert_array_equal(table.lines, [2, 3])


def test_position_beside_named_columns(tmp_path):
    path = write(tmp_path, "log.csv", "t_s,x_mm,\n0.0,1.5,7\n0.1,1.75,8\n")
    table = read_table_columns(path, ["t_s", "position 3"])
    np.testing.assert_array_equal(table["position 3"], [7.0, 8.0])  # the unnamed third field


def test_text_in_a_positional_column_names_field_and_line(tmp_path):
    path = write(tmp_path, "log.csv", "1,2\n3,x\n")
    with pytest.raises(DataFormatError, match=r"line 2: field 'position 2': expected a number"):
        read_table_columns(path, ["position 2"], names_row=False)


def test_no_units_row_without_a_names_row(tmp_path):
    path = write(tmp_path, "log.csv", "1,2\n")
    with pytest.raises(ValueError, match="a units row goes under a column-name row"):
        read_table_columns(path, ["position 1"], names_row=False, units_row=True)
