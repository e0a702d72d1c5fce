"""Joule heating against its analytic solution, and seed 000's wire temperatures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.devices.sma_wire import SmaWire
from models.parameters import ParameterSet
from models.protocol import Protocol
from models.thermal import steady_state_temperature, time_constant, wire_resistance

ANALYTIC_RTOL = 1e-6  # the exponential step is exact without transformation; the bound
RECONSTRUCTION_RTOL = 1e-3  # SEED_NOTES A 4, check 000-3: regression against the reconstruction
PAPER_DT_FRACTION = 0.05  # SEED_NOTES A 4, check 000-2: 5 % of T - T_inf

DEVICE = SmaWire()
# windows out of reach: As/Af above and Ms/Mf below every temperature reached
NO_TRANSFORMATION = {"As": 240.0, "Af": 250.0, "Ms": -40.0, "Mf": -50.0}
WIRE = {"diameter_m": 2.54e-4, "length_m": 0.10}


def params(values: dict[str, float]) -> ParameterSet:
    return ParameterSet.from_specs(DEVICE.parameters).with_values(values)


def test_current_step_follows_the_exponential_solution() -> None:
    p = params(NO_TRANSFORMATION | {"h": 90.0})
    setup = DEVICE.setup({"wire": WIRE, "load": {"kind": "dead_weight", "mass_kg": 0.2}}, 21.0)
    t_on, current = 0.7, 0.35
    protocol = Protocol.steps("current", [[0.0, 0.0], [t_on, current]])
    time = np.linspace(0.0, 40.0, 801)
    sim = DEVICE.simulate(p, {"drive": protocol}, time, setup=setup)

    d, L = WIRE["diameter_m"], WIRE["length_m"]
    power = current**2 * wire_resistance(1.0, p["rho_eA"], p["rho_eM"], L, d)
    t_ss = steady_state_temperature(power, 21.0, p["h"], d, L)
    tau = time_constant(p["rho"], p["c_p"], d, p["h"])
    # T(t) = T_amb + (T_ss - T_amb)(1 - exp(-(t - t_on)/tau)) after the step
    expected = 21.0 + (t_ss - 21.0) * (1.0 - np.exp(-np.clip(time - t_on, 0.0, None) / tau))
    np.testing.assert_allclose(sim["temperature"], expected, rtol=ANALYTIC_RTOL)
    # the closed form itself: T_ss = T_amb + I^2 R / (h pi d L)
    assert t_ss == pytest.approx(
        21.0 + current**2 * 0.1 / (math.pi * d**2 / 4) * p["rho_eM"] / (p["h"] * math.pi * d * L),
        rel=1e-12,
    )


def test_voltage_step_settles_at_v_squared_over_r() -> None:
    p = params(NO_TRANSFORMATION)
    setup = DEVICE.setup({"wire": WIRE, "load": {"kind": "blocked"}}, 23.0)
    protocol = Protocol.steps("voltage", [[0.0, 1.2]])
    sim = DEVICE.simulate(p, {"drive": protocol}, np.linspace(0.0, 200.0, 201), setup=setup)
    resistance = wire_resistance(
        1.0, p["rho_eA"], p["rho_eM"], WIRE["length_m"], WIRE["diameter_m"]
    )
    expected = steady_state_temperature(
        1.2**2 / resistance, 23.0, p["h"], WIRE["diameter_m"], WIRE["length_m"]
    )
    assert sim["temperature"][-1] == pytest.approx(expected, rel=ANALYTIC_RTOL)
    assert sim["current"][-1] == pytest.approx(1.2 / resistance, rel=1e-12)


# Seed 000 Table I thermal set: r_w = 0.25 mm, R = 6 ohm at L_w = 0.7 m (R grows with L_w),
# c_p = 322 J/(kg K), rho = 6450 kg/m^3, T_inf = 23 degC, voltage pulse 0-20 s (SEED_NOTES A 1.2).
# The paper's eq 5 has constant R and no latent heat: both resistivities equal, dH = 0.
SEED000_RESISTIVITY = 6.0 * math.pi * 0.25e-3**2 / 0.7


def seed000_peak(voltage: float, wire_length: float, h: float) -> float:
    p = params(
        {
            "c_p": 322.0,
            "rho": 6450.0,
            "h": h,
            "dH": 0.0,
            "As": 75.0,
            "Af": 110.0,
            "rho_eA": SEED000_RESISTIVITY,
            "rho_eM": SEED000_RESISTIVITY,
        }
    )
    setup = DEVICE.setup(
        {
            "wire": {"diameter_m": 0.5e-3, "length_m": wire_length},
            "load": {"kind": "dead_weight", "mass_kg": 0.0},
        },
        23.0,
    )
    protocol = Protocol.steps("voltage", [[0.0, voltage], [20.0, 0.0]])
    return float(
        DEVICE.simulate(p, {"drive": protocol}, np.array([20.0]), setup=setup)["temperature"][0]
    )


def test_seed000_table_i_as_read_gives_87_1_degc() -> None:
    # SEED_NOTES A 1.4, column A: T_max(6 V, 0.7 m) = 87.10 degC with h = 85 (not the paper's 80)
    assert seed000_peak(6.0, 0.7, 85.0) == pytest.approx(87.10, rel=RECONSTRUCTION_RTOL)


@pytest.mark.parametrize(
    ("voltage", "length", "reconstruction", "paper"),
    [
        (5.0, 0.7, 62.56, 62.0),
        (6.0, 0.7, 79.96, 80.0),
        (8.2, 0.9, 87.36, 88.0),
        (3.2, 0.42, 68.01, 70.0),
    ],
)
def test_seed000_temperatures_with_calibrated_h(
    voltage: float, length: float, reconstruction: float, paper: float
) -> None:
    # SEED_NOTES A 1.4, column B: h = 95.73 W/(m^2 K) calibrated on the 6 V point
    peak = seed000_peak(voltage, length, 95.73)
    assert peak == pytest.approx(reconstruction, rel=RECONSTRUCTION_RTOL)
    assert abs(peak - paper) <= PAPER_DT_FRACTION * (paper - 23.0)
