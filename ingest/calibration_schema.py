"""The ``calibration:`` of a manifest channel: known points and the degree of the polynomial.

``calibration: [[raw, value], ...]`` is the least-squares line through the points;
``calibration: {points: [[raw, value], ...], degree: 3}`` a polynomial for a non-linear sensor
(`ingest.calibration` fits it). Raw readings are in the column's declared unit; values in that
unit too when it measures the channel's quantity (mm for a displacement), else in the channel's
SI unit (N from volts or counts).
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Field

from ingest.schema_base import Number, Schema, invalid


class CalibrationSpec(Schema):
    """Known points ``[[raw, value], ...]`` and the degree of the least-squares polynomial
    through them (1: a straight line)."""

    points: list[list[Number]]
    degree: Annotated[int, Field(ge=1)] = 1


def points_as_line(value: Any) -> Any:
    """The list form ``[[raw, value], ...]`` is the degree-1 form (before validation)."""
    return {"points": value, "degree": 1} if isinstance(value, list) else value


def check_calibration(calibration: CalibrationSpec) -> None:
    """Pairs of numbers, and more points with distinct raw readings than the degree.

    Raises
    ------
    pydantic_core.PydanticCustomError
        Keyed ``calibration`` (the points) or ``calibration.degree``.
    """
    points, degree = calibration.points, calibration.degree
    if len(points) < 2 or any(len(p) != 2 for p in points):
        raise invalid("expected at least 2 pairs [raw, value]", "calibration")
    distinct = len({p[0] for p in points})
    if distinct < 2:
        raise invalid("expected at least 2 distinct raw readings", "calibration")
    if degree >= len(points) or degree >= distinct:
        raise invalid(
            f"degree {degree} needs at least {degree + 1} points with distinct raw readings, "
            f"found {len(points)} points with {distinct} distinct readings; give more points or "
            "a lower degree",
            "calibration.degree",
        )
