"""bipennate_rotary: the seed 001 acceptance checks, step halving, the LSODA reference, setups."""

from __future__ import annotations

import math

import numpy as np
import pytest
from support.bipennate_run import benchmark_run

from models.base import Simulation
from models.devices.bipennate.reference import simulate_reference
from models.devices.bipennate.rotary import DEFAULT_MAX_STEP, HEADLINE_TIME, BipennateRotary
from models.errors import ProtocolError, SetupError, SimulationError
from models.parameters import ParameterSet
from models.protocol import Protocol

CALIBRATED_RTOL = 0.01  # checks 001-8 and 001-13: +-1 % after the one-parameter calibration
ANGLE_DEG = 0.5  # checks 001-6, 001-9: +-0.5 deg
EXPERIMENT_DEG = 2.0  # check 001-9: +-2 deg against the measured 64 deg
BETA_DEG = 0.3  # check 001-10: +-0.3 deg
TORQUE_RTOL = 0.10  # check 001-11: +-10 % (the lever falls 3.5 %/deg near 60 deg)
HALVING_RTOL = 5e-4  # check 001-12: F(10 s) at dt vs dt/2
HALVING_RANGE = 1e-5  # every output, dt vs dt/2, as a share of its range (measured ~1e-7)
REGRESSION_K = 0.5  # check 001-13: T_blk(10 s) +-0.5 K
REGRESSION_S = 0.02  # check 001-13: 50 % stroke time +-0.02 s
STEADY_K = 0.01  # check 001-4: T_ss of eq 14 to 0.01 K
REFERENCE_RTOL = 1e-4  # Models issue: fast path vs LSODA reference, share of each output's max
LSODA_RTOL = 1e-9  # the reference's own tolerance, far below REFERENCE_RTOL
LOOP_CLOSURE = 1e-9  # turning points of successive cycles after 40 cycles (measured ~1e-12)

DEVICE = BipennateRotary()
SEED = DEVICE.seed_experiment()
PULSE = SEED.inputs
TIME = np.arange(0.0, HEADLINE_TIME + 0.005, 0.01)


def defaults(**values: float) -> ParameterSet:
    return ParameterSet.from_specs(DEVICE.parameters).with_values(values)


def run(test: str = "paper", params: ParameterSet | None = None, inputs=PULSE, time=TIME,
        max_step: float = DEFAULT_MAX_STEP, **geometry) -> Simulation:  # fmt: skip
    setup = DEVICE.setup({**SEED.geometry, "test": test, **geometry}, SEED.ambient_c)
    return DEVICE.simulate(params or defaults(), inputs, time, setup=setup, max_step=max_step)


@pytest.fixture(scope="module")
def paper() -> Simulation:
    return run()


def at(sim: Simulation, values: np.ndarray, t: float) -> float:
    return float(np.interp(t, sim.time, values))


def test_blocked_force_at_10_s_is_136_n_and_rises_monotonically(paper: Simulation) -> None:
    # check 001-8 (h calibrated, SEED_NOTES B 1.2): 136 N +-1 %, monotone rise
    assert at(paper, paper["force"], 10.0) == pytest.approx(136.0, rel=CALIBRATED_RTOL)
    assert np.all(np.diff(paper["force"]) >= 0.0)


def test_free_angle_at_10_s(paper: Simulation) -> None:
    # check 001-9 (n calibrated): 62 deg +-0.5 analytical, and +-2 deg of the measured 64 deg
    angle = math.degrees(at(paper, paper["angle"], 10.0))
    assert angle == pytest.approx(62.0, abs=ANGLE_DEG)
    assert angle == pytest.approx(64.0, abs=EXPERIMENT_DEG)


def test_beta_peaks_at_4_degrees_then_falls(paper: Simulation) -> None:
    # check 001-10: beta peak 4 deg +-0.3, beta(10 s) < beta peak
    beta = np.degrees(paper.info["beta_rad"])
    assert beta.max() == pytest.approx(4.0, abs=BETA_DEG)
    assert at(paper, beta, 10.0) < beta.max()


