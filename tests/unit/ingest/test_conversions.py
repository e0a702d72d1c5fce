"""Sensor models, tare, alignment and time-stamp checks against hand-computed values."""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest

from ingest.align import offsets_from_starts, trigger_time, xcorr_offset
from ingest.bridge import bridge_to_strain, strain_to_curvature
from ingest.calibration import fit_calibration_curve
from ingest.tare import tare_at_extreme, tare_window
from ingest.timestamps import check_timestamps

# Products and quotients of short decimals in float64: a few ulps.
RTOL = 1e-12
# Cross-correlation on a 0.01 s grid with parabolic refinement: well inside one grid step.
XCORR_ATOL_S = 0.005


@pytest.mark.parametrize(("bridge", "expected"), [
    # v_out = 1 mV / gain 100 = 10 uV; r = 10e-6 / 5 V = 2e-6; strain = k * r / 2.1
    ("quarter", 4 * 2e-6 / 2.1), ("half", 2 * 2e-6 / 2.1), ("full", 2e-6 / 2.1),
])  # fmt: skip
def test_bridge_strain_by_hand(bridge, expected):
    strain = bridge_to_strain(np.array([1e-3]), bridge=bridge, gauge_factor=2.1,
                              excitation_v=5.0, gain=100.0)  # fmt: skip
    assert strain[0] == pytest.approx(expected, rel=RTOL)


def test_curvature_is_strain_over_distance():
    # half bridge strain 1.9047619e-6 at 5 mm from the neutral axis: 3.8095238e-4 1/m
    assert strain_to_curvature(np.array([2 * 2e-6 / 2.1]), 0.005)[0] == pytest.approx(
        3.80952380952381e-4, rel=RTOL
    )


def test_bridge_rejects_bad_settings():
    with pytest.raises(ValueError, match="bridge type 'third'"):
        bridge_to_strain(np.ones(2), bridge="third", gauge_factor=2.0, excitation_v=5.0)
    with pytest.raises(ValueError, match="gauge_factor must be > 0"):
        bridge_to_strain(np.ones(2), bridge="full", gauge_factor=0.0, excitation_v=5.0)


def test_calibration_from_known_weights_recovers_line():
    # HX711-like counts: 1000 counts per lbf, tare 5864 counts (SOURCES.md 3.2), no noise.
    weights_n = np.array([0.0, 10.0, 20.0, 30.0, 40.0]) * 4.4482216152605
    counts = 5864.0 + weights_n / 4.4482216152605 * 1000.0
    curve = fit_calibration_curve(counts, weights_n)
    offset, scale = curve.polynomial.convert().coef
    assert scale == pytest.approx(4.4482216152605e-3, rel=1e-9)  # lstsq of exact data
    assert offset == pytest.approx(-5864.0 * 4.4482216152605e-3, rel=1e-9)
    assert curve.residual_rms < 1e-9  # N: exact points, rounding only
    with pytest.raises(ValueError, match="distinct raw readings"):
        fit_calibration_curve(np.array([1.0, 1.0]), np.array([0.0, 1.0]))


def test_tare_window_is_the_median_and_ignores_a_spike():
    time = np.arange(6) * 0.1
    values = np.array([1.0, 1.2, 9.0, 1.1, 5.0, 6.0])
    assert tare_window(time, values, start_s=0.0, end_s=0.35) == pytest.approx(1.15, rel=RTOL)
    with pytest.raises(ValueError, match="holds no finite sample"):
        tare_window(time, values, start_s=2.0, end_s=3.0)


def test_tare_at_hot_end_interpolates_at_the_reference_extreme():
    time = np.array([0.0, 1.0, 2.0, 3.0])
    strain = np.array([0.04, 0.03, 0.01, 0.02])
    ref_time = np.array([0.0, 1.5, 3.0])
    temperature = np.array([30.0, 140.0, 40.0])  # hottest at 1.5 s, between samples 1 and 2
    assert tare_at_extreme(
        time, strain, ref_time, ref_values=temperature, which="max"
    ) == pytest.approx(0.02)
    assert tare_at_extreme(
        time, strain, ref_time, ref_values=temperature, which="min"
    ) == pytest.approx(0.04)


def test_offsets_from_two_logger_start_times():
    # FlukeView started 9:27:54, the MTS frame at 09:32:03 (SOURCES.md 1.6): 249 s apart.
    starts = {"fluke": dt.datetime(2019, 1, 23, 9, 27, 54), "mts": dt.time(9, 32, 3)}
    assert offsets_from_starts(starts) == {"fluke": 0.0, "mts": 249.0}
    dated = {"a": dt.datetime(2026, 1, 1, 23, 59, 59), "b": dt.datetime(2026, 1, 2, 0, 0, 1)}
    assert offsets_from_starts(dated) == {"a": 0.0, "b": 2.0}  # across midnight with dates


def test_trigger_edge_is_interpolated():
    time = np.array([0.0, 1.0, 2.0, 3.0])
    current = np.array([0.0, 0.0, 0.4, 0.4])
    assert trigger_time(time, current, 0.1) == pytest.approx(1.25, rel=RTOL)
    with pytest.raises(ValueError, match="never crosses"):
        trigger_time(time, current, 0.5)


def test_xcorr_finds_a_known_shift(rng):
    time = np.arange(0.0, 20.0, 0.01)
    reference = np.where((time > 5.0) & (time < 12.0), 1.0, 0.0)
    delay = 0.734
    recorded = np.interp(time - delay, time, reference) + 0.01 * rng.standard_normal(time.size)
    offset = xcorr_offset(time, recorded, time, ref_values=reference, dt_s=0.01, max_lag_s=3.0)
    assert offset == pytest.approx(-delay, abs=XCORR_ATOL_S)


def test_timestamp_report_counts_each_problem():
    time = np.array([0.0, 0.1, 0.2, 0.2, 0.3, 0.7, 0.6, 0.8])
    report = check_timestamps(time)
    assert report.duplicates == (3,) and report.backwards == (6,)
    # 0.3 -> 0.7 drops 3 samples of 0.1 s; 0.6 -> 0.8 (after the backward step) drops 1
    assert report.gaps == ((5, pytest.approx(0.4), 3), (7, pytest.approx(0.2), 1))
    assert report.rate_hz == pytest.approx(10.0)
    assert report.summary() == "1 backwards, 1 duplicated, 2 gaps (4 samples dropped)"
    assert check_timestamps(np.arange(5) * 0.5).summary() == "ok"
