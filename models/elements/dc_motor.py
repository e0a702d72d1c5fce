"""A geared brushless DC motor behind an electromagnetic clutch (seed 004 eqs 13-14).

Referred to the gear's output shaft (where seed 004's Table III numbers are read), with
omega the output speed, J = N_m^2 J_m the rotor inertia seen there, T_d the load torque::

    u = R_m i + L_m di/dt + K_b omega                                          (13)
    J d omega/dt = K_t i - T_f - T_d
    T_f = K_t i - T_d   if stuck and |K_t i - T_d| < tau_c                      (14)
    T_f = K_f omega     otherwise

Eq 14 is applied as a stick-slip (Karnopp) law: the "stuck" case holds only while the shaft is
at rest. Applied to a turning shaft it would cancel every small net torque, so a motor would
never coast down; tau_c is read as the break-away torque. The shaft starts at rest; it sticks
again when its speed passes through zero with |K_t i - T_d| < tau_c.

Integrator: the electrical time constant L/R = 0.5 ms is stiff against the mechanical one
(J R / (K_b K_t), about 30 ms) and the thermal ones (seconds). With u and T_d held over a step
the slipping motor is a linear 2-state system, so each step is its exact solution (the 2 x 2
matrix exponential in closed form): unconditionally stable and exact for any step, with no
quasi-static approximation of the current. The load torque of a coupled load is frozen at the
step's mid-point by the caller (Heun), the only error; break-away and re-sticking are located at
step ends (first order in the step). The clutch transmits the load torque when engaged
(command 1) and none when disengaged (command 0); its own friction is neglected, as seed 004
does in its numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from models.errors import SimulationError

SERIES_SWITCH = 1e-4  # below this |lambda_1 - lambda_2| dt the exponential uses its series


@dataclass(frozen=True, kw_only=True)
class MotorConstants:
    """Output-referred motor constants: R [ohm], L [H], K_b [V s/rad], K_t [N m/A],
    J [kg m^2] (= N_m^2 J_m), K_f [N m s/rad], tau_c [N m]."""

    resistance: float
    inductance: float
    back_emf: float
    torque_constant: float
    inertia: float
    viscous: float
    breakaway: float

    def __post_init__(self) -> None:
        for name, value in (
            ("R_m", self.resistance),
            ("L_m", self.inductance),
            ("K_b", self.back_emf),
            ("K_t", self.torque_constant),
            ("J_m", self.inertia),
        ):
            if not (math.isfinite(value) and value > 0):
                raise SimulationError(f"dc motor: parameter '{name}' must be > 0, found {value!r}")
        for name, value in (("K_f", self.viscous), ("tau_c", self.breakaway)):
            if not (math.isfinite(value) and value >= 0):
                raise SimulationError(f"dc motor: parameter '{name}' must be >= 0, found {value!r}")

    @property
    def electrical_time_constant(self) -> float:
        """L / R [s]."""
        return self.inductance / self.resistance

    def args(self) -> tuple[float, ...]:
        """(R, L, K_b, K_t, J, K_f, tau_c): the constants as ``motor_step`` takes them."""
        return (
            self.resistance,
            self.inductance,
            self.back_emf,
            self.torque_constant,
            self.inertia,
            self.viscous,
            self.breakaway,
        )


@dataclass(frozen=True, kw_only=True)
class MotorHistory:
    """Motor states on the integration grid: current [A], output speed [rad/s], angle [rad]."""

    time: np.ndarray
    current: np.ndarray
    speed: np.ndarray
    angle: np.ndarray


def steady_state(voltage: float, load_torque: float, motor: MotorConstants) -> tuple[float, float]:
    """Steady (current [A], speed [rad/s]) of a turning motor at constant u and T_d, eq 13.

    From R i + K_b w = u and K_t i = K_f w + T_d.
    """
    R, K_b, K_t, K_f = motor.resistance, motor.back_emf, motor.torque_constant, motor.viscous
    det = R * K_f + K_b * K_t
    return (voltage * K_f + K_b * load_torque) / det, (K_t * voltage - R * load_torque) / det


def efficiency(voltage: float, load_torque: float, motor: MotorConstants) -> float:
    """Steady-state efficiency T_d w / (u i) [1] at constant u and T_d."""
    current, speed = steady_state(voltage, load_torque, motor)
    return load_torque * speed / (voltage * current)


def calibrate_viscous_friction(
    voltage: float,
    no_load_speed: float,
    rated_torque: float,
    *,
    rated_current: float,
    resistance: float,
) -> tuple[float, float]:
    """(K, K_f) with K_b = K_t = K so that the motor runs at ``no_load_speed`` [rad/s] unloaded
    and draws ``rated_current`` [A] at ``rated_torque`` [N m] (SEED_NOTES A 3.3, viscous case).

    Unloaded K i_0 = K_f w_0 and u = R i_0 + K w_0; rated K I_N = T_N + K_f w_N and
    u = R I_N + K w_N. Eliminating i_0, w_N and K_f leaves one linear equation in K.
    """
    u, w0, R = voltage, no_load_speed, resistance
    head = u - R * rated_current  # K w_N
    k = (u * head + R * w0 * rated_torque) / (w0 * u)
    return k, (k * rated_current - rated_torque) * k / head


@njit(cache=True)
def _propagators(a11, a12, a21, a22, dt):
    """(c0, c1) with exp(A dt) = c0 I + c1 A for the 2 x 2 matrix A (Cayley-Hamilton)."""
    s = 0.5 * (a11 + a22)
    det = a11 * a22 - a12 * a21
    disc = s * s - det
    if disc > 0.0:
        q = math.sqrt(disc)
        lam2 = s - q if s < 0.0 else s + q  # the larger in magnitude, without cancellation
        lam1 = det / lam2
        if abs(lam1 - lam2) * dt > SERIES_SWITCH:
            e1, e2 = math.exp(lam1 * dt), math.exp(lam2 * dt)
            return (lam1 * e2 - lam2 * e1) / (lam1 - lam2), (e1 - e2) / (lam1 - lam2)
    elif disc < 0.0:
        omega = math.sqrt(-disc)
        if omega * dt > SERIES_SWITCH:
            c1 = math.exp(s * dt) * math.sin(omega * dt) / omega
            return math.exp(s * dt) * math.cos(omega * dt) - s * c1, c1
    # (nearly) repeated eigenvalue s: exp(A dt) = e^{s dt} [(1 - s dt) I + dt A] + O(disc dt^3)
    x = disc * dt * dt
    c1 = math.exp(s * dt) * dt * (1.0 + x / 6.0)
    return math.exp(s * dt) * (1.0 + x / 2.0) - s * c1, c1


@njit(cache=True)
def _slip_step(i, w, u, T_d, dt, R, L, K_b, K_t, J, K_f):
    """Exact step of the slipping motor, x' = A x + b, x = (i, w): (i, w, integral of w)."""
    a11, a12, a21, a22 = -R / L, -K_b / L, K_t / J, -K_f / J
    det = R * K_f + K_b * K_t
    i_eq = (u * K_f + K_b * T_d) / det
    w_eq = (K_t * u - R * T_d) / det
    c0, c1 = _propagators(a11, a12, a21, a22, dt)
    di, dw = i - i_eq, w - w_eq
    # x(dt) = x_eq + exp(A dt)(x0 - x_eq)
    ei = (c0 + c1 * a11) * di + c1 * a12 * dw
    ew = c1 * a21 * di + (c0 + c1 * a22) * dw
    # integral of w: w_eq dt + [A^-1 (exp(A dt) - I)(x0 - x_eq)]_w
    det_a = a11 * a22 - a12 * a21
    angle = w_eq * dt + (-a21 * (ei - di) + a11 * (ew - dw)) / det_a
    return i_eq + ei, w_eq + ew, angle