def test_paper_torque_at_10_s(paper: Simulation) -> None:
    # check 001-11: Gamma = F_blocked l(theta_free) at 10 s, 2.1 N m +-10 %
    assert at(paper, paper["torque"], 10.0) == pytest.approx(2.1, rel=TORQUE_RTOL)


def test_the_64_degree_case() -> None:
    # SEED_NOTES B 1.4: n = 8.55 gives the measured 64 deg, theta = 61 deg (check 001-6 on the
    # time history) and 2.10 N m (check 001-11)
    sim = run(params=defaults(n_coils=8.55))
    assert math.degrees(at(sim, sim["angle"], 10.0)) == pytest.approx(64.0, abs=ANGLE_DEG)
    assert math.degrees(at(sim, sim.info["theta_rad"], 10.0)) == pytest.approx(61.0, abs=ANGLE_DEG)
    assert at(sim, sim["torque"], 10.0) == pytest.approx(2.1, rel=TORQUE_RTOL)


def test_halving_the_step(paper: Simulation) -> None:
    # check 001-12: F(10 s) at dt vs dt/2 within 5e-4; every output within 1e-5 of its range
    fine = run(max_step=DEFAULT_MAX_STEP / 2)
    assert at(fine, fine["force"], 10.0) == pytest.approx(
        at(paper, paper["force"], 10.0), rel=HALVING_RTOL
    )
    for channel in paper.outputs:
        span = np.ptp(fine[channel])
        assert np.max(np.abs(paper[channel] - fine[channel])) <= HALVING_RANGE * span, channel


def test_cross_implementation_regression(paper: Simulation) -> None:
    # check 001-13 (SEED_NOTES B 1.3 / B 4, a model-to-model check): F_blk(3, 5, 10 s) =
    # 54.9 / 98.2 / 136.0 N +-1 %, T_blk(10 s) = 167.1 degC +-0.5 K, 50 % stroke at 2.21 s +-0.02
    for t, force in ((3.0, 54.9), (5.0, 98.2), (10.0, 136.0)):
        assert at(paper, paper["force"], t) == pytest.approx(force, rel=CALIBRATED_RTOL), t
    assert at(paper, paper["temperature"], 10.0) == pytest.approx(167.1, abs=REGRESSION_K)
    angle = paper["angle"]  # the stroke as the angle theta + beta (B 1.4: 50 % 2.21 s, 95 % 2.69 s)
    assert np.interp(0.5 * angle[-1], angle, paper.time) == pytest.approx(2.21, abs=REGRESSION_S)
    assert np.interp(0.95 * angle[-1], angle, paper.time) == pytest.approx(2.69, abs=REGRESSION_S)


def test_steady_temperature_without_transformation() -> None:
    # check 001-4: eq 14 with xi fixed, T_ss = T_inf + I^2 rho_e / (A h pi d), rho_e = rho_eM
    p = defaults(As=240.0, Af=250.0)
    sim = run(
        "blocked",
        p,
        {"current": Protocol.steps("current", [[0.0, 2.0]])},
        np.linspace(0, 40, 81),
    )
    d = p["wire_diameter"]
    area = math.pi * d * d / 4
    expected = SEED.ambient_c + 2.0**2 * p["rho_eM"] / (area * p["h"] * math.pi * d)
    assert sim["temperature"][-1] == pytest.approx(expected, abs=STEADY_K)
    np.testing.assert_array_equal(sim["martensite_fraction"], 1.0)


def _agree(fast: Simulation, reference: Simulation) -> None:
    assert set(fast.outputs) == set(reference.outputs)
    for channel in fast.outputs:
        scale = np.max(np.abs(reference[channel]))
        error = np.max(np.abs(fast[channel] - reference[channel]))
        assert error <= REFERENCE_RTOL * scale, (channel, error / scale)


