"""Glitches before the fit: the cleaning stage's own flags, listed per channel by inspect.

The real case is the HX711 log of mvsivaselvan/CIE324-Swing-Project (SOURCES.md 3.2): four
samples of about -2^23 counts, read through a session as calib fit reads it.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from smacal_testing import external

from calib.cleaning_stage import clean_session
from ingest.cleaning import CleaningSettings, clean_recording
from ingest.glitches import channel_glitches, largest_outliers
from ingest.inspect_report import inspect_report
from ingest.kalman import ChannelSettings
from ingest.recording import Provenance, Recording, Trace
from ingest.session import load_session
from ingest.timestamps import missing_samples

HX711_LOG = external("mvsivaselvan_CIE324-Swing-Project/calibration/LoadCellCalibrationData.txt")
# the authors' scale: 1 lb per 1000 counts (calibration/loadCellCal.m), in N per count
N_PER_COUNT = 4.4482216152605e-3
WEIGHT_STEP_N = 10 * 4.4482216152605  # weights went on and off in 10 lb steps (SOURCES.md 3.2)
STEP_RTOL = 0.1  # the weights swing on: the smoothed level a step ends on is within 10 %
SOURCE = Provenance("synthetic", "0" * 64, "known truth")
FORCE = ChannelSettings(model="force", drift=False)


def hx711_session(folder) -> None:
    manifest = {
        "session": "hx711",
        "device": "sma_wire",
        "ambient_c": 23.0,
        "geometry": {"wire": {"diameter_m": 2.54e-4, "length_m": 0.1},
                     "load": {"kind": "blocked", "preload_n": 2.0}},
        "protocol": {"kind": "current", "unit": "A", "steps": [[0.0, 0.0]]},
        "sensors": {"hx": {"file": str(HX711_LOG), "format": "lvm", "delimiter": ",",
                           "time": {"column": "1", "unit": "ms"},
                           "channels": {"force": {"column": "11", "unit": "count",
                                                  "scale": N_PER_COUNT}}}},
    }  # fmt: skip
    (folder / "session.yaml").write_text(yaml.safe_dump(manifest), encoding="utf-8")


def test_hx711_glitches_are_listed_with_their_times_and_values(tmp_path):
    hx711_session(tmp_path)
    session = load_session(tmp_path)
    cleaned = clean_session(session)
    glitches = channel_glitches(cleaned.channels["force"])
    assert glitches.outliers == cleaned.channels["force"].report.outliers  # the fit's own count
    # lines 74, 441, 732 and 1053 of the log: millis 30981, 67683, 96781, 128882 and column 11
    # -8387142, -8375693, -8377194, -8384677 counts (about -2^23: the HX711 glitches)
    expected = {30.981: -8387142, 67.683: -8375693, 96.781: -8377194, 128.882: -8384677}
    found = dict(
        zip(glitches.outlier_times.tolist(), glitches.outlier_values.tolist(), strict=True)
    )
    for time_s, counts in expected.items():
        assert found[time_s] == pytest.approx(counts * N_PER_COUNT, rel=1e-12)
    # 0 -> 40 lb and back in 10 lb steps: eight weight changes, each about 44.5 N
    assert len(glitches.steps) == 8
    rises = [step.after - step.before for step in glitches.steps]
    np.testing.assert_allclose(np.abs(rises), WEIGHT_STEP_N, rtol=STEP_RTOL)
    assert [r > 0 for r in rises] == [True] * 4 + [False] * 4
    report = inspect_report(tmp_path, clean=clean_session)
    assert "force [N]: 1324 samples, 11 outliers" in report
    shown = [line.split() for line in report.splitlines() if line.startswith("      ")]
    for time_s, counts in expected.items():  # the four glitches are among the farthest shown
        row = next(r for r in shown if r[0] == f"{time_s:g}")
        assert float(row[1]) == pytest.approx(counts * N_PER_COUNT, rel=1e-5)  # 6 digits


def test_spikes_and_a_step_of_a_synthetic_force(rng):
    time = np.arange(2000) * 0.01
    values = np.where(time >= 10.0, 5.0, 1.0) + rng.normal(0.0, 0.01, time.size)
    spikes = np.array([300, 1500])
    values[spikes] += [2.0, -3.0]  # 200 and 300 sigma: outliers, each one sample
    trace = Trace(channel="force", unit="N", time=time, values=values, provenance=SOURCE)
    cleaned = clean_recording(
        Recording("s", {"force": trace}), CleaningSettings(channels={"force": FORCE})
    )
    glitches = channel_glitches(cleaned.channels["force"])
    np.testing.assert_array_equal(glitches.outlier_times, time[spikes])
    np.testing.assert_array_equal(glitches.outlier_values, values[spikes])
    assert len(glitches.steps) == 1
    step = glitches.steps[0]
    assert step.start_s == pytest.approx(10.0)
    assert step.before == pytest.approx(1.0, abs=0.01) and step.after == pytest.approx(
        5.0, abs=0.05
    )
    assert list(largest_outliers(glitches, 1)) == [1]  # the -3 N spike is the farther


def test_missing_is_one_count_in_inspect_and_in_the_cleaning_report(tmp_path):
    # 40 empty cells inside a 50 Hz log: ingest drops their rows, so the channel has a gap
    lines = ["t_s,F_N"] + [
        f"{0.02 * i:.2f}," + ("" if 400 <= i < 440 else f"{2.0 + 0.01 * np.sin(i):.4f}")
        for i in range(1000)
    ]
    (tmp_path / "log.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    manifest = {
        "session": "gap", "device": "sma_wire", "ambient_c": 23.0,
        "geometry": {"wire": {"diameter_m": 2.54e-4, "length_m": 0.1},
                     "load": {"kind": "blocked", "preload_n": 2.0}},
        "protocol": {"kind": "current", "unit": "A", "steps": [[0.0, 0.0]]},
        "sensors": {"log": {"file": "log.csv", "format": "csv",
                            "time": {"column": "t_s", "unit": "s"},
                            "channels": {"force": {"column": "F_N", "unit": "N"}}}},
    }  # fmt: skip
    (tmp_path / "session.yaml").write_text(yaml.safe_dump(manifest), encoding="utf-8")
    session = load_session(tmp_path)
    trace = session.recording["force"]
    assert missing_samples(trace.time, trace.values) == 40
    assert clean_session(session).channels["force"].report.missing == 40
    report = inspect_report(tmp_path, clean=clean_session)
    row = next(line.split() for line in report.splitlines() if line.startswith("force "))
    assert row[:4] == ["force", "N", "960", "40"]
    assert "40 missing" in report


def test_nan_samples_and_gaps_count_once():
    time = np.concatenate([np.arange(10), np.arange(15, 20)]) * 0.1  # 1.0 .. 1.4 s dropped: 5
    values = np.ones(time.size)
    values[2] = np.nan
    assert missing_samples(time, values) == 5 + 1
