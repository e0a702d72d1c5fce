"""Seed 004 motor: checks 004-3/4/5, the exact step against Radau, stick-slip and the clutch."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from models.elements.dc_motor import (
    MotorConstants,
    calibrate_viscous_friction,
    efficiency,
    integrate_motor,
    steady_state,
)
from models.errors import SimulationError
from models.parameter_sets.seed004 import SEED_004

CLOSED_FORM_RTOL = 1e-6  # SEED_NOTES A 4, check 004-3: exact (derived constants), rtol 1e-6
REFERENCE_RTOL = 1e-4  # the bound on the stepper vs a tight Radau solution, x max |ref|
EFFICIENCY_RATED_POINTS = 0.03  # SEED_NOTES A 4, check 004-4: 67 % +- 3 points
EFFICIENCY_MAX_POINTS = 0.04  # SEED_NOTES A 4, check 004-5: 67 % +- 4 points
PRINTED_RPM = 0.1  # rpm; a unit of the last digit: SEED_NOTES prints 514.2 for 514.25 (truncated)
PRINTED_PERCENT = 5e-5  # half a unit of the 4-figure percentages of SEED_NOTES A 3.3
PRINTED_KF = 5e-5  # N m s/rad; half a unit of the printed K_f = 0.0237
SETTLED = 1e-9  # 1 s is > 30 mechanical time constants: exp(-30) of the start-up is left

RPM = 60.0 / (2.0 * math.pi)
# seed 004 Table III, output shaft of the 18:1 gear
U, W0, T_N, I_N, R_M, L_M, GEAR = 24.0, 589.0 / RPM, 4.6, 15.7, 0.194, 0.097e-3, 18.0
DEFAULTS = {name: value for name, (value, _) in SEED_004.items()}


def motor(**overrides: float) -> MotorConstants:
    values = {
        "resistance": DEFAULTS["R_m"],
        "inductance": DEFAULTS["L_m"],
        "back_emf": DEFAULTS["K_b"],
        "torque_constant": DEFAULTS["K_t"],
        "inertia": DEFAULTS["J_m"] * GEAR**2,
        "viscous": DEFAULTS["K_f"],
        "breakaway": DEFAULTS["tau_c"],
    }
    return MotorConstants(**(values | overrides))


def run(m: MotorConstants, t_end: float, voltage: float, load: float, clutch: float = 1.0):
    time = np.linspace(0.0, t_end, 1001)
    n = time.size - 1
    return integrate_motor(
        m, time, np.full(n, voltage), load_torque=np.full(n, load), clutch=np.full(n, clutch)
    )


def test_no_load_and_rated_torque_speeds() -> None:
    # SEED_NOTES A 4, check 004-3: K_b = U/w_0, K_t = T_N/I_N (Table III), no friction
    m = motor()
    assert steady_state(U, 0.0, m)[1] * RPM == pytest.approx(589.0, rel=CLOSED_FORM_RTOL)
    # the load line: w = (U - R T / K_t) / K_b = 514.2 rpm at 4.6 N m (SEED_NOTES A 3.3)
    expected = (U - R_M * T_N / (T_N / I_N)) / (U / W0)
    current, speed = steady_state(U, T_N, m)
    assert speed == pytest.approx(expected, rel=CLOSED_FORM_RTOL)
    assert speed * RPM == pytest.approx(514.2, abs=PRINTED_RPM)
    assert current == pytest.approx(I_N, rel=CLOSED_FORM_RTOL)
    # the integrator settles on the same numbers
    assert run(m, 1.0, U, 0.0).speed[-1] * RPM == pytest.approx(589.0, rel=CLOSED_FORM_RTOL)
    loaded = run(m, 1.0, U, T_N)
    assert loaded.speed[-1] == pytest.approx(expected, rel=CLOSED_FORM_RTOL)
    assert loaded.current[-1] == pytest.approx(I_N, rel=CLOSED_FORM_RTOL)


def test_electrical_time_constant_is_half_a_millisecond() -> None:
    # SEED_NOTES A 4, check 004-3: L/R = 0.50 ms
    m = motor(breakaway=1e3)  # held at rest: no back-EMF, L di/dt = u - R i
    assert m.electrical_time_constant == pytest.approx(0.50e-3, rel=CLOSED_FORM_RTOL)
    history = run(m, 10 * m.electrical_time_constant, U, 0.0)
    # i(t) = (U / R)(1 - exp(-t R / L))
    expected = U / R_M * (1.0 - np.exp(-history.time / m.electrical_time_constant))
    np.testing.assert_allclose(history.current, expected, rtol=CLOSED_FORM_RTOL)
    np.testing.assert_array_equal(history.speed, 0.0)


def test_efficiency_at_the_rated_point() -> None:
    # SEED_NOTES A 4, check 004-4: about 67 % at the rated point (R-only model: 65.7 %)
    eta = efficiency(U, T_N, motor())
    assert abs(eta - 0.67) <= EFFICIENCY_RATED_POINTS
    assert eta == pytest.approx(0.657, abs=10 * PRINTED_PERCENT)  # SEED_NOTES A 3.3, 65.7 %
    # the closed form: T w / (U I) with the load line above
    assert eta == pytest.approx(T_N * steady_state(U, T_N, motor())[1] / (U * I_N), rel=1e-12)


def test_maximum_efficiency_with_calibrated_viscous_friction() -> None:
    # SEED_NOTES A 4, check 004-5: eq 14's viscous friction calibrated to w_0 and I_N (K_b = K_t)
    k, k_f = calibrate_viscous_friction(U, W0, T_N, rated_current=I_N, resistance=R_M)
    assert k_f == pytest.approx(0.0237, abs=PRINTED_KF)  # SEED_NOTES A 3.3
    m = motor(back_emf=k, torque_constant=k, viscous=k_f)
    # the calibration holds: 589 rpm unloaded, 15.7 A at 4.6 N m (here through the integrator)
    assert run(m, 1.0, U, 0.0).speed[-1] * RPM == pytest.approx(589.0, rel=CLOSED_FORM_RTOL)
    assert run(m, 1.0, U, T_N).current[-1] == pytest.approx(I_N, rel=CLOSED_FORM_RTOL)
    stall = U * k / R_M
    best = minimize_scalar(
        lambda t: -efficiency(U, t, m), bounds=(1e-6, stall), method="bounded",
        options={"xatol": 1e-9},
    )  # fmt: skip
    eta_max = -best.fun
    assert abs(eta_max - 0.67) <= EFFICIENCY_MAX_POINTS
    assert eta_max == pytest.approx(0.6992, abs=PRINTED_PERCENT)  # SEED_NOTES A 3.3, 69.92 %
    assert 0.0 < best.x < stall, "an interior maximum"


def reference(m: MotorConstants, pieces: list[tuple[float, float, float, float]], time):
    """Radau (rtol 1e-10) of (i, w, angle) over piecewise-constant (t0, t1, u, T_d)."""
    R, L, K_b, K_t, J, K_f, _ = m.args()
    state, rows = np.zeros(3), [np.zeros(3)]
    for t0, t1, u, load in pieces:

        def rhs(t, y, u=u, load=load):
            return [(u - R * y[0] - K_b * y[1]) / L, (K_t * y[0] - K_f * y[1] - load) / J, y[1]]

        t_eval = time[(time > t0) & (time <= t1)]
        sol = solve_ivp(rhs, (t0, t1), state, "Radau", t_eval=t_eval, rtol=1e-10, atol=1e-10)
        state = sol.y[:, -1]
        rows.append(sol.y.T)
    return np.vstack(rows)


@pytest.mark.parametrize("dt", [5e-3, 1e-4])  # 10 L/R (stiff) and L/(5 R)
def test_exact_step_agrees_with_radau(dt: float) -> None:
    m = motor(viscous=0.01)
    pieces = [(0.0, 0.05, 24.0, 0.0), (0.05, 0.15, 12.0, 2.0), (0.15, 0.3, -6.0, 1.0),
              (0.3, 0.5, 3.0, -0.5)]  # fmt: skip
    time = np.linspace(0.0, 0.5, round(0.5 / dt) + 1)
    starts = np.array([p[0] for p in pieces])
    which = np.searchsorted(starts, time[:-1], side="right") - 1
    volts = np.array([p[2] for p in pieces])[which]
    loads = np.array([p[3] for p in pieces])[which]
    history = integrate_motor(m, time, volts, load_torque=loads, clutch=np.ones(time.size - 1))
    ref = reference(m, pieces, time)
    for column, values in enumerate((history.current, history.speed, history.angle)):
        err = np.max(np.abs(values - ref[:, column]))
        assert err <= REFERENCE_RTOL * np.max(np.abs(ref[:, column])), column


def test_breakaway_torque_holds_the_shaft_below_it() -> None:
    tau_c = 0.5  # N m at the output shaft
    m = motor(breakaway=tau_c)
    # at rest the current settles at u/R: stuck while K_t u / R < tau_c
    u_hold = 0.9 * tau_c * R_M / m.torque_constant
    held = run(m, 0.2, u_hold, 0.0)
    np.testing.assert_array_equal(held.speed, 0.0)
    assert held.current[-1] == pytest.approx(u_hold / R_M, rel=CLOSED_FORM_RTOL)
    # above it the shaft breaks away and settles on the load line
    moving = run(m, 1.0, 1.1 * tau_c * R_M / m.torque_constant, 0.0)
    assert moving.speed[-1] == pytest.approx(
        steady_state(1.1 * tau_c * R_M / m.torque_constant, 0.0, m)[1], rel=CLOSED_FORM_RTOL
    )


def test_a_reversed_shaft_sticks_at_rest() -> None:
    tau_c = 0.5
    m = motor(breakaway=tau_c, viscous=0.05)
    # a reverse voltage whose stall torque K_t |u| / R is half the break-away torque
    u_back = -0.5 * tau_c * R_M / m.torque_constant
    time = np.linspace(0.0, 2.0, 2001)
    volts = np.where(time[:-1] < 0.5, U, u_back)
    history = integrate_motor(
        m, time, volts, load_torque=np.zeros(time.size - 1), clutch=np.ones(time.size - 1)
    )
    assert history.speed[500] > 50.0
    assert np.all(history.speed >= 0.0), "it stops at rest instead of reversing"
    assert history.speed[-1] == 0.0
    assert steady_state(u_back, 0.0, m)[1] < 0.0, "without stiction it would reverse"


def test_a_disengaged_clutch_transmits_no_load() -> None:
    m = motor()
    free = run(m, 1.0, U, T_N, clutch=0.0)
    np.testing.assert_allclose(free.speed, run(m, 1.0, U, 0.0).speed, rtol=1e-12, atol=0.0)


@pytest.mark.parametrize(
    ("field", "name"), [("resistance", "R_m"), ("inductance", "L_m"), ("viscous", "K_f")]
)
def test_bad_constants_name_the_parameter(field: str, name: str) -> None:
    with pytest.raises(SimulationError, match=f"parameter '{name}' must be"):
        motor(**{field: -1.0})
