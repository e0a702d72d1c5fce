"""esmaa_bending devices: heat balance closed form, check 003-2 through the device, the P+ loop
identities (check 003-4), step halving, and setup/input errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ingest.channels import CHANNELS
from models.devices.esmaa_bending import (
    ALPHA,
    D1,
    DEFAULT_MAX_STEP,
    KMAX2,
    KR,
    EsmaaBending,
    EsmaaBendingPPlus,
    plant_constants,
    restoring_time,
)
from models.elements.bending_rod import rod_curvature
from models.errors import ProtocolError, SetupError
from models.parameter_sets.seed003 import AMBIENT_C, PAPER_K_MAX
from models.parameters import ParameterSet
from models.protocol import Protocol
from models.thermal import wire_resistance
from models.thermal_pwm import full_duty_rise, wire_time_constant

CLOSED_FORM = 1e-12  # exact exponential steps at held duty: rounding only
LOOP_RTOL = 1e-6  # check 003-4: P+ identities
PAPER_BAND = 0.05  # check 003-2: k_max against the measured 28.5 1/m, +-5 %
STEP_CONVERGENCE = 1e-5  # halving the default step moves no output by more than this x range
PRINTED_2 = 5e-3  # half a unit of the 2nd decimal printed in SEED_NOTES A 2.3
PRINTED_4 = 5e-5  # half a unit of the 4th decimal printed in SEED_NOTES A 2.2
E_SS_BAND = (2.15, 2.35)  # SEED_NOTES A 2.3: e_ss "2.2-2.3 1/m", one printed decimal

OPEN, CLOSED = EsmaaBending(), EsmaaBendingPPlus()
PARAMS = ParameterSet.from_specs(OPEN.parameters)
PPLUS = ParameterSet.from_specs(CLOSED.parameters)
TS, KP = PPLUS["Ts"], PPLUS["Kp"]


def duties(d1: list, d2: list) -> dict[str, Protocol]:
    return {"duty_1": Protocol.steps("duty", d1), "duty_2": Protocol.steps("duty", d2)}


def run_open(inputs, time, max_step: float = DEFAULT_MAX_STEP, params=PARAMS):
    return OPEN.simulate(params, inputs, time, setup=OPEN.setup({}, AMBIENT_C), max_step=max_step)


def run_pplus(reference: float, time: np.ndarray, max_step: float = DEFAULT_MAX_STEP):
    setup = CLOSED.setup({"curvature_reference": [[0.0, reference]]}, AMBIENT_C)
    return CLOSED.simulate(PPLUS, {}, time, setup=setup, max_step=max_step)


def test_heat_balance_constants_and_step_response() -> None:
    # SEED_NOTES A 2.2: R_el = 0.2445 ohm for 60 mm
    r_el = wire_resistance(0.0, PARAMS["rho_e"], PARAMS["rho_e"], PARAMS["L"], 2.0 * PARAMS["r_s"])
    assert abs(r_el - 0.2445) <= PRINTED_4
    area = 2.0 * math.pi * PARAMS["r_s"] * PARAMS["L"]
    rise = full_duty_rise(PARAMS["I_max"], PARAMS["rho_e"], PARAMS["h"], radius=PARAMS["r_s"])
    assert rise == pytest.approx(PARAMS["I_max"] ** 2 * r_el / (PARAMS["h"] * area), rel=1e-12)
    mass = PARAMS["rho"] * math.pi * PARAMS["r_s"] ** 2 * PARAMS["L"]
    tau = wire_time_constant(PARAMS["rho"], PARAMS["c_p"], PARAMS["r_s"], h=PARAMS["h"])
    assert tau == pytest.approx(mass * PARAMS["c_p"] / (PARAMS["h"] * area), rel=1e-12)
    # closed form: T = T_amb + duty rise (1 - exp(-t/tau)) at constant duty
    time = np.linspace(0.0, 6.0, 61)
    sim = run_open(duties([[0.0, 0.12]], [[0.0, 0.05]]), time)
    for channel, duty in (("temperature_1", 0.12), ("temperature_2", 0.05)):
        expected = AMBIENT_C - duty * rise * np.expm1(-time / tau)
        np.testing.assert_allclose(sim[channel], expected, rtol=CLOSED_FORM)


def test_seed_experiment_reaches_the_maximum_curvature() -> None:
    # check 003-2 through the device: w1 held at about 85 degC gives 27.63 1/m (paper 28.5)
    experiment = OPEN.seed_experiment()
    setup = OPEN.setup(experiment.geometry, experiment.ambient_c)
    sim = OPEN.simulate(PARAMS, experiment.inputs, np.linspace(0.0, 30.0, 3001), setup=setup)
    k_max = sim["curvature"].max()
    assert abs(k_max - 27.63) <= PRINTED_2
    assert abs(k_max / PAPER_K_MAX - 1.0) <= PAPER_BAND
    assert sim["curvature"][-1] < 1e-3 * k_max  # air cooling straightens the rod
    heads = {h.name: h for h in OPEN.headlines(sim)}
    assert heads["maximum curvature"].value == k_max
    assert heads["maximum curvature"].paper == PAPER_K_MAX
    # steady 84.96 degC at duty 0.141 (not exactly 85): 3.02 s, next to the paper's 3 s
    assert abs(heads["air restoring time (R_m1 back to 0.98)"].value - 3.02) <= PRINTED_2


def test_p_plus_seed_experiment_headlines() -> None:
    experiment = CLOSED.seed_experiment()
    setup = CLOSED.setup(experiment.geometry, experiment.ambient_c)
    sim = CLOSED.simulate(PPLUS, experiment.inputs, np.linspace(0.0, 5.0, 501), setup=setup)
    heads = {h.name: h.value for h in CLOSED.headlines(sim)}
    error = heads["steady-state error duty/Kp"]
    assert error == pytest.approx(10.0 - heads["final curvature"], rel=LOOP_RTOL)
    assert E_SS_BAND[0] <= error <= E_SS_BAND[1]  # SEED_NOTES A 2.3, k_ref = 10 1/m


def test_air_restoring_time_regression() -> None:
    # SEED_NOTES A 2.3: 3.03 s from T_hot = 85 degC to R_m1 = 0.98 with h = 90 (h is DERIVED
    # from the paper's 3 s, so this is a regression of that derivation, not a check)
    rise = full_duty_rise(PARAMS["I_max"], PARAMS["rho_e"], PARAMS["h"], radius=PARAMS["r_s"])
    duty = (85.0 - AMBIENT_C) / rise
    time = np.linspace(0.0, 60.0, 60001)
    sim = run_open(duties([[0.0, duty], [50.0, 0.0]], [[0.0, 0.0]]), time)
    assert abs(sim["temperature_1"][50000] - 85.0) <= 1e-3  # 17 time constants: settled
    assert abs(restoring_time(sim, 50.0) - 3.03) <= PRINTED_2


def test_curvature_follows_eq_26_with_both_wires() -> None:
    # w1 bends, then w2 straightens while w1 stays hot, then both cool
    inputs = duties([[0.0, 0.16], [12.0, 0.0]], [[0.0, 0.0], [8.0, 0.3], [12.0, 0.0]])
    sim = run_open(inputs, np.linspace(0.0, 20.0, 2001))
    setup = OPEN.setup({}, AMBIENT_C)
    c = plant_constants(PARAMS, setup)
    expected = [
        rod_curvature(r1, r2, c[KR], c[KMAX2], c[ALPHA], c[D1])
        for r1, r2 in zip(sim["martensite_fraction_1"], sim["martensite_fraction_2"], strict=True)
    ]
    np.testing.assert_allclose(sim["curvature"], expected, rtol=CLOSED_FORM)
    before, during = sim["curvature"][799], sim["curvature"][1199]
    assert before > 0.99 * 27.63 and during < 1e-3 * before  # w2 heating restores the rod


def test_held_duties_do_not_depend_on_the_step() -> None:
    inputs = duties([[0.0, 0.15], [3.0, 0.0], [5.0, 0.13]], [[0.0, 0.0], [4.0, 0.2]])
    time = np.linspace(0.0, 8.0, 81)
    coarse, fine = run_open(inputs, time), run_open(inputs, time, DEFAULT_MAX_STEP / 2)
    for spec in OPEN.outputs:
        np.testing.assert_allclose(coarse[spec.name], fine[spec.name], rtol=CLOSED_FORM, atol=1e-12)


def test_halving_the_step_of_a_duty_ramp_changes_little() -> None:
    ramp = Protocol(
        kind="duty", time=np.array([0.0, 10.0]), values=np.array([0.0, 0.2]), interpolation="linear"
    )
    inputs = {"duty_1": ramp, "duty_2": Protocol.steps("duty", [[0.0, 0.0]])}
    time = np.linspace(0.0, 10.0, 101)
    coarse, fine = run_open(inputs, time), run_open(inputs, time, DEFAULT_MAX_STEP / 2)
    for channel in ("temperature_1", "martensite_fraction_1", "curvature"):
        span = np.ptp(fine[channel])
        assert np.abs(coarse[channel] - fine[channel]).max() <= STEP_CONVERGENCE * span, channel


def test_p_plus_duty_is_computed_at_sample_instants_and_held() -> None:
    # check 003-4: duty computed at k Ts from the curvature there, held for Ts
    time = np.arange(0, 400) * TS
    sim = run_pplus(10.0, time)
    duty, k = sim["duty_1"], sim["curvature"]
    np.testing.assert_allclose(duty, np.clip(KP * (10.0 - k), 0.0, 1.0), rtol=LOOP_RTOL)
    assert duty[0] == pytest.approx(KP * 10.0, rel=LOOP_RTOL)  # the rod starts straight
    assert np.all(sim["duty_2"] == 0.0)
    # between two sample instants the output at mid-period still shows the held duty
    mid = run_pplus(10.0, np.sort(np.concatenate([time, time[:-1] + 0.5 * TS])))
    np.testing.assert_array_equal(mid["duty_1"][1::2], mid["duty_1"][0:-1:2])
    assert np.any(mid["curvature"][1::2] != mid["curvature"][0:-1:2])  # the plant moves meanwhile


def test_p_plus_duty_is_clipped_to_0_1() -> None:
    # check 003-4: 30 1/m asks for duty 1.5 (clipped to 1); a drop to 0 asks for < 0 (diode: 0)
    setup = CLOSED.setup({"curvature_reference": [[0.0, 30.0], [3.0, 0.0]]}, AMBIENT_C)
    time = np.arange(0, 400) * TS
    sim = CLOSED.simulate(PPLUS, {}, time, setup=setup)
    duty, k = sim["duty_1"], sim["curvature"]
    assert np.all((duty >= 0.0) & (duty <= 1.0))
    before, after = time < 3.0 - TS / 2, time > 3.0 + TS / 2
    asked = KP * (30.0 - k[before])
    assert np.all(duty[before][asked >= 1.0] == 1.0) and np.count_nonzero(asked > 1.0) > 10
    np.testing.assert_allclose(duty[before][asked < 1.0], asked[asked < 1.0], rtol=LOOP_RTOL)
    assert np.all(duty[after] == 0.0) and np.all(k[after] > 0.0)


@pytest.mark.parametrize("reference", [5.0, 10.0, 20.0])
def test_p_plus_steady_state_error_is_duty_over_kp(reference: float) -> None:
    sim = run_pplus(reference, np.linspace(0.0, 20.0, 201))
    k, duty = sim["curvature"], sim["duty_1"]
    assert abs(k[-1] - k[-11]) <= 1e-9 * reference  # settled over the last second
    error = reference - k[-1]
    # check 003-4: e_ss = duty_ss / Kp > 0
    assert error == pytest.approx(duty[-1] / KP, rel=LOOP_RTOL)
    assert error > 0.0
    # SEED_NOTES A 2.3 (assumed plant): 2.2-2.3 1/m, and no overshoot
    assert E_SS_BAND[0] <= error <= E_SS_BAND[1]
    assert k.max() <= reference


def test_p_plus_does_not_depend_on_the_step() -> None:
    time = np.linspace(0.0, 3.0, 31)
    coarse, fine = run_pplus(12.0, time), run_pplus(12.0, time, DEFAULT_MAX_STEP / 2)
    for spec in CLOSED.outputs:
        np.testing.assert_allclose(coarse[spec.name], fine[spec.name], rtol=CLOSED_FORM, atol=1e-12)


def test_outputs_are_canonical_channels() -> None:
    for spec in OPEN.outputs:
        assert CHANNELS[spec.name].unit == spec.unit, spec.name


def test_bad_duty_setup_and_reference_raise() -> None:
    with pytest.raises(ProtocolError, match="'duty_2'"):
        run_open(duties([[0.0, 0.1]], [[0.0, 1.5]]), np.array([0.0, 1.0]))
    with pytest.raises(SetupError, match="geometry.wire_modulus"):
        OPEN.setup({"wire_modulus": "rubber"}, AMBIENT_C)
    with pytest.raises(SetupError, match="geometry.curvature_reference"):
        OPEN.setup({"curvature_reference": [[0.0, 1.0]]}, AMBIENT_C)
    with pytest.raises(SetupError, match="geometry.curvature_reference"):
        CLOSED.setup({"curvature_reference": [0.0, 1.0]}, AMBIENT_C)
    with pytest.raises(ProtocolError, match="'duty_1' is missing"):
        OPEN.simulate(
            PARAMS,
            {"duty_2": Protocol.steps("duty", [[0.0, 0.0]])},
            np.array([0.0, 1.0]),
            setup=OPEN.setup({}, AMBIENT_C),
        )


def test_austenite_modulus_reading_gives_38_05() -> None:
    # SEED_NOTES A 2.3: eq 25 with E_A gives 38.05 1/m (+33.5 % against 28.5)
    setup = OPEN.setup({"wire_modulus": "austenite"}, AMBIENT_C)
    sim = OPEN.simulate(
        PARAMS, duties([[0.0, 0.2]], [[0.0, 0.0]]), np.array([0.0, 20.0]), setup=setup
    )
    assert abs(sim["curvature"][-1] - 38.05) <= PRINTED_2
