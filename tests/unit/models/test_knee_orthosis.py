"""knee_orthosis: checks 004-2/3/6 through the device, eq 11, the clutch against Radau, setups."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from models.base import Simulation
from models.devices.knee_orthosis import DEFAULT_MAX_STEP, KneeOrthosis, motor_constants
from models.elements.spring_small import spring_rate
from models.errors import ParameterError, ProtocolError, SetupError
from models.parameter_sets.seed004 import TABLE_II_AS_PRINTED
from models.parameters import ParameterSet
from models.protocol import Protocol

CLOSED_FORM_RTOL = 1e-9  # SEED_NOTES A 4: exact checks, floating-point accuracy
ODE_RTOL = 1e-6  # SEED_NOTES A 4: exact checks that go through an integrator
FORCE_PAPER_RTOL = 0.10  # SEED_NOTES A 4, check 004-6: 0.25 N +- 10 %
PRINTED_3SIG_N = 5e-4  # N; half a unit of the last digit of 0.260 / 0.182 N (SEED_NOTES A 3.3)
PRINTED_DEG = 0.5  # deg; half a unit of the printed -61 deg (SEED_NOTES A 3.3)
REFERENCE_RTOL = 1e-4  # the bound: device vs a tight Radau solution, x the output's range
STEP_HALVING = 1e-6  # halving the default step moves each output by < this x range (1e-8 seen)

DEVICE = KneeOrthosis()
EXPERIMENT = DEVICE.seed_experiment()
SETUP = DEVICE.setup(EXPERIMENT.geometry, EXPERIMENT.ambient_c)
RPM = 60.0 / (2.0 * math.pi)
STEPS = Protocol.steps


def defaults() -> ParameterSet:
    return ParameterSet.from_specs(DEVICE.parameters)


def seed_run(params: ParameterSet | None = None, max_step: float = DEFAULT_MAX_STEP) -> Simulation:
    time = np.arange(0.0, EXPERIMENT.t_end + 1e-9, 0.1)
    return DEVICE.simulate(
        params or defaults(), EXPERIMENT.inputs, time, setup=SETUP, max_step=max_step
    )


def inputs(current_a=None, current_b=None, voltage=None, clutch=None) -> dict[str, Protocol]:
    return {
        "current_a": current_a or STEPS("current", [[0.0, 0.0]]),
        "current_b": current_b or STEPS("current", [[0.0, 0.0]]),
        "motor_voltage": voltage or STEPS("voltage", [[0.0, 0.0]]),
        "clutch": clutch or STEPS("command", [[0.0, 0.0]]),
    }


def test_maximum_single_spring_force() -> None:
    # SEED_NOTES A 4, check 004-6: 0.25 N +- 10 % under the ASSUMED 100 mm antagonistic pre-stretch
    sim = seed_run()
    peak = sim["force"].max()
    assert peak == pytest.approx(0.25, rel=FORCE_PAPER_RTOL)
    assert peak == pytest.approx(0.260, abs=PRINTED_3SIG_N)  # SEED_NOTES A 3.3 (regression)
    assert sim["force"][0] == pytest.approx(0.182, abs=PRINTED_3SIG_N)  # "rises from 0.182 N"
    # SEED_NOTES A 3.3: the pulley turns by -61 deg on heating
    rotation = math.degrees(sim["angle"].min() - sim["angle"][0])
    assert rotation == pytest.approx(-61.0, abs=PRINTED_DEG)
    assert sim["martensite_fraction_a"].min() == 0.0, "spring A must reach austenite"


def test_disengaged_pulley_balances_the_two_springs() -> None:
    # eq 11: with the clutch open, r_p (F_B - F_A) = 0 at every instant
    sim = seed_run()
    np.testing.assert_allclose(sim["force"], sim["force_b"], rtol=CLOSED_FORM_RTOL)
    # both cold: theta = (K_M h_B0 - K_M h_A0) / (r_p 2 K_M) = -h_A0 / (2 r_p)
    assert sim["angle"][0] == pytest.approx(-0.1 / (2 * 0.02), rel=CLOSED_FORM_RTOL)


def test_heating_b_instead_turns_the_pulley_the_other_way() -> None:
    params = defaults()
    heat_b = STEPS("current", [[0.0, 0.0], [1.0, 3.0]])
    sim = DEVICE.simulate(params, inputs(current_b=heat_b), np.linspace(0, 60, 61), setup=SETUP)
    assert sim["martensite_fraction_b"][-1] == 0.0 and sim["martensite_fraction_a"][-1] == 1.0
    k_a, k_m = spring_rate(params["Ga"], SETUP.spring), spring_rate(params["Gm"], SETUP.spring)
    # eq 11 with K_B = K_A (hot), K_A = K_M (cold), h_B0 = 0
    expected = -k_m * 0.1 / (0.02 * (k_a + k_m))
    assert sim["angle"][-1] == pytest.approx(expected, rel=CLOSED_FORM_RTOL)
    assert sim["angle"][-1] > sim["angle"][0]


def test_table_ii_as_printed_is_rejected_naming_as_and_af() -> None:
    # SEED_NOTES A 4, check 004-2
    params = defaults().with_values(TABLE_II_AS_PRINTED)
    with pytest.raises(ParameterError, match=r"'As' \(56.0\) and 'Af' \(34.0\)"):
        seed_run(params)
    assert "swapped" in defaults().parameter("As").source


def test_no_load_speed_through_the_device() -> None:
    # SEED_NOTES A 4, check 004-3: 589 rpm at 24 V with the clutch disengaged
    assert seed_run()["angular_velocity"][-1] * RPM == pytest.approx(589.0, rel=ODE_RTOL)


def test_headlines_carry_the_paper_numbers() -> None:
    lines = {h.name: h for h in DEVICE.headlines(seed_run())}
    # SEED_NOTES A 3.3 / A 4 (checks 004-1, 004-3, 004-4, 004-6)
    assert lines["spring rate, austenite (eq 7)"].value == pytest.approx(9.105, abs=5e-4)
    assert lines["spring rate, martensite (eq 7)"].value == pytest.approx(3.642, abs=5e-4)
    assert lines["max single-spring force"].paper == 0.25
    assert lines["final motor speed"].value == pytest.approx(589.0, rel=ODE_RTOL)
    assert lines["speed at rated torque 4.6 N m"].value == pytest.approx(514.25, abs=5e-3)
    assert abs(lines["efficiency at rated torque"].value - 0.67) <= 0.03


def test_halving_the_step_changes_little() -> None:
    coarse, fine = seed_run(), seed_run(max_step=DEFAULT_MAX_STEP / 2)
    for name, values in fine.outputs.items():
        span = np.ptp(values)
        assert np.max(np.abs(coarse[name] - values)) <= STEP_HALVING * span, name


def test_engaged_clutch_agrees_with_radau() -> None:
    # second implementation: (i, w, theta) as one ODE, springs cold (K = K_M), tension-only belt
    params = defaults().with_values({"K_f": 0.01})
    pieces = [(0.0, 0.4, 0.5), (0.4, 0.8, -0.3), (0.8, 1.5, 0.0)]  # (t0, t1, volts)
    volts = STEPS("voltage", [[t0, u] for t0, _, u in pieces])
    clutch = STEPS("command", [[0.0, 1.0]])
    time = np.linspace(0.0, 1.5, 301)
    sim = DEVICE.simulate(params, inputs(voltage=volts, clutch=clutch), time, setup=SETUP)

    R, L, K_b, K_t, J, K_f, _ = motor_constants(params, SETUP.gear_ratio).args()
    k, r_p = spring_rate(params["Gm"], SETUP.spring), SETUP.pulley_radius

    def forces(theta):
        return k * np.maximum(0.1 + r_p * theta, 0.0), k * np.maximum(0.0 - r_p * theta, 0.0)

    state, rows = np.array([0.0, 0.0, -0.1 / (2 * r_p)]), []
    rows.append(state[None, :])
    for t0, t1, u in pieces:

        def rhs(t, y, u=u):
            f_a, f_b = forces(y[2])
            return [(u - R * y[0] - K_b * y[1]) / L, (K_t * y[0] - K_f * y[1] - r_p * (f_a - f_b)) / J,
                    y[1]]  # fmt: skip

        t_eval = time[(time > t0) & (time <= t1)]
        sol = solve_ivp(rhs, (t0, t1), state, "Radau", t_eval=t_eval, rtol=1e-10, atol=1e-12)
        state = sol.y[:, -1]
        rows.append(sol.y.T)
    ref = np.vstack(rows)
    f_a, f_b = forces(ref[:, 2])
    expected = {"motor_current": ref[:, 0], "angular_velocity": ref[:, 1], "angle": ref[:, 2],
                "force": f_a, "force_b": f_b}  # fmt: skip
    for name, values in expected.items():
        err = np.max(np.abs(sim[name] - values))
        assert err <= REFERENCE_RTOL * np.ptp(values), name
    assert np.ptp(ref[:, 2]) > 0.3, "the motor must turn the knee"


def test_disengaging_returns_the_pulley_to_its_balance() -> None:
    volts = STEPS("voltage", [[0.0, 1.0]])
    clutch = STEPS("command", [[0.0, 1.0], [0.5, 0.0]])
    sim = DEVICE.simulate(
        defaults(), inputs(voltage=volts, clutch=clutch), np.linspace(0, 1, 11), setup=SETUP
    )
    assert sim["angle"][5] > sim["angle"][0] + 0.3
    assert sim["angle"][-1] == pytest.approx(sim["angle"][0], rel=CLOSED_FORM_RTOL)


def test_fractions_stay_in_0_1_under_random_currents(rng: np.random.Generator) -> None:
    starts = np.arange(0.0, 300.0, 10.0)
    currents = [STEPS("current", np.column_stack([starts, rng.uniform(0, 4.5, starts.size)]))
                for _ in range(2)]  # fmt: skip
    sim = DEVICE.simulate(defaults(), inputs(*currents), np.linspace(0, 300, 601), setup=SETUP)
    for name in ("martensite_fraction_a", "martensite_fraction_b"):
        xi = sim[name]
        assert np.all((xi >= 0.0) & (xi <= 1.0)) and xi.min() < 0.5, name
    assert np.all(sim["temperature_a"] >= EXPERIMENT.ambient_c)


def test_a_clutch_command_must_be_0_or_1() -> None:
    clutch = STEPS("command", [[0.0, 0.0], [1.0, 0.5]])
    with pytest.raises(ProtocolError, match="input 'clutch' must be 0 or 1, found 0.5"):
        DEVICE.simulate(defaults(), inputs(clutch=clutch), np.linspace(0, 2, 3), setup=SETUP)
    wrong = dict(inputs(), motor_voltage=STEPS("current", [[0.0, 1.0]]))
    with pytest.raises(ProtocolError, match="input 'motor_voltage' must be a voltage protocol"):
        DEVICE.simulate(defaults(), wrong, np.linspace(0, 2, 3), setup=SETUP)


def geometry_with(section: str, key: str, value: object) -> dict:
    geometry = {name: dict(values) for name, values in EXPERIMENT.geometry.items()}
    geometry[section][key] = value
    return geometry


@pytest.mark.parametrize(
    ("geometry", "message"),
    [
        (geometry_with("pulley", "radius_m", 0.0), "geometry.pulley.radius_m: must be > 0"),
        (geometry_with("pulley", "prestretch_a_m", -0.1), "geometry.pulley.prestretch_a_m: must"),
        (
            geometry_with("motor", "gear_ratio", "18"),
            "geometry.motor.gear_ratio: expected a number",
        ),
        (geometry_with("spring", "turn", 28.0), "geometry.spring.turn: unknown key"),
        (geometry_with("spring", "wire_radius_m", 0.02), "geometry.spring.wire_radius_m: must be"),
        ({"spring": EXPERIMENT.geometry["spring"]}, "geometry.pulley: required"),
        (dict(EXPERIMENT.geometry, knee={}), "geometry.knee: unknown key"),
    ],
)
def test_bad_setups_name_the_key(geometry: dict, message: str) -> None:
    with pytest.raises(SetupError, match=message):
        DEVICE.setup(geometry, 23.0)
