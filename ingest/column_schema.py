"""How a manifest entry names the column it reads (``column``, ``position``, a TDMS pair), and
the ``time:`` entry of a sensor. Part of the ``sensors:`` schema (`ingest.sensor_schema`)."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Field, model_validator

from ingest.locators import letter_position, position_key, position_of
from ingest.mat_schema import check_variable_entry, mat_locator
from ingest.schema_base import Name, Positive, Schema, Text, check_unit, invalid

DATETIME = "datetime"
"""Time unit of a clock-time column (csv/tsv), parsed with the time's ``format``."""

Position = Annotated[int, Field(ge=1)] | Annotated[str, Field(pattern=r"^[A-Z]{1,3}$")]
"""A 1-based column position, or (xlsx) a column letter."""


class TdmsColumn(Schema):
    """A TDMS channel named by its group and channel, for names that hold ``/``."""

    group: Text
    channel: Text


def column_locator(
    column: str | TdmsColumn | None, position: int | str | None, variable: str | None = None
) -> str:
    """The reader's key of a column: its text, ``GROUP/CHANNEL``, ``position N``, or a MAT-file
    variable (with ``position``, a matrix column: `ingest.mat_schema.mat_locator`)."""
    if variable is not None:
        return mat_locator(variable, position if isinstance(position, int) else None)
    if isinstance(column, TdmsColumn):
        return f"{column.group}/{column.channel}"
    if column is not None:
        return column
    if isinstance(position, str):
        return position_key(letter_position(position))
    return position_key(position)


def check_one_column(column: object, position: object, variable: object = None) -> None:
    """Exactly one of ``column`` and ``position`` (or a MAT ``variable``, which a ``position``
    may follow); a column text that reads as a position is refused (``position N`` is the
    reader's key of a position, not a header)."""
    if variable is not None:
        return  # checked with its position by `ingest.mat_schema.check_variable_entry`
    if column is not None and position is not None:
        raise invalid("give column or position, not both", "position")
    if isinstance(column, str) and position_of(column) is not None:
        raise invalid(f"write position: {position_of(column)} instead", "column")
    if column is None and position is None:
        raise invalid("required key is missing (column: NAME or position: N)", "column")


class TimeSpec(Schema):
    """Time of a sensor's rows: a column with its unit, or a constant sampling rate.

    ``unit: datetime`` marks a clock-time column (csv/tsv), parsed with ``format`` (strptime
    codes, e.g. ``"%Y-%m-%d %H:%M:%S.%f"``); its time is seconds since the first row.
    ``resolution`` (in ``unit``) is the step the file rounds its time stamps to: samples that
    share a stamp are spread evenly over that step (`ingest.timestamps.spread_rounded`).
    """

    column: Name | None = None
    variable: Name | None = None
    position: Position | None = None
    unit: Name | None = None
    rate_hz: Positive | None = None
    format: Text | None = None
    resolution: Positive | None = None

    @model_validator(mode="before")
    @classmethod
    def _variable_path(cls, data: Any) -> Any:
        return check_variable_entry(data)

    @model_validator(mode="after")
    def _one_source(self) -> TimeSpec:
        located = any(v is not None for v in (self.column, self.position, self.variable))
        if located == (self.rate_hz is not None):
            raise invalid(
                "expected either {column, unit} (or {position, unit}) or {rate_hz}, "
                "not both or neither"
            )
        if located:
            check_one_column(self.column, self.position, self.variable)
            if self.unit is None:
                raise invalid("required key is missing (unit of the time column, e.g. s)", "unit")
            if self.unit == DATETIME:
                if self.format is None:
                    raise invalid(
                        "required key is missing (strptime format of the clock time)", "format"
                    )
                if self.resolution is not None:
                    raise invalid(f"a {DATETIME} column keeps its stamps as read", "resolution")
                return self
            check_unit(self.unit, "s", "unit", hint=f"; or {DATETIME} with a format")
        elif self.unit is not None:
            raise invalid("a unit goes with a time column; rate_hz is always in Hz", "unit")
        elif self.resolution is not None:
            raise invalid("only with a time column (its rounding step, in its unit)", "resolution")
        if self.format is not None:
            raise invalid(f"only with unit: {DATETIME}", "format")
        return self

    @property
    def locator(self) -> str | None:
        """The reader's key of the time column, or None for a constant rate."""
        if self.rate_hz is not None:
            return None
        return column_locator(self.column, self.position, self.variable)
