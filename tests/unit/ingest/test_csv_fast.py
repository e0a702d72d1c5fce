"""The fast CSV path gives exactly what the careful path gives, or declines."""

from __future__ import annotations

import numpy as np
import pytest

from ingest.csv_fast import read_numeric_table
from ingest.csv_file import parse_table_columns, read_table_columns, read_text
from ingest.errors import DataFormatError


def write_table(path, rng, n=2000, newline="\n", missing=()):
    values = rng.standard_normal((n, 3)).tolist()
    lines = ["preamble", "t_s,F_V,T_C,x_mm", "(s),(V),(degC),(mm)"]
    for i, (a, b, c) in enumerate(values):
        # repr: the shortest text that round-trips, so both parsers must land on the same double
        cell = missing[i % len(missing)] if missing and i % 7 == 3 else repr(a)
        lines.append(f"{i * 1e-3:.3f},{cell},{b:.6f},{c:.4e}")
    path.write_text(newline.join(lines) + newline, encoding="utf-8", newline="")


def both(path):
    options = {"header_rows": 1, "units_row": True, "na_values": ("NA",)}
    fast = read_numeric_table(
        path,
        ["t_s", "F_V", "x_mm"],
        ",",
        header_rows=1,
        units_row=True,
        encoding="utf-8",
        na_values=("NA",),
    )
    slow = parse_table_columns(read_text(path), str(path), ["t_s", "F_V", "x_mm"], **options)
    return fast, slow


@pytest.mark.parametrize("newline", ["\n", "\r\n", "\r"])
def test_fast_equals_careful_bit_for_bit(tmp_path, rng, newline):
    path = tmp_path / "log.csv"
    write_table(path, rng, newline=newline)
    fast, slow = both(path)
    assert fast is not None
    for name in ("t_s", "F_V", "x_mm"):
        np.testing.assert_array_equal(fast[name], slow[name])
    np.testing.assert_array_equal(fast.lines, slow.lines)
    assert dict(fast.units) == dict(slow.units) == {"t_s": "(s)", "F_V": "(V)", "x_mm": "(mm)"}


@pytest.mark.parametrize(("change", "why"), [
    (lambda t: t.replace("\n0.005,", "\n\n0.005,"), "blank line"),
    (lambda t: t.replace("\n0.005,", "\n   \n0.005,"), "whitespace-only line"),
    (lambda t: t + "\n", "blank last line"),
    (lambda t: t.replace("\n0.005,", "\n0.005x,"), "text in a cell"),
    (lambda t: t.replace("\n0.005,", "\n0.005,1,"), "extra field"),
])  # fmt: skip
def test_fast_path_declines_what_it_cannot_number(tmp_path, rng, change, why):
    path = tmp_path / "log.csv"
    write_table(path, rng, n=20)
    path.write_text(change(path.read_text()), encoding="utf-8", newline="")
    assert (
        read_numeric_table(
            path, ["t_s"], ",", header_rows=1, units_row=True, encoding="utf-8", na_values=()
        )
        is None
    ), why


def test_text_cell_is_still_reported_with_its_line(tmp_path, rng):
    path = tmp_path / "log.csv"
    write_table(path, rng, n=20)
    path.write_text(path.read_text().replace("\n0.005,", "\n0.005x,"), encoding="utf-8")
    with pytest.raises(
        DataFormatError, match=r"line 9: field 't_s': expected a number, found '0.005x'"
    ):
        read_table_columns(path, ["t_s"], header_rows=1, units_row=True)


def test_missing_tokens_are_nan_in_both(tmp_path, rng):
    path = tmp_path / "log.csv"
    write_table(path, rng, n=50, missing=("NA", ""))
    fast, slow = both(path)
    assert fast is not None and int(np.isnan(slow["F_V"]).sum()) == 7  # rows 3, 10, ..., 45
    np.testing.assert_array_equal(fast["F_V"], slow["F_V"])  # NaN compares equal here


def _owner(array):
    while isinstance(array.base, np.ndarray):
        array = array.base
    return array


def test_columns_are_read_only_down_to_their_memory(tmp_path, rng):
    path = tmp_path / "log.csv"
    write_table(path, rng, n=50)
    every = read_numeric_table(
        path,
        ["t_s", "F_V", "T_C", "x_mm"],
        ",",
        header_rows=1,
        units_row=True,
        encoding="utf-8",
        na_values=(),
    )
    some = read_numeric_table(
        path, ["t_s", "x_mm"], ",", header_rows=1, units_row=True, encoding="utf-8", na_values=()
    )
    for table in (every, some):
        for column in table.columns.values():
            assert not column.flags.writeable and not _owner(column).flags.writeable
    # Only requested columns stay in memory: a subset is copied out of pandas' block.
    assert all(_owner(c).size == c.size for c in some.columns.values())
