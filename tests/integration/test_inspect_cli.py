"""`calib inspect` on the command line: a session's glitches (the fit's cleaning stage), bad input."""

from __future__ import annotations

from pathlib import Path

from smacal_testing import run_calib


def test_inspect_of_a_session_lists_what_the_cleaning_stage_flags(example_copy) -> None:
    session = example_copy("wire-bias-spring")
    lines = (session / "logger.csv").read_text().splitlines()
    cells = lines[300].split(",")  # data row 300: x_mm 5 mm off, a glitch past the 4 mm stroke
    cells[1] = f"{float(cells[1]) + 5.0:.3f}"
    lines[300] = ",".join(cells)
    (session / "logger.csv").write_text("\n".join(lines) + "\n")
    time_s = float(cells[0])
    done = run_calib("inspect", session)
    assert done.returncode == 0, done.stderr
    assert "cleaning stage (as calib fit runs it" in done.stdout
    assert "displacement [m]: 1700 samples, 1 outliers" in done.stdout
    row = next(ln.split() for ln in done.stdout.splitlines() if ln.startswith("      "))
    assert float(row[0]) == time_s


def test_text_no_reader_takes_exits_2_with_one_line(tmp_path: Path) -> None:
    notes = tmp_path / "notes.txt"
    notes.write_text("a lab note\nwith words only\n")
    done = run_calib("inspect", notes)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.strip().splitlines() == [
        f"calib inspect: error: {notes}: expected a table of numbers separated by tabs, ';', ',' "
        "or single spaces (or a LabVIEW, FlukeView, Graphtec or MTS export); no separator "
        "splits the last rows alike"
    ]
