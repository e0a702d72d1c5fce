"""The Pyris DSC text reader on the real SMA-REACT export and on damaged copies of its layout.

Values read by hand from ``DSC.txt`` (``sed -n Np``, ``cat -A``; SOURCES.md section 1.6); each
names its line.
"""

from __future__ import annotations

import numpy as np
import pytest
from support.dsc_export import pyris_text
from unit.ingest.external_paths import REACT

from ingest.errors import DataFormatError
from ingest.readers.dsc_text import read_dsc_text

DSC = REACT / "DSC.txt"
PARSE_RTOL = 1e-12  # six printed decimals parse exactly to float64 rounding


def test_real_export_blocks_steps_units_and_values() -> None:
    export = read_dsc_text(DSC)
    assert export.sample_id == "SLM 50.3 as is powder"  # line 3
    assert export.sample_mass_kg == pytest.approx(60.2e-6, rel=PARSE_RTOL)  # line 7: 60.200 mg
    assert export.mass_line == 7
    assert [s.number for s in export.segments] == list(range(1, 9))
    assert sum(len(s.lines) for s in export.segments) == 5280  # line 22: Total Points in Run
    scan = export.segments[7]
    assert scan.title == "DSC Temperature Scan"  # line 3414
    assert (scan.step.kind, scan.step.start_c, scan.step.end_c) == ("heat", -10.0, 150.0)
    assert scan.step.rate_k_per_s == pytest.approx(5.0 / 60.0)  # line 43: at 5.00°C/min
    assert scan.step.line == 43
    assert scan.lines[0] == 3415 and scan.lines[-1] == 5334
    first = {k: v[0] for k, v in scan.columns.items()}  # line 3415, converted to SI
    assert first["time"] == pytest.approx(56.0 * 60.0, rel=PARSE_RTOL)
    assert first["heat_flow_unsubtracted"] == pytest.approx(-322.371504e-3, rel=PARSE_RTOL)
    assert first["heat_flow_baseline"] == pytest.approx(17.332118e-3, rel=PARSE_RTOL)
    assert first["program_temperature"] == pytest.approx(-9.996, rel=PARSE_RTOL)
    assert first["sample_temperature"] == pytest.approx(-13.23, rel=PARSE_RTOL)
    assert scan.columns["sample_temperature"][-1] == pytest.approx(147.575, rel=PARSE_RTOL)
    assert scan.units["time"] == "s" and scan.units["heat_flow_unsubtracted"] == "W"
    assert export.file_units["time"] == "min" and export.file_units["sample_temperature"] == "degC"
    hold = export.segments[0]
    assert (hold.step.kind, hold.step.duration_s) == ("hold", 120.0)  # line 29: Hold for 2.0 min


def _write(tmp_path, text: str, name: str = "dsc.txt"):
    path = tmp_path / name
    path.write_bytes(text.encode("iso-8859-1"))
    return path


def _scans():
    flat = np.linspace(-5.0, -5.2, 30)
    return [("hold", 20.0, 20.0, 0.5, flat), ("heat", 20.0, 25.0, 10.0, flat)]


def test_synthetic_export_round_trips(tmp_path) -> None:
    export = read_dsc_text(_write(tmp_path, pyris_text(_scans(), mass_mg=12.5)))
    assert export.sample_mass_kg == pytest.approx(12.5e-6)
    assert export.segments[1].columns["heat_flow_unsubtracted"][0] == pytest.approx(-5e-3)
    assert export.segments[1].step.kind == "heat"


def test_not_a_dsc_export_names_the_file(tmp_path) -> None:
    path = _write(tmp_path, "t_s,T_C\n0,20\n1,21\n", "logger.csv")
    with pytest.raises(DataFormatError, match=r"logger.csv: no data block found; expected a "):
        read_dsc_text(path)


def test_text_in_a_data_row_names_the_line(tmp_path) -> None:
    lines = pyris_text(_scans()).split("\n")
    row = next(i for i, ln in enumerate(lines) if ln.startswith("\t0.016667"))
    lines[row] = "\t0.016667\t-5.0\toops\t20.0\t20.0\t0.0"
    with pytest.raises(DataFormatError, match=rf"line {row + 1}: expected 6 tab-separated"):
        read_dsc_text(_write(tmp_path, "\n".join(lines)))


def test_missing_sample_weight_is_an_error(tmp_path) -> None:
    text = pyris_text(_scans()).replace("Sample Weight:\t20.000 mg\n", "")
    with pytest.raises(DataFormatError, match="no 'Sample Weight:' line"):
        read_dsc_text(_write(tmp_path, text))


def test_sample_weight_that_is_not_a_mass_names_the_field(tmp_path) -> None:
    text = pyris_text(_scans()).replace("20.000 mg", "twenty")
    with pytest.raises(
        DataFormatError, match=r"line 3: field 'Sample Weight': expected a positive"
    ):
        read_dsc_text(_write(tmp_path, text))


def test_windows_line_ends_read_the_same(tmp_path) -> None:
    text = pyris_text(_scans())
    unix = read_dsc_text(_write(tmp_path, text, "lf.txt"))
    windows = read_dsc_text(_write(tmp_path, text.replace("\n", "\r\n"), "crlf.txt"))
    assert windows.segments[1].lines.tolist() == unix.segments[1].lines.tolist()
    np.testing.assert_array_equal(
        windows.segments[1].columns["sample_temperature"],
        unix.segments[1].columns["sample_temperature"],
    )


def test_export_without_a_sample_temperature_column_names_it(tmp_path) -> None:
    text = pyris_text(_scans()).replace("\tSample     \t", "\tReference  \t")
    with pytest.raises(DataFormatError, match="unknown DSC column 'Reference Temperature'"):
        read_dsc_text(_write(tmp_path, text))
