"""sma_wire: step convergence, a second implementation, load closures and setup errors."""

from __future__ import annotations

import numpy as np
import pytest

from models.base import Simulation
from models.devices.sma_wire import DEFAULT_MAX_STEP, PARAMETERS, SmaWire
from models.elements.wire import STANDARD_GRAVITY, WireGeometry, WireMaterial
from models.elements.wire_rate_form import solve_heating
from models.errors import ProtocolError, SetupError
from models.parameters import ParameterSet
from models.protocol import Protocol

STEP_CONVERGENCE = 1e-5  # halving the default step moves no output by more than this x range
RATE_FORM_ATOL_K = 1e-4  # stepper vs LSODA (rtol 1e-9): far below a thermocouple's 0.1 K
CLOSURE_RTOL = 1e-9  # algebraic identities of the load closure: rounding only

DEVICE = SmaWire()
WIRE = {"diameter_m": 2.54e-4, "length_m": 0.10}
CYCLE = Protocol.steps("current", [[0, 0], [1, 0.65], [9, 0], [16, 0.56], [21.5, 0]])
LOADS = {
    "bias_spring": {"kind": "bias_spring", "stiffness_n_per_m": 1000.0, "preload_n": 3.0},
    "blocked": {"kind": "blocked", "preload_n": 2.0},
    "dead_weight": {"kind": "dead_weight", "mass_kg": 0.3},
}


def defaults() -> ParameterSet:
    return ParameterSet.from_specs(DEVICE.parameters)


def run(
    load: str, max_step: float = DEFAULT_MAX_STEP, params: ParameterSet | None = None
) -> Simulation:
    setup = DEVICE.setup({"wire": WIRE, "load": LOADS[load]}, 23.0)
    return DEVICE.simulate(
        params or defaults(),
        {"drive": CYCLE},
        np.arange(0.0, 32.0, 0.02),
        setup=setup,
        max_step=max_step,
    )


@pytest.mark.parametrize("load", sorted(LOADS))
def test_halving_the_step_changes_little(load: str) -> None:
    coarse, fine = run(load), run(load, DEFAULT_MAX_STEP / 2)
    for channel in ("temperature", "martensite_fraction", "displacement", "force"):
        span = np.ptp(fine[channel])
        if span > 0:
            assert np.max(np.abs(coarse[channel] - fine[channel])) <= STEP_CONVERGENCE * span, (
                channel
            )


def test_heating_agrees_with_the_rate_form_under_lsoda() -> None:
    # second implementation: xi(T) along the heating branch turned into one ODE (latent heat in)
    material = WireMaterial(**{p.name: p.default for p in PARAMETERS})
    geometry = WireGeometry(WIRE["diameter_m"], WIRE["length_m"])
    time = np.linspace(0.0, 15.0, 751)
    stress = 3.0 / geometry.area
    T_ref, xi_ref = solve_heating(
        material, geometry, stress, ambient_c=23.0, drive_kind="current", drive=0.6, time=time
    )
    setup = DEVICE.setup(
        {"wire": WIRE, "load": {"kind": "dead_weight", "mass_kg": 3.0 / STANDARD_GRAVITY}}, 23.0
    )
    sim = DEVICE.simulate(
        defaults(), {"drive": Protocol.steps("current", [[0.0, 0.6]])}, time, setup=setup
    )
    assert xi_ref[-1] < 0.01, "the run must cross the whole window"
    np.testing.assert_allclose(sim["temperature"], T_ref, atol=RATE_FORM_ATOL_K)
    np.testing.assert_allclose(sim["martensite_fraction"], xi_ref, atol=RATE_FORM_ATOL_K / 10)


def test_bias_spring_force_follows_the_spring_line() -> None:
    sim = run("bias_spring")
    # F = F_0 + k x: the spring stretches by the wire's contraction
    np.testing.assert_allclose(sim["force"], 3.0 + 1000.0 * sim["displacement"], rtol=CLOSURE_RTOL)
    assert np.ptp(sim["displacement"]) > 2e-3, "a full cycle contracts a 100 mm wire by > 2 mm"


def test_blocked_wire_does_not_move_and_its_force_rises() -> None:
    sim = run("blocked")
    np.testing.assert_array_equal(sim["displacement"], 0.0)
    assert sim["force"].max() > 5 * 2.0
    np.testing.assert_allclose(
        sim["force"], sim["stress"] * np.pi * WIRE["diameter_m"] ** 2 / 4, rtol=CLOSURE_RTOL
    )


