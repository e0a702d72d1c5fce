"""scale, offset and calibration act in the channel's declared unit, then convert to SI.

Issue 14 item 6: a displacement with ``unit: mm`` and the thesis calibration points in mm
(SOURCES.md 1.1, Kalibri.m: moved x = 0:2:16 mm, measured s = [0 1.4 ... 19.25] mm) came out
in metres as if the line gave SI (10.85 m at its maximum). The expected values here are the
least-squares line or cubic solved independently (numpy.linalg.lstsq on raw powers).
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from ingest.errors import ManifestError
from ingest.inspect_report import inspect_report
from ingest.session import load_session

THESIS_POINTS = [
    [0, 0],
    [1.4, 2],
    [2.4, 4],
    [4.4, 6],
    [5.9, 8],
    [9.5, 10],
    [12.8, 12],
    [16.5, 14],
    [19.25, 16],
]  # fmt: skip  [measured s mm, moved x mm]
RAW_S_MM = np.array([0.0, 5.9, 13.0, 19.25, 21.0])  # the last beyond the points (19.25 mm)
CSV = "t_s,s_mm,F_V,T_F\n" + "".join(
    f"{i},{s},{0.1 * i},{90 + i}\n" for i, s in enumerate(RAW_S_MM)
)
# lstsq against numpy.polynomial's fit, then a mm -> m product: agreement to rounding.
RTOL = 1e-9
# A value quoted to 5 significant digits.
QUOTED_RTOL = 1e-4


def session(tmp_path, **displacement) -> object:
    manifest = {
        "session": "thesis", "device": "sma_wire", "ambient_c": 23.0,
        "protocol": {"kind": "current", "unit": "A", "steps": [[0.0, 0.0]]},
        "sensors": {"logger": {
            "file": "log.csv", "format": "csv", "time": {"column": "t_s", "unit": "s"},
            "channels": {"displacement": {"column": "s_mm", "unit": "mm", **displacement}},
        }},
    }  # fmt: skip
    (tmp_path / "log.csv").write_text(CSV, encoding="utf-8")
    (tmp_path / "session.yaml").write_text(yaml.safe_dump(manifest), encoding="utf-8")
    return tmp_path


def lstsq_curve(degree: int) -> tuple[np.ndarray, float]:
    points = np.array(THESIS_POINTS, dtype=float)
    matrix = np.vander(points[:, 0], degree + 1)
    coef = np.linalg.lstsq(matrix, points[:, 1], rcond=None)[0]
    rms = float(np.sqrt(np.mean((points[:, 1] - matrix @ coef) ** 2)))
    return coef, rms


def test_thesis_points_in_mm_give_millimetres_converted_to_metres(tmp_path):
    rec = load_session(session(tmp_path, calibration=THESIS_POINTS)).recording
    coef, _ = lstsq_curve(1)
    expected_m = np.polyval(coef, RAW_S_MM) * 1e-3
    np.testing.assert_allclose(rec["displacement"].values, expected_m, rtol=RTOL)
    # 13.0 mm read -> 11.883 mm moved (0.7792 mm/mm + 1.7534 mm), not 11.88 m
    assert rec["displacement"].values[2] == pytest.approx(0.011883, rel=QUOTED_RTOL)


def test_a_cubic_calibration_reports_its_residual(tmp_path):
    folder = session(tmp_path, calibration={"points": THESIS_POINTS, "degree": 3})
    rec = load_session(folder).recording
    coef, rms = lstsq_curve(3)
    np.testing.assert_allclose(
        rec["displacement"].values, np.polyval(coef, RAW_S_MM) * 1e-3, rtol=RTOL
    )
    quality = rec.meta["quality"]["displacement"]
    note = f"degree 3 fit to 9 points (raw 0 to 19.25 mm), residual RMS {rms:.4g} mm"
    assert quality["calibration"] == note  # rms = 0.1995 mm
    assert quality["beyond calibration range"] == 1  # 21.0 mm
    assert rec["displacement"].provenance.locator == f"column 's_mm', calibration {note}"
    report = inspect_report(folder)
    assert f"  displacement         {note}; 1 samples beyond the points' range" in report
    assert "1 beyond calibration range" in report.splitlines()[3]  # the channel table's line


def test_scale_and_offset_in_the_declared_unit(tmp_path):
    rec = load_session(session(tmp_path, scale=2.0, offset=1.0)).recording
    # 2 * 13.0 mm + 1 mm = 27 mm
    np.testing.assert_allclose(rec["displacement"].values, (2.0 * RAW_S_MM + 1.0) * 1e-3, rtol=RTOL)


def test_an_affine_unit_is_converted_after_the_scale(tmp_path):
    folder = session(tmp_path)
    manifest = yaml.safe_load((folder / "session.yaml").read_text(encoding="utf-8"))
    manifest["sensors"]["logger"]["channels"] = {
        "temperature": {"column": "T_F", "unit": "degF", "scale": 2.0, "offset": 32.0},
        "force": {"column": "F_V", "unit": "V", "scale": 10.0, "offset": 0.12},
    }
    (folder / "session.yaml").write_text(yaml.safe_dump(manifest), encoding="utf-8")
    rec = load_session(folder).recording
    # 2 * 90 + 32 = 212 degF = 100 degC; the volts of a force are calibrated straight to N
    assert rec["temperature"].values[0] == pytest.approx(100.0, rel=RTOL)
    np.testing.assert_allclose(rec["force"].values, 10.0 * 0.1 * np.arange(5) + 0.12, rtol=RTOL)


def test_sigma_goes_through_the_calibration_slope_and_the_unit(tmp_path):
    loaded = load_session(session(tmp_path, scale=2.0, sigma=0.05))
    assert loaded.sigmas["displacement"] == pytest.approx(2.0 * 0.05 * 1e-3, rel=RTOL)
    cubic = load_session(
        session(tmp_path, calibration={"points": THESIS_POINTS, "degree": 3}, sigma=0.05)
    )
    coef, _ = lstsq_curve(3)
    secant = (np.polyval(coef, 19.25) - np.polyval(coef, 0.0)) / 19.25
    assert cubic.sigmas["displacement"] == pytest.approx(secant * 0.05 * 1e-3, rel=RTOL)


@pytest.mark.parametrize(
    ("calibration", "key", "problem"),
    [
        ({"points": THESIS_POINTS[:3], "degree": 3}, "calibration.degree",
         "degree 3 needs at least 4 points with distinct raw readings, found 3 points"),
        ({"points": [[1, 0], [1, 1], [2, 2]], "degree": 2}, "calibration.degree",
         "degree 2 needs at least 3 points with distinct raw readings, found 3 points with 2"),
        ({"points": THESIS_POINTS, "degree": 0}, "calibration.degree",
         "expected a number >= 1, found number 0"),
        ({"points": THESIS_POINTS, "order": 3}, "calibration.order",
         "unknown key; expected one of: points, degree"),
        ([[0, 0]], "calibration", "expected at least 2 pairs [raw, value]"),
    ],
)  # fmt: skip
def test_calibration_errors_name_the_key(tmp_path, calibration, key, problem):
    with pytest.raises(ManifestError) as caught:
        load_session(session(tmp_path, calibration=calibration))
    assert caught.value.key == f"sensors.logger.channels.displacement.{key}"
    assert caught.value.problem.startswith(problem)
