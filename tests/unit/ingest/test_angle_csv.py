"""The calib track CSV: columns, gaps kept as rows, atomic replacement."""

from __future__ import annotations

import numpy as np
import pytest

from ingest.angle_csv import HEADER, read_angle_csv, write_angle_csv
from vision.config import TrackResult


def _result() -> TrackResult:
    n = 4
    return TrackResult(
        path="v.mp4",
        fps=30.0,
        time=np.arange(n) / 30.0,
        angle=np.array([0.1, np.nan, 0.3, 1.0 / 3.0]),
        sigma=np.array([1e-4, np.nan, 2e-4, 3e-4]),
        confidence=np.array([0.9, 0.0, 1.0, 0.8]),
        duplicate=np.zeros(n, bool),
        dropped_before=np.zeros(n, int),
        names=("circle",),
        positions=np.zeros((n, 1, 2)),
    )


def test_round_trip_keeps_every_row_and_bit(tmp_path) -> None:
    path = write_angle_csv(_result(), tmp_path / "angle.csv")
    assert (
        path.read_text().splitlines()[0] == "time [s],angle [rad],angle_sigma [rad],confidence [1]"
    )
    table = read_angle_csv(path)
    expected = np.column_stack(
        [_result().time, _result().angle, _result().sigma, _result().confidence]
    )
    np.testing.assert_array_equal(table, expected)  # NaN rows too: gaps stay gaps
    assert HEADER[1] == "angle [rad]"


def test_existing_file_is_replaced_only_on_success(tmp_path) -> None:
    path = tmp_path / "angle.csv"
    path.write_text("old\n")
    broken = _result()
    object.__setattr__(broken, "sigma", np.zeros(3))  # mismatched length: writing fails
    with pytest.raises(ValueError):
        write_angle_csv(broken, path)
    assert path.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["angle.csv"]  # no temp file left
