"""PerkinElmer Pyris DSC text export: header, method steps, numbered data blocks, footer.

The export (ISO-8859-1, the ° sign is byte 0xB0) starts with ``Key:<TAB>value`` header lines
(``Sample ID:``, ``Sample Weight:<TAB>60.200 mg``, ...), then ``Method Steps:`` with one line
per program step (``2)<TAB>Cool from 110.00°C to -10.00°C at 10.00°C/min``,
``1)<TAB>Hold for 2.0 min at 110.00°C``), then one block per step: a title line
``2) DSC Temperature Scan``, in the first block two lines of column names (each name split over
the two lines), and rows of tab-separated numbers, each row starting with a tab. After the last
block, a blank line and the footer (calibration and profile values), which is not read.

The column header names no unit; Pyris exports time in min, heat flow in mW, temperatures in
°C and the purge gas flow in mL/min (the 1 s sample step reads 0.016667 min, and the program
temperature follows the method steps in °C). The reader converts them to SI (s, W, degC,
m^3/s) and the sample mass to kg, and returns every block with the file line of each row.
Only reads and converts units: no analysis (that is calib.dsc_analysis).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ingest.csv_file import read_text
from ingest.errors import DataFormatError
from ingest.readers.base import frozen

ENCODING = "iso-8859-1"

# file column name -> (key, unit in the file, SI unit, factor to SI)
COLUMNS: Mapping[str, tuple[str, str, str, float]] = {
    "Time": ("time", "min", "s", 60.0),
    "Heat Flow": ("heat_flow", "mW", "W", 1e-3),
    "Unsubtracted Heat Flow": ("heat_flow_unsubtracted", "mW", "W", 1e-3),
    "Baseline Heat Flow": ("heat_flow_baseline", "mW", "W", 1e-3),
    "Program Temperature": ("program_temperature", "degC", "degC", 1.0),
    "Sample Temperature": ("sample_temperature", "degC", "degC", 1.0),
    "Approx. Gas Flow": ("gas_flow", "mL/min", "m^3/s", 1e-6 / 60.0),
}
REQUIRED = ("Time", "Sample Temperature")
HEAT_FLOWS = ("Heat Flow", "Unsubtracted Heat Flow")
MASS_UNITS_KG = {"mg": 1e-6, "g": 1e-3, "kg": 1.0}

_DEG = r"\s*°\s*C"
_NUMBER = r"[-+]?\d+(?:\.\d*)?"
BLOCK_TITLE = re.compile(r"^\s*(\d+)\)\s+(DSC\b.*?)\s*$")
SCAN_STEP = re.compile(
    rf"^(\d+)\)\s+(Heat|Cool)\s+from\s+({_NUMBER}){_DEG}\s+to\s+({_NUMBER}){_DEG}"
    rf"\s+at\s+({_NUMBER}){_DEG}\s*/\s*min\s*$"
)
HOLD_STEP = re.compile(rf"^(\d+)\)\s+Hold\s+for\s+({_NUMBER})\s*min\s+at\s+({_NUMBER}){_DEG}\s*$")
MASS = re.compile(rf"^\s*({_NUMBER})\s*(mg|g|kg)\s*$")
EXPECTED = (
    "expected a PerkinElmer Pyris DSC text export: numbered blocks such as "
    "'2) DSC Temperature Scan' with columns Time, Heat Flow, Sample Temperature"
)


@dataclass(frozen=True, kw_only=True)
class DscStep:
    """One step of the temperature program, as the method lists it.

    ``kind`` is ``heat``, ``cool`` or ``hold``; temperatures in degC, ``rate_k_per_s`` the
    programmed rate (0 for a hold), ``duration_s`` the hold time (None for a scan).
    """

    number: int
    kind: str
    start_c: float
    end_c: float
    rate_k_per_s: float
    duration_s: float | None
    line: int


@dataclass(frozen=True, kw_only=True)
class DscSegment:
    """One data block: its number and title, its program step, and its columns in SI units.

    ``columns`` are keyed as `COLUMNS` says (``time`` [s], ``heat_flow_unsubtracted`` [W],
    ``sample_temperature`` [degC], ...); ``units`` gives each one's unit; ``lines`` the 1-based
    file line of every row.
    """

    number: int
    title: str
    step: DscStep | None
    columns: Mapping[str, np.ndarray]
    units: Mapping[str, str]
    lines: np.ndarray


@dataclass(frozen=True, kw_only=True)
class DscExport:
    """A DSC export: the file, its header fields, the sample mass [kg] and the data blocks."""

    path: str
    header: Mapping[str, str]
    sample_id: str
    sample_mass_kg: float
    mass_line: int
    segments: tuple[DscSegment, ...]
    file_units: Mapping[str, str]


def read_dsc_text(path: str | Path, *, encoding: str = ENCODING) -> DscExport:
    """Read a Pyris DSC text export (see the module docstring).

    Raises
    ------
    DataFormatError
        Naming the file (and line): not a DSC export, no sample weight, a row that is not
        numbers, an unknown column.
    """
    return parse_dsc_text(read_text(path, encoding), str(path))


def _header(lines: list[str], end: int) -> dict[str, tuple[str, int]]:
    fields: dict[str, tuple[str, int]] = {}
    for number, line in enumerate(lines[:end], start=1):
        key, sep, value = line.partition(":")
        if sep and key.strip() and key.strip() not in fields:
            fields[key.strip()] = (value.strip(), number)
    return fields


def _steps(lines: list[str], end: int) -> dict[int, DscStep]:
    steps: dict[int, DscStep] = {}
    for number, line in enumerate(lines[:end], start=1):
        if match := SCAN_STEP.match(line):
            n, kind, start, stop, rate = match.groups()
            steps[int(n)] = DscStep(
                number=int(n),
                kind=kind.lower(),
                start_c=float(start),
                end_c=float(stop),
                rate_k_per_s=float(rate) / 60.0,
                duration_s=None,
                line=number,
            )
        elif match := HOLD_STEP.match(line):
            n, minutes, temperature = match.groups()
            steps[int(n)] = DscStep(
                number=int(n),
                kind="hold",
                start_c=float(temperature),
                end_c=float(temperature),
                rate_k_per_s=0.0,
                duration_s=float(minutes) * 60.0,
                line=number,
            )
    return steps


def _column_names(first: str, second: str, path: str, line: int) -> list[str]:
    top, bottom = first.split("\t")[1:], second.split("\t")[1:]
    bottom += [""] * (len(top) - len(bottom))
    names = [
        " ".join(f"{a.strip()} {b.strip()}".split()) for a, b in zip(top, bottom, strict=False)
    ]
    unknown = [n for n in names if n not in COLUMNS]
    if unknown:
        raise DataFormatError(
            path,
            f"unknown DSC column '{unknown[0]}'; expected one of: {', '.join(COLUMNS)}",
            line=line,
        )
    missing = [n for n in REQUIRED if n not in names]
    if missing or not any(h in names for h in HEAT_FLOWS):
        lacking = missing[0] if missing else " or ".join(HEAT_FLOWS)
        raise DataFormatError(path, f"no column '{lacking}'; {EXPECTED}", line=line)
    return names


def _is_row(line: str) -> bool:
    return line.startswith("\t") and bool(re.match(r"^\t\s*[-+]?\d", line))


def parse_dsc_text(text: str, path: str) -> DscExport:
    """Parse the text of a Pyris DSC export; see `read_dsc_text`."""
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    titles = [i for i, ln in enumerate(lines) if BLOCK_TITLE.match(ln)]
    if not titles:
        raise DataFormatError(path, f"no data block found; {EXPECTED}")
    header = _header(lines, titles[0])
    steps = _steps(lines, titles[0])
    names: list[str] | None = None
    segments = []
    for k, start in enumerate(titles):
        number_text, title = BLOCK_TITLE.match(lines[start]).groups()  # type: ignore[union-attr]
        stop = titles[k + 1] if k + 1 < len(titles) else len(lines)
        i = start + 1
        if names is None:
            if i + 1 >= stop or _is_row(lines[i]):
                raise DataFormatError(
                    path, f"block '{lines[start].strip()}' has no column names; {EXPECTED}",
                    line=start + 1,
                )  # fmt: skip
            names = _column_names(lines[i], lines[i + 1], path, i + 1)
            i += 2
        rows, row_lines = [], []
        while i < stop and lines[i].strip():
            cells = lines[i].split("\t")[1:] if lines[i].startswith("\t") else []
            try:
                values = [float(c) for c in cells]
            except ValueError:
                values = []
            if len(values) != len(names):
                raise DataFormatError(
                    path,
                    f"expected {len(names)} tab-separated numbers after a leading tab "
                    f"({', '.join(names)}), found '{lines[i].strip()[:60]}'",
                    line=i + 1,
                )
            rows.append(values)
            row_lines.append(i + 1)
            i += 1
        table = np.array(rows, dtype=np.float64).reshape(len(rows), len(names))
        columns, units = {}, {}
        for j, name in enumerate(names):
            key, _, si_unit, factor = COLUMNS[name]
            columns[key] = frozen(table[:, j] * factor)
            units[key] = si_unit
        segments.append(
            DscSegment(
                number=int(number_text),
                title=title,
                step=steps.get(int(number_text)),
                columns=columns,
                units=units,
                lines=frozen(row_lines, dtype=np.int64),
            )
        )
    weight, weight_line = header.get("Sample Weight", ("", None))
    match = MASS.match(weight)
    if weight_line is None:
        raise DataFormatError(
            path, "no 'Sample Weight:' line; expected e.g. 'Sample Weight:<TAB>60.200 mg'"
        )
    if match is None or float(match.group(1)) <= 0:
        raise DataFormatError(
            path,
            f"expected a positive mass such as '60.200 mg', found '{weight}'",
            line=weight_line,
            field="Sample Weight",
        )
    mass_kg = float(match.group(1)) * MASS_UNITS_KG[match.group(2)]
    return DscExport(
        path=path,
        header={key: value for key, (value, _) in header.items()},
        sample_id=header.get("Sample ID", ("", 0))[0],
        sample_mass_kg=mass_kg,
        mass_line=weight_line,
        segments=tuple(segments),
        file_units={COLUMNS[n][0]: COLUMNS[n][1] for n in names or ()},
    )
