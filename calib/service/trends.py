"""A parameter's fitted values across the service's finished jobs: the table and the figure."""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime
from typing import Any

from calib.service.database import ServiceDB
from reports import trend_figure


def trend_points(
    db: ServiceDB, parameter: str, *, device: str | None = None
) -> tuple[str, list[dict[str, Any]]]:
    """The unit and the points (oldest first) of ``parameter`` where it was fitted (varied)."""
    rows = [r for r in db.trend_rows(parameter, device=device) if r["vary"]]
    unit = rows[0]["unit"] if rows else ""
    points = [
        {
            "job_id": r["job_id"],
            "fit_id": r["fit_id"],
            "session_id": r["sessions"][0],
            "session": r["session_name"],
            "specimen": r["specimen"],
            "uploaded": r["uploaded"],
            "finished": r["finished"],
            "status": r["status"],
            "value": r["value"],
            "stderr": r["stderr"],
        }
        for r in rows
    ]
    return unit, points


def trend_svg(parameter: str, unit: str, points: Sequence[dict[str, Any]]) -> str:
    """The figure of the points, one series per specimen."""
    by_specimen: dict[str, list[dict[str, Any]]] = {}
    for point in points:
        by_specimen.setdefault(point["specimen"] or "", []).append(point)
    series = [
        trend_figure.TrendSeries(
            specimen=specimen,
            when=[datetime.fromisoformat(p["finished"]) for p in group],
            value=[p["value"] for p in group],
            stderr=[p["stderr"] for p in group],
        )
        for specimen, group in sorted(by_specimen.items())
    ]
    return trend_figure.trend_svg(parameter, unit, series)
