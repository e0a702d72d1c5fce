"""The DSC analysis on synthetic scans whose tangent temperatures and areas are analytic.

A raised-cosine peak (tests/support/dsc_export.py) has its inflection points at Tp -+ w/2, so
the ASTM F2004 tangents meet the baseline at Tp -+ (w/2 + w/pi), and its area is A w over
temperature, A w / rate over time.
"""

from __future__ import annotations

import pytest
from support.dsc_export import Bump, scan

from calib.dsc_analysis import analyse_scan
from calib.errors import CalibError

RATE = 5.0 / 60.0  # K/s (5 K/min), sampled every 1 s as the Pyris export is
BASELINE = (2.0, -5500.0)  # W/(kg*K), W/kg at 0 degC: a tilted baseline with a large offset
MAIN = Bump(centre_c=60.0, half_width_k=12.0, height=150.0)  # W/kg: 0.15 W/g as in DSC.txt
# The tangent intersection is stationary at the inflection point (d/dx [x - f/f'] = f f''/f'^2 = 0),
# so the sampling (0.083 K) and the 1.5 K smoothing move it by far less than this.
TEMPERATURE_TOL_K = 0.02
# Noise of 0.2 % of the peak height (DSC.txt: ~0.05 %) moves the steepest point and the baseline.
NOISY_TEMPERATURE_TOL_K = 0.2
# The area below the 2 % detection threshold is recovered by extending to the baseline; what is
# left is the trapezoid rule and the smoothed limit's last sample.
AREA_RTOL = 2e-3
NOISY_AREA_RTOL = 1e-2


def test_heating_peak_gives_the_analytic_tangents_and_area() -> None:
    time, temperature, heat_flow = scan(
        start_c=-10.0, end_c=120.0, rate_k_per_s=RATE, bumps=[MAIN], baseline=BASELINE
    )
    result = analyse_scan(time, temperature, heat_flow)
    assert result.direction == "heating" and result.peak_sign == 1
    assert len(result.peaks) == 1
    peak = result.main_peak
    assert peak.temperature_c == pytest.approx(MAIN.centre_c, abs=TEMPERATURE_TOL_K)
    assert peak.low.temperature_c == pytest.approx(MAIN.tangent_low_c, abs=TEMPERATURE_TOL_K)
    assert peak.high.temperature_c == pytest.approx(MAIN.tangent_high_c, abs=TEMPERATURE_TOL_K)
    assert peak.low.inflection_c == pytest.approx(MAIN.centre_c - 6.0, abs=0.1)
    assert result.baseline[0] == pytest.approx(BASELINE[0], rel=1e-6)
    assert result.enthalpy_j_per_kg == pytest.approx(
        MAIN.area_over_temperature / RATE, rel=AREA_RTOL
    )


def test_cooling_peak_pointing_down_gives_ms_high_mf_low_and_a_negative_enthalpy() -> None:
    time, temperature, heat_flow = scan(
        start_c=110.0, end_c=-10.0, rate_k_per_s=RATE, bumps=[MAIN], baseline=BASELINE, sign=-1
    )
    result = analyse_scan(time, temperature, heat_flow)
    assert result.direction == "cooling" and result.peak_sign == -1
    peak = result.main_peak
    assert peak.high.temperature_c == pytest.approx(MAIN.tangent_high_c, abs=TEMPERATURE_TOL_K)
    assert peak.low.temperature_c == pytest.approx(MAIN.tangent_low_c, abs=TEMPERATURE_TOL_K)
    assert result.enthalpy_j_per_kg == pytest.approx(
        -MAIN.area_over_temperature / RATE, rel=AREA_RTOL
    )


def test_noisy_scan_keeps_the_tangents_within_a_fifth_of_a_kelvin(rng) -> None:
    time, temperature, heat_flow = scan(
        start_c=-10.0, end_c=120.0, rate_k_per_s=RATE, bumps=[MAIN], baseline=BASELINE
    )
    noisy = heat_flow + rng.normal(0.0, 0.002 * MAIN.height, heat_flow.shape)
    result = analyse_scan(time, temperature, noisy)
    peak = result.main_peak
    assert peak.low.temperature_c == pytest.approx(MAIN.tangent_low_c, abs=NOISY_TEMPERATURE_TOL_K)
    assert peak.high.temperature_c == pytest.approx(
        MAIN.tangent_high_c, abs=NOISY_TEMPERATURE_TOL_K
    )
    assert result.enthalpy_j_per_kg == pytest.approx(
        MAIN.area_over_temperature / RATE, rel=NOISY_AREA_RTOL
    )


def test_staged_transformation_lists_every_peak_with_its_own_tangents() -> None:
    r_phase = Bump(centre_c=85.0, half_width_k=6.0, height=30.0)  # a small separate peak
    time, temperature, heat_flow = scan(
        start_c=120.0,
        end_c=-10.0,
        rate_k_per_s=RATE,
        bumps=[MAIN, r_phase],
        baseline=BASELINE,
        sign=-1,
    )
    result = analyse_scan(time, temperature, heat_flow)
    assert [p.temperature_c for p in result.peaks] == pytest.approx(
        [MAIN.centre_c, r_phase.centre_c], abs=TEMPERATURE_TOL_K
    )
    assert result.main == 0
    second = result.peaks[1]
    assert second.low.temperature_c == pytest.approx(r_phase.tangent_low_c, abs=TEMPERATURE_TOL_K)
    assert second.high.temperature_c == pytest.approx(r_phase.tangent_high_c, abs=TEMPERATURE_TOL_K)
    total = (MAIN.area_over_temperature + r_phase.area_over_temperature) / RATE
    assert result.enthalpy_j_per_kg == pytest.approx(-total, rel=AREA_RTOL)
    assert second.area_j_per_kg == pytest.approx(
        r_phase.area_over_temperature / RATE, rel=AREA_RTOL
    )


def test_flat_scan_has_no_peak(rng) -> None:
    time, temperature, heat_flow = scan(
        start_c=-10.0, end_c=120.0, rate_k_per_s=RATE, bumps=[], baseline=BASELINE
    )
    noisy = heat_flow + rng.normal(0.0, 0.1, heat_flow.shape)
    with pytest.raises(CalibError, match="scan 9: no transformation peak"):
        analyse_scan(time, temperature, noisy, what="scan 9")


def test_peak_running_off_the_end_of_the_scan_has_no_baseline_above_it() -> None:
    time, temperature, heat_flow = scan(
        start_c=-10.0, end_c=70.0, rate_k_per_s=RATE, bumps=[MAIN], baseline=BASELINE
    )
    with pytest.raises(CalibError, match="does not settle onto a straight baseline"):
        analyse_scan(time, temperature, heat_flow)