@njit(cache=True)
def motor_step(i, w, stuck, u, T_d, dt, R, L, K_b, K_t, J, K_f, tau_c):
    """One step of eqs 13-14 with u [V] and T_d [N m] held: (i, w, angle increment, stuck)."""
    if stuck:
        # at rest there is no back-EMF: L di/dt = u - R i, exactly
        i_rest = u / R + (i - u / R) * math.exp(-R * dt / L)
        if abs(K_t * i_rest - T_d) < tau_c:
            return i_rest, 0.0, 0.0, True
        w = 0.0  # breaks away: the step is redone slipping from rest
    i_new, w_new, angle = _slip_step(i, w, u, T_d, dt, R, L, K_b, K_t, J, K_f)
    if tau_c > 0.0 and w_new * w < 0.0 and abs(K_t * i_new - T_d) < tau_c:
        return i_new, 0.0, angle, True  # passes through rest and the net torque cannot free it
    return i_new, w_new, angle, False


@njit(cache=True)
def _integrate(time, voltage, load, engaged, args, i_out, w_out, angle_out):
    R, L, K_b, K_t, J, K_f, tau_c = args
    i, w, angle, stuck = 0.0, 0.0, 0.0, True
    i_out[0], w_out[0], angle_out[0] = i, w, angle
    for k in range(time.size - 1):
        T_d = load[k] if engaged[k] else 0.0
        i, w, da, stuck = motor_step(
            i, w, stuck, voltage[k], T_d, time[k + 1] - time[k], R, L, K_b, K_t, J, K_f, tau_c
        )
        angle += da
        i_out[k + 1], w_out[k + 1], angle_out[k + 1] = i, w, angle


def integrate_motor(
    motor: MotorConstants,
    time: np.ndarray,
    voltage: np.ndarray,
    *,
    load_torque: np.ndarray,
    clutch: np.ndarray,
) -> MotorHistory:
    """Step the motor from rest over the grid ``time`` [s]; ``voltage[n]`` [V], ``load_torque[n]``
    [N m] (output-referred) and ``clutch[n]`` (1 engaged, 0 disengaged) hold over
    [time[n], time[n+1]). A disengaged clutch transmits no load torque.
    """
    n = time.size
    current, speed, angle = np.empty(n), np.empty(n), np.empty(n)
    _integrate(
        np.ascontiguousarray(time, dtype=np.float64),
        np.ascontiguousarray(voltage, dtype=np.float64),
        np.ascontiguousarray(load_torque, dtype=np.float64),
        np.ascontiguousarray(clutch, dtype=np.float64) > 0.5,
        motor.args(),
        current,
        speed,
        angle,
    )
    if not np.all(np.isfinite(speed)):
        raise SimulationError("dc motor: speed became non-finite; check R_m, L_m and J_m")
    return MotorHistory(time=time, current=current, speed=speed, angle=angle)
