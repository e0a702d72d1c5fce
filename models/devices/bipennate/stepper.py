"""Compiled time stepper of the bipennate rotary actuator's spring (seed 001 eqs 1-15).

One spring stands for all N_s (they share current, geometry and load). Per step of the grid:

1. an exact exponential step of the heat balance eq 14 at frozen power,
   rho A c_p dT/dt = I^2 rho_e(xi)/A - h pi d (T - T_inf);
2. the kinetics (eqs 11-13 with the ratchet and turning-point memory) solved implicitly
   together with the mechanical closure and the latent heat rho A dH dxi/dt: one monotone
   scalar equation in xi, so neither the stress feedback nor the latent heat overshoots;
3. a step that transforms is redone with the Joule power at the mean fraction (Heun).

Mechanical closures (SEED_NOTES B 1.1):

- blocked: the follower is held, L = L_inst, and eq 10 gives tau explicitly;
- free: the follower pulls the cam against a constant force F_pre, so
  tau(s) = K 8 D F_pre / (pi d^3 N_s cos alpha_p) and eq 10 meet at one s = sin alpha
  (eq 10 minus the load rises monotonically in s). The close-wound memorised coil is taken as
  solid: s never goes below sin alpha_0, and on that stop eq 10 gives tau.

Latent heat released at a constant rate over a step relaxes like the rest of the temperature
(the wire stepper's treatment, models.elements.wire), which keeps the scheme second order.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from models.constitutive.elahinia_ahmadian import branch_fraction, reanchor
from models.constitutive.shear_law import shear_stress
from models.elements.cam_follower import cam_angle, output_angle
from models.elements.spring_large import (
    coil_diameter,
    cos_pennation,
    follower_displacement,
    spring_length_from_sine,
    stress_factor,
    surface_shear_strain,
)
from models.roots import illinois
from models.thermal import current_power, exponential_step

XI_TOLERANCE = 1e-13  # |residual| bound of the kinetics solve; its slope in xi is >= 1
SINE_TOLERANCE = 1e-15  # width at which the free-test equilibrium solve in sin(alpha) stops
START_THRESHOLD = 1e-15  # a branch must move xi by more than this to count as transforming
MAX_ITERATIONS = 200  # Illinois converges in ~10-20 steps, bisection in ~50
SINE_MAX = 0.999  # sin(87.4 deg): the free spring never opens that far (eq 9 strain ~5 there)
BLOCKED, FREE = 0, 1
# positions in the constants array the compiled kernel receives
(AS, AF, MS, MF, CA_T, CM_T, GA, GM, GAMMA_L, THETA, TAU_INST, AMBIENT, D_WIRE, D0, ALPHA0,
 N_COILS, NU, S_INST, S_STOP, N_SPRINGS, F_PRE, L_INST, ALPHA_P_INST, W_OFFSET, WAHL) = range(25)  # fmt: skip
N_CONSTANTS = 25


@njit(cache=True)
def _model_stress(s, xi, dT, c):
    """Eq 10 at s = sin alpha (strain from eq 9)."""
    gamma = surface_shear_strain(s, c[D_WIRE], c[D0], c[ALPHA0], c[NU])
    return shear_stress(gamma, xi, dT, c[TAU_INST], c[GAMMA_L], c[GA], c[GM], c[THETA])


@njit(cache=True)
def load_stress(s, c):
    """Shear stress [Pa] that carries F_pre on the follower at s = sin alpha (eqs 6, 15)."""
    L = spring_length_from_sine(s, c[N_COILS], c[D0], c[ALPHA0], c[D_WIRE])
    D = coil_diameter(math.asin(s), c[D0], c[ALPHA0])
    per_spring = c[F_PRE] / (c[N_SPRINGS] * cos_pennation(L, c[W_OFFSET]))
    return stress_factor(D, c[D_WIRE], c[WAHL] > 0.5) * per_spring


@njit(cache=True)
def closure(test, xi, dT, c):
    """(tau [Pa], s = sin alpha) of the spring at fraction ``xi`` and dT = T - T_inf."""
    if test == BLOCKED:
        return _model_stress(c[S_INST], xi, dT, c), c[S_INST]
    lo, hi = c[S_STOP], SINE_MAX
    f_lo = _model_stress(lo, xi, dT, c) - load_stress(lo, c)
    if f_lo >= 0.0:  # on the solid stop: eq 10 at the memorised coil gives the stress
        return f_lo + load_stress(lo, c), lo
    f_hi = _model_stress(hi, xi, dT, c) - load_stress(hi, c)
    side = 0
    s = lo
    for _ in range(MAX_ITERATIONS):  # Illinois on the monotone equilibrium residual
        s = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        if not lo < s < hi:
            s = 0.5 * (lo + hi)
        f = _model_stress(s, xi, dT, c) - load_stress(s, c)
        if f < 0.0:
            lo, f_lo = s, f
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = s, f
            if side == 1:
                f_lo *= 0.5
            side = 1
        if hi - lo <= SINE_TOLERANCE or f == 0.0:
            break
    return load_stress(s, c), s


@njit(cache=True)
def _residual(z, heating, p, c, test):
    """z - xi_eq(T(z), tau(z)), T(z) = T_pred + latent (z - xi): slope >= 1 in z;
    p = (xi, T_pred, latent, memory)."""
    xi, T_pred, latent, memory = p
    T = T_pred + latent * (z - xi)
    tau = closure(test, z, T - c[AMBIENT], c)[0]
    eq = branch_fraction(heating, T, tau, memory, c[AS], c[AF], c[MS], c[MF], c[CA_T], c[CM_T])
    return z - eq


@njit(cache=True)
def _solve(heating, lo, hi, xi, T_pred, latent, memory, c, test):
    """Root of the monotone kinetics residual on [lo, hi] (Illinois: models.roots)."""
    p = (xi, T_pred, latent, memory)
    return illinois(_residual, lo, hi, heating, p, c, test, XI_TOLERANCE, MAX_ITERATIONS)


@njit(cache=True)
def _kinetics(heating, xi, T_pred, latent, xi_h, xi_c, c, test):
    """(xi, T, xi_h, xi_c) after a step whose thermal prediction (frozen xi) is T_pred.

    ``xi_h`` and ``xi_c`` are the xi_0 of the heating (eq 11) and cooling (eq 12) branches.
    """
    memory = xi_h if heating else xi_c
    tau = closure(test, xi, T_pred - c[AMBIENT], c)[0]
    eq = branch_fraction(heating, T_pred, tau, memory, c[AS], c[AF], c[MS], c[MF], c[CA_T], c[CM_T])
    if heating and eq < xi - START_THRESHOLD:
        z = _solve(True, 0.0, xi, xi, T_pred, latent, memory, c, test)
    elif not heating and eq > xi + START_THRESHOLD:
        z = _solve(False, xi, 1.0, xi, T_pred, latent, memory, c, test)
    else:
        return xi, T_pred, xi_h, xi_c  # the ratchet holds xi
    T = T_pred + latent * (z - xi)
    tau = closure(test, z, T - c[AMBIENT], c)[0]
    other = reanchor(heating, z, T, tau, c[AS], c[AF], c[MS], c[MF], c[CA_T], c[CM_T])
    if heating:
        return z, T, xi_h, other
    return z, T, other, xi_c


@njit(cache=True)
def _target(current, xi, c_thermal):
    """Steady temperature [degC] at frozen xi: T_inf + I^2 rho_e(xi) / (A h pi d) (eq 14)."""
    ambient, r_austenite, r_martensite, h_perimeter = c_thermal
    r = r_martensite * xi + r_austenite * (1.0 - xi)  # ohm/m, rule of mixtures
    return ambient + current_power(current, r) / h_perimeter


@njit(cache=True)
def integrate(test, time, current, c, c_thermal, tau_th, latent, T_out, xi_out, tau_out, s_out):
    """Fill T, xi, tau, s = sin alpha over the grid ``time``; ``current[k]`` holds over step k.

    ``c_thermal`` = (T_inf, rho_eA/A, rho_eM/A, h pi d); ``tau_th`` = rho c_p d / (4 h) [s];
    ``latent`` = dH / c_p [K]. The spring starts installed, at T_inf, fully martensite.
    """
    T, xi, xi_h, xi_c = c[AMBIENT], 1.0, 1.0, 1.0
    tau, s = closure(test, xi, 0.0, c)
    T_out[0], xi_out[0], tau_out[0], s_out[0] = T, xi, tau, s
    for k in range(time.size - 1):
        dt = time[k + 1] - time[k]
        decay = math.exp(-dt / tau_th)
        latent_step = latent * (1.0 - decay) * tau_th / dt  # share of a steady release left
        heating = current[k] != 0.0
        T_pred = exponential_step(T, _target(current[k], xi, c_thermal), decay)
        step = _kinetics(heating, xi, T_pred, latent_step, xi_h, xi_c, c, test)
        if step[0] != xi:  # transforming: power at the mean fraction (Heun)
            T_pred = exponential_step(
                T, _target(current[k], 0.5 * (xi + step[0]), c_thermal), decay
            )
            step = _kinetics(heating, xi, T_pred, latent_step, xi_h, xi_c, c, test)
        xi, T, xi_h, xi_c = step
        tau, s = closure(test, xi, T - c[AMBIENT], c)
        T_out[k + 1], xi_out[k + 1], tau_out[k + 1], s_out[k + 1] = T, xi, tau, s


def run(
    test: int,
    time: np.ndarray,
    current: np.ndarray,
    *,
    constants: np.ndarray,
    thermal: tuple[float, float, float, float],
    tau_th: float,
    latent: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Temperature [degC], xi [1], tau [Pa] and sin(alpha) [1] of one test over the grid."""
    n = time.size
    out = tuple(np.empty(n) for _ in range(4))
    integrate(
        test,
        np.ascontiguousarray(time, dtype=np.float64),
        np.ascontiguousarray(current, dtype=np.float64),
        np.ascontiguousarray(constants, dtype=np.float64),
        thermal,
        tau_th,
        latent,
        *out,
    )
    return out


@njit(cache=True)
def free_kinematics(s, c, a, b, r):
    """Follower displacement x_f [m] (eq 15), cam angle theta [rad] (eq 21 inverted) and
    theta + beta [rad] (eq 20) along a free-test history of s = sin alpha."""
    n = s.size
    x_f, theta, angle = np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        L = spring_length_from_sine(s[k], c[N_COILS], c[D0], c[ALPHA0], c[D_WIRE])
        x_f[k] = follower_displacement(L, c[L_INST], c[ALPHA_P_INST])
        theta[k] = cam_angle(x_f[k], a, b, r)
        angle[k] = output_angle(theta[k], a, b, r)
    return x_f, theta, angle
