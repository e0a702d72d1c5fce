"""Unit conversion to the channel SI units: hand-computed values, affine temperatures, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ingest.channels import CHANNELS
from ingest.errors import UnitError
from ingest.units import accepted_units, scale_factor, to_si, to_si_difference

# Conversions are one multiply and one add in float64: a few ulps of relative error at most.
RTOL = 1e-12
# Affine temperature results near 0 degC are compared absolutely (relative error is meaningless).
ATOL_DEGC = 1e-12


@pytest.mark.parametrize(
    ("value", "unit", "si_unit", "expected"),
    [
        (12.5, "mm", "m", 0.0125),
        (3.0, "cm", "m", 0.03),
        (250.0, "um", "m", 2.5e-4),
        (2.0, "in", "m", 0.0508),  # 1 in = 25.4 mm exactly
        (1.5, "kN", "N", 1500.0),
        (40.0, "mN", "N", 0.04),
        (1.0, "lbf", "N", 4.4482216152605),  # NIST SP 811 exact value
        (250.0, "mV", "V", 0.25),
        (15.0, "uV", "V", 1.5e-5),
        (450.0, "mA", "A", 0.45),
        (20.0, "ms", "s", 0.02),
        (1.5, "min", "s", 90.0),
        (2.0, "h", "s", 7200.0),
        (35.0, "%", "1", 0.35),
        (1200.0, "ustrain", "1", 0.0012),
        (101.325, "kPa", "Pa", 101325.0),
        (450.0, "MPa", "Pa", 4.5e8),
        (70.0, "GPa", "Pa", 7.0e10),
        (180.0, "deg", "rad", math.pi),
        (60.0, "rpm", "rad/s", 2.0 * math.pi),
        (250.0, "N*mm", "N*m", 0.25),
        (0.2, "1/mm", "1/m", 200.0),
        (7.0, "N", "N", 7.0),
    ],
)
def test_multiplicative_units_match_hand_values(value, unit, si_unit, expected):
    result = to_si(np.array([value]), unit, si_unit, what="test")
    np.testing.assert_allclose(result, [expected], rtol=RTOL)


def test_fahrenheit_and_kelvin_are_affine():
    # Fixed points: water freezes at 32 degF = 273.15 K = 0 degC, boils at 212 degF = 100 degC,
    # and -40 is the same in degF and degC.
    np.testing.assert_allclose(
        to_si([32.0, 212.0, -40.0], "degF", "degC", what="t"),
        [0.0, 100.0, -40.0],
        atol=ATOL_DEGC,
    )
    np.testing.assert_allclose(
        to_si([273.15, 373.15, 0.0], "K", "degC", what="t"),
        [0.0, 100.0, -273.15],
        atol=ATOL_DEGC,
    )


def test_noise_and_differences_convert_without_offset():
    # A spread of 1.8 degF is 1.0 degC wide; a spread of 1 K is 1 degC wide.
    np.testing.assert_allclose(to_si_difference(1.8, "degF", "degC", what="s"), 1.0, rtol=RTOL)
    np.testing.assert_allclose(to_si_difference(1.0, "K", "degC", what="s"), 1.0, rtol=RTOL)
    np.testing.assert_allclose(to_si_difference(0.02, "mm", "m", what="s"), 2e-5, rtol=RTOL)


def test_scale_factor_for_multiplicative_units_and_refused_for_affine():
    assert scale_factor("mm", "m", what="x") == pytest.approx(1e-3, rel=RTOL)
    assert scale_factor("degC", "degC", what="x") == 1.0
    what = "sensors.t.channels.temperature"
    with pytest.raises(UnitError, match=f"{what}: unit 'degF' has an offset"):
        scale_factor("degF", "degC", what=what)


def test_round_trip_through_inches_recovers_metres():
    metres = np.array([0.0, 0.0254, 1.0])
    inches = metres / scale_factor("in", "m", what="x")
    np.testing.assert_allclose(to_si(inches, "in", "m", what="x"), metres, rtol=RTOL)


def test_wrong_dimension_names_field_unit_and_accepted_units():
    what = "sensors.logger.channels.displacement"
    with pytest.raises(UnitError) as caught:
        to_si(np.array([1.0]), "V", "m", what=what)
    message = str(caught.value)
    assert message.startswith(f"{what}: unit 'V' is a voltage unit")
    assert "accepted: m, cm, mm, um, in" in message
    assert "\n" not in message


def test_unknown_unit_is_an_error():
    with pytest.raises(UnitError, match="unknown unit 'furlong' for 'm'; accepted: m,"):
        to_si([1.0], "furlong", "m", what="x")


def test_input_is_not_changed_and_nan_stays_nan():
    raw = np.array([1.0, np.nan, 3.0])
    result = to_si(raw, "mm", "m", what="x")
    np.testing.assert_array_equal(raw, [1.0, np.nan, 3.0])
    assert np.isnan(result[1])
    assert result is not raw


def test_every_channel_unit_has_a_table_starting_with_itself():
    for spec in CHANNELS.values():
        assert accepted_units(spec.unit)[0] == spec.unit


def test_accepted_units_unknown_si_unit_is_an_error():
    with pytest.raises(UnitError, match="no unit table for SI unit 'kg'"):
        accepted_units("kg")