def test_fast_path_agrees_with_the_lsoda_reference_over_heating_and_cooling() -> None:
    # second implementation: the rate form of eq 13 under LSODA (models.devices.bipennate.reference)
    inputs = {"current": Protocol.steps("current", [[0.0, 4.0], [10.0, 0.0]])}
    time = np.arange(0.0, 30.0 + 0.005, 0.02)
    setup = DEVICE.setup(SEED.geometry, SEED.ambient_c)
    fast = DEVICE.simulate(defaults(), inputs, time, setup=setup)
    _agree(fast, simulate_reference(defaults(), inputs, time, setup=setup, rtol=LSODA_RTOL))
    assert fast["martensite_fraction"][-1] == pytest.approx(1.0), "cooling completes the reverse"


@pytest.mark.parametrize(
    ("test", "steps"),
    [
        ("blocked", [[0.0, 4.0], [5.0, 0.0], [5.6, 4.0], [7.6, 0.0], [8.4, 4.0], [10.0, 0.0]]),
        ("free", [[0.0, 4.0], [2.0, 0.0], [3.2, 4.0], [3.9, 0.0], [5.0, 3.0], [6.5, 0.0]]),
    ],
)
def test_partial_cycles_are_minor_loops_that_both_paths_agree_on(test: str, steps: list) -> None:
    # pulses that reverse inside the windows: each reversal continues from its turning point
    inputs = {"current": Protocol.steps("current", steps)}
    time = np.arange(0.0, 12.0 + 0.005, 0.01)
    setup = DEVICE.setup({**SEED.geometry, "test": test}, SEED.ambient_c)
    fast = DEVICE.simulate(defaults(), inputs, time, setup=setup)
    xi = fast["martensite_fraction"]
    assert np.all((xi >= 0.0) & (xi <= 1.0))
    turns = xi[np.searchsorted(time, [0.0] + [t for t, _ in steps[1:5]])]
    assert np.all((turns[1:] > 0.05) & (turns[1:] < 0.95)), f"not a partial cycle: {turns}"
    assert np.all(np.abs(np.diff(turns)) > 1e-3), f"a segment did not transform: {turns}"
    _agree(fast, simulate_reference(defaults(), inputs, time, setup=setup, rtol=LSODA_RTOL))


def test_repeated_partial_cycles_settle_on_a_closed_minor_loop() -> None:
    # blocked springs, 5 s at 4 A, then 40 cycles of 0.8 s off / 1.2 s on: the turning points
    # converge geometrically to a closed loop strictly inside the major one (xi ~0.84 .. 0.87)
    steps, t = [[0.0, 4.0]], 5.0
    for _ in range(40):
        steps += [[t, 0.0], [t + 0.8, 4.0]]
        t += 2.0
    time = np.arange(0.0, t + 0.005, 0.01)
    sim = run("blocked", inputs={"current": Protocol.steps("current", steps)}, time=time)
    xi = sim["martensite_fraction"]
    assert np.all((xi >= 0.0) & (xi <= 1.0))
    turns = xi[np.searchsorted(time, [step[0] for step in steps[1:]])]  # ends of each phase
    hot, cold = turns[0::2], turns[1::2]
    gaps = np.abs(np.diff(hot))
    assert gaps[-1] <= LOOP_CLOSURE and abs(cold[-1] - cold[-2]) <= LOOP_CLOSURE
    assert np.all(gaps[-10:][1:] < gaps[-10:][:-1]), "successive cycles approach the loop"
    assert 0.05 < hot[-1] < cold[-1] < 0.95 and cold[-1] - hot[-1] > 0.01, "a genuine minor loop"