def test_dead_weight_force_is_m_g() -> None:
    sim = run("dead_weight")
    np.testing.assert_allclose(sim["force"], 0.3 * STANDARD_GRAVITY, rtol=CLOSURE_RTOL)


def test_current_drive_reports_the_voltage_across_the_wire() -> None:
    sim = run("dead_weight")
    on = sim.time < 9.0
    on &= sim.time >= 1.0
    # V = I R(xi), with R between the martensite and austenite values
    r = sim["voltage"][on] / sim["current"][on]
    area = np.pi * WIRE["diameter_m"] ** 2 / 4
    assert np.all(r >= 0.1 / area * 80e-8 * (1 - 1e-12)) and np.all(
        r <= 0.1 / area * 100e-8 * (1 + 1e-12)
    )


@pytest.mark.parametrize(
    ("geometry", "message"),
    [
        (
            {
                "wire": WIRE,
                "load": {"kind": "bias_spring", "stiffnes_n_per_m": 1.0, "preload_n": 1.0},
            },
            "geometry.load.stiffnes_n_per_m: unknown key",
        ),
        ({"wire": WIRE}, "geometry.load: required"),
        (
            {"wire": {"diameter_m": -1.0, "length_m": 0.1}, "load": LOADS["blocked"]},
            "geometry.wire.diameter_m: must be a positive",
        ),
        (
            {"wire": WIRE, "load": {"kind": "rubber_band"}},
            "geometry.load.kind: expected dead_weight",
        ),
        ({"wire": WIRE, "load": LOADS["blocked"], "pulley": {}}, "geometry.pulley: unknown key"),
    ],
)
def test_bad_setups_name_the_key(geometry: dict, message: str) -> None:
    with pytest.raises(SetupError, match=message):
        DEVICE.setup(geometry, 23.0)


def test_a_temperature_protocol_is_refused() -> None:
    setup = DEVICE.setup({"wire": WIRE, "load": LOADS["blocked"]}, 23.0)
    heat = Protocol.steps("temperature", [[0, 80.0]])
    with pytest.raises(ProtocolError, match="input 'drive' must be a current or voltage protocol"):
        DEVICE.simulate(defaults(), {"drive": heat}, np.arange(3.0), setup=setup)
    with pytest.raises(ProtocolError, match="unknown input 'current'; inputs: drive"):
        DEVICE.simulate(defaults(), {"current": heat}, np.arange(3.0), setup=setup)


def test_inverted_windows_are_refused() -> None:
    with pytest.raises(ValueError, match="As must be below Af"):
        run("blocked", params=defaults().with_values({"As": 80.0, "Af": 70.0}))


ENERGY_RTOL = 1e-4  # trapezoid quadrature of 10 ms samples against a second-order stepper


def test_energy_balance_over_a_cycle() -> None:
    # m c_p dT/dt = P - h A_s (T - T_amb) + m dH dxi/dt, integrated over heat-and-cool:
    # int P dt = int h A_s (T - T_amb) dt + m c_p [T] - m dH [xi]
    p = defaults()
    setup = DEVICE.setup({"wire": WIRE, "load": LOADS["bias_spring"]}, 23.0)
    time = np.arange(0.0, 60.0, 0.01)
    drive = Protocol.steps("current", [[0.0, 0.0], [1.0, 0.7], [9.0, 0.0]])
    sim = DEVICE.simulate(p, {"drive": drive}, time, setup=setup, max_step=DEFAULT_MAX_STEP / 4)
    assert sim["martensite_fraction"].min() < 0.01, "the cycle must cross the whole window"
    d, length = WIRE["diameter_m"], WIRE["length_m"]
    mass = p["rho"] * np.pi * d**2 / 4 * length
    # the supply is on over [1, 9] s: integrate I^2 R(t) there (R is continuous, P jumps)
    on = (time >= 1.0) & (time <= 9.0 + 1e-9)
    xi = sim["martensite_fraction"][on]
    resistance = length / (np.pi * d**2 / 4) * (xi * p["rho_eM"] + (1 - xi) * p["rho_eA"])
    loss = p["h"] * np.pi * d * length * (sim["temperature"] - 23.0)
    stored = mass * p["c_p"] * (sim["temperature"][-1] - sim["temperature"][0])
    latent = mass * p["dH"] * (sim["martensite_fraction"][-1] - sim["martensite_fraction"][0])
    energy_in = np.trapezoid(0.7**2 * resistance, time[on])
    assert energy_in == pytest.approx(np.trapezoid(loss, time) + stored - latent, rel=ENERGY_RTOL)
