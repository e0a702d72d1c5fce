"""How a manifest entry of a MATLAB file (``format: mat``) names its series.

``variable: NAME`` is a vector; ``a.b`` a struct field, ``c{2}`` a cell (1-based, MATLAB's
column-major order); with ``position: N`` the N-th column (1-based) of a matrix. The entry's
reader key is `mat_locator`'s text, ``NAME`` or ``NAME(:,N)`` (`ingest.readers.mat_file`).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from ingest.schema_base import invalid

MAT = "mat"
MAT_VARIABLE = re.compile(r"[A-Za-z][A-Za-z0-9_]*(?:\.[A-Za-z][A-Za-z0-9_]*|\{[1-9][0-9]*\})*")
"""A MATLAB variable path: a name, then struct fields ``.field`` and 1-based cells ``{N}``."""


def mat_locator(variable: str, position: int | None) -> str:
    """The reader key of a MAT-file series: ``NAME`` (a vector) or ``NAME(:,N)`` (a column)."""
    return variable if position is None else f"{variable}(:,{position})"


def check_variable_entry(data: Any) -> Any:
    """Check an entry's ``variable:`` path (and its ``position:``) before its fields are read.

    The entry keeps ``variable`` and ``position``; its reader key is `mat_locator`'s text.
    """
    if not isinstance(data, dict) or "variable" not in data:
        return data
    variable, position = data["variable"], data.get("position")
    if "column" in data:
        raise invalid("give column or variable (format mat), not both", "variable")
    if not isinstance(variable, str) or not MAT_VARIABLE.fullmatch(variable):
        raise invalid(
            f"expected a MATLAB variable: NAME, NAME.field or NAME{{N}}, found {variable!r}",
            "variable",
        )
    if position is not None and (
        not isinstance(position, int) or isinstance(position, bool) or position < 1
    ):
        raise invalid(f"expected a column number >= 1, found {position!r}", "position")
    return data


def check_variables(fmt: str, entries: Mapping[str, Any]) -> None:
    """A mat sensor locates every series by ``variable:``; other formats take no variable.

    ``entries`` maps ``time`` and ``channels.NAME`` to the manifest's time and channel specs.
    """
    for key, entry in entries.items():
        if getattr(entry, "rate_hz", None) is not None:
            if entry.position is not None:
                raise invalid(
                    "a time from rate_hz reads no column; remove position", "time.position"
                )
            continue
        if fmt == MAT and entry.variable is None:
            raise invalid(
                "format 'mat' locates data by variable: NAME (and position: N for the N-th "
                "column of a matrix), not by column",
                f"{key}.variable",
            )
        if fmt != MAT and entry.variable is not None:
            raise invalid(
                "variable: locates data in a MATLAB file (format mat) only", f"{key}.variable"
            )