def test_the_benchmark_paths_agree() -> None:
    # benchmark_run: one 30 s paper-mode simulation on each path (reference at its rtol 1e-6)
    fast, _ = benchmark_run("fast")
    reference, _ = benchmark_run("reference")
    assert fast.time[-1] == pytest.approx(30.0)
    _agree(fast, reference)


def test_paper_mode_is_the_two_tests_side_by_side(paper: Simulation) -> None:
    blocked, free = run("blocked"), run("free")
    np.testing.assert_array_equal(paper["force"], blocked["force"])
    np.testing.assert_array_equal(paper["temperature"], blocked["temperature"])
    np.testing.assert_array_equal(paper["angle"], free["angle"])
    np.testing.assert_array_equal(paper.info["free_temperature_c"], free["temperature"])
    assert set(blocked.outputs) == {"force", "temperature", "martensite_fraction"}
    assert set(free.outputs) == {"angle", "displacement", "temperature", "martensite_fraction"}


def test_wahl_option_with_the_recalibrated_h_keeps_136_n() -> None:
    # SEED_NOTES B 1.1 eq 6: with the Wahl factor, recalibration gives h = 252 W/m^2K for 136 N
    sim = run("blocked", defaults(h=252.0), wahl=True)
    assert at(sim, sim["force"], 10.0) == pytest.approx(136.0, rel=CALIBRATED_RTOL)


def test_headlines_report_the_paper_numbers(paper: Simulation) -> None:
    rows = {h.name: h for h in DEVICE.headlines(paper)}
    assert rows["blocked force at 10 s"].value == pytest.approx(paper["force"][-1])
    assert rows["blocked force at 10 s"].paper == 136.0
    assert rows["torque at 10 s"].paper == 2.1 and rows["beta max"].paper == 4.0
    assert rows["theta at 10 s"].value == pytest.approx(math.degrees(paper.info["theta_rad"][-1]))


@pytest.mark.parametrize(
    ("geometry", "message"),
    [
        ({"tset": "free"}, "geometry.tset: unknown key"),
        ({"test": "isobaric"}, "geometry.test: expected one of blocked, free, paper"),
        (
            {"n_springs": 12},
            r"geometry.n_springs: expected springs_in_series x groups_parallel = 16",
        ),
        ({"groups_parallel": 0}, "geometry.groups_parallel: expected a positive whole number"),
        ({"cam": {"a_m": 0.04}}, "geometry.cam.b_m: must be below a_m"),
        ({"cam": {"radius": 0.01}}, "geometry.cam.radius: unknown key"),
        ({"preload_n": -5.0}, "geometry.preload_n: expected a positive number"),
        ({"wahl": "yes"}, "geometry.wahl: expected true or false"),
        ({"pennation_deg": 95.0}, "geometry.pennation_deg: expected below 90"),
    ],
)
def test_bad_setups_name_the_key(geometry: dict, message: str) -> None:
    with pytest.raises(SetupError, match=message):
        DEVICE.setup({**SEED.geometry, **geometry}, 25.0)


def test_a_pennation_past_the_geometric_limit_is_refused() -> None:
    # SEED_NOTES B 1.5: alpha_p,inst must be below arcsin(L_0/L_inst) = 9.9 deg (9.897 unrounded)
    with pytest.raises(
        SetupError,
        match=r"geometry.pennation_deg: expected below arcsin\(L_0/L_inst\) = 9.897 .* found 12$",
    ):
        run(pennation_deg=12.0)


def test_a_cam_shorter_than_the_stroke_is_refused() -> None:
    with pytest.raises(
        SimulationError, match="geometry.cam: follower stroke 28.90 mm exceeds a - b"
    ):
        run("free", cam={"a_m": 0.06, "b_m": 0.04, "r_m": 0.009})


def test_only_a_current_protocol_drives_it() -> None:
    volts = {"current": Protocol.steps("voltage", [[0.0, 1.0]])}
    with pytest.raises(ProtocolError, match="input 'current' must be a current protocol"):
        run(inputs=volts)
