"""The compiled kinetics step of the wire stepper (``models.elements.wire``).

The load closure gives the stress at (xi, T - T_amb) for each load (dead weight, bias spring,
blocked) and its slope in xi; ``moving_branch`` tells which branch of the Liang-Rogers kinetics
(models.constitutive.liang_rogers) moves xi at the step's thermal prediction. On a moving branch
the kinetics, the load closure and the latent heat are one monotone scalar equation in xi,
solved by Halley's method from the last step's change of xi (the corrector from the predictor's
root), bisecting whenever a step leaves the bracket: 1-3 residual evaluations per solve on the
seed cycle.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from models.constitutive.liang_rogers import (
    cooling_base_through,
    cooling_shape,
    heating_amplitude_through,
    heating_shape,
)

START_THRESHOLD = 1e-15  # a branch must move xi by more than this to count as transforming
MAX_ITERATIONS = 200  # of the kinetics solve; Halley takes 1-3, bisection ~45
LOAD_CODES = {"dead_weight": 0, "bias_spring": 1, "blocked": 2}
# positions in the constants array the compiled kernels receive
(AS, AF, MS, MF, CA, CM, EA, EM, EPS_L, THETA, SIGMA0, EPS_INST, KAPPA, AMBIENT) = range(14)


@njit(cache=True)
def wire_stress(code: int, xi: float, dT: float, c: np.ndarray) -> float:
    return wire_stress_and_slope(code, xi, dT, 0.0, c)[0]


@njit(cache=True)
def wire_stress_and_slope(code, xi, dT, latent, c):
    """Stress [Pa] at (xi, T - T_amb) and its derivative in xi when T moves by latent per xi."""
    if code == 0:  # dead weight
        return c[SIGMA0], 0.0
    de = c[EM] - c[EA]
    e = c[EA] + xi * de
    if code == 1:
        # sigma = E(eps - eps_L xi) + Theta dT  and  sigma = sigma0 + kappa (eps_inst - eps)
        s = c[SIGMA0] + c[KAPPA] * c[EPS_INST]
        sigma = (e * (s - c[KAPPA] * c[EPS_L] * xi) + c[KAPPA] * c[THETA] * dT) / (e + c[KAPPA])
        d_num = de * (s - c[KAPPA] * c[EPS_L] * xi) - e * c[KAPPA] * c[EPS_L]
        return sigma, (d_num + c[KAPPA] * c[THETA] * latent - sigma * de) / (e + c[KAPPA])
    strain = c[EPS_INST] - c[EPS_L] * xi  # blocked
    return e * strain + c[THETA] * dT, de * strain - e * c[EPS_L] + c[THETA] * latent


@njit(cache=True, inline="always")
def moving_branch(xi, T_pred, sigma_pred, xi_h, xi_a, c):
    """(1, candidate) heating, (-1, candidate) cooling or (0, xi): which branch moves xi.

    The candidate is the branch value at the frozen (xi, sigma_pred); with xi it brackets the
    root, as stress feedback and latent heat only hold the transformation back.
    """
    heating_candidate = xi_h * heating_shape(T_pred - sigma_pred / c[CA], c[AS], c[AF])
    if heating_candidate < xi - START_THRESHOLD:
        return 1, heating_candidate
    cooling_candidate = xi_a + (1.0 - xi_a) * cooling_shape(
        T_pred - sigma_pred / c[CM], c[MS], c[MF]
    )
    if cooling_candidate > xi + START_THRESHOLD:
        return -1, cooling_candidate
    return 0, xi


@njit(cache=True)
def solve_kinetics(xi, T_pred, latent, xi_h, xi_a, guess, tolerance, c, code):
    """(xi, T, sigma, xi_h, xi_A) after a step whose thermal prediction (frozen xi) is T_pred.

    ``latent`` [K] is the temperature change per unit change of xi within the step; xi_h and
    xi_A are the branch memory (models.constitutive.liang_rogers); ``guess`` starts the solve.
    """
    sigma_pred = wire_stress(code, xi, T_pred - c[AMBIENT], c)
    branch, candidate = moving_branch(xi, T_pred, sigma_pred, xi_h, xi_a, c)
    if branch == 0:
        return xi, T_pred, sigma_pred, xi_h, xi_a
    return solve_transformation(
        branch, candidate, xi, T_pred, latent, xi_h, xi_a, guess, tolerance, c, code
    )


@njit(cache=True)
def solve_transformation(
    branch, candidate, xi, T_pred, latent, xi_h, xi_a, guess, tolerance, c, code
):
    """solvesolve_kinetics on a branch that moves xi (``branch`` and ``candidate`` from moving_branch)."""
    if branch == 1:  # heating: the residual is increasing in z on [candidate, xi]
        z = _solve(True, candidate, xi, guess, tolerance, xi, T_pred, latent, xi_h, c, code)
    else:
        z = _solve(False, xi, candidate, guess, tolerance, xi, T_pred, latent, xi_a, c, code)
    T = T_pred + latent * (z - xi)
    sigma = wire_stress(code, z, T - c[AMBIENT], c)
    if branch == 1:  # re-anchor the other branch through the new state
        return z, T, sigma, xi_h, cooling_base_through(z, T - sigma / c[CM], c[MS], c[MF])
    return z, T, sigma, heating_amplitude_through(z, T - sigma / c[CA], c[AS], c[AF]), xi_a


@njit(cache=True)
def _cosine_step(x, start, finish):
    """(f, df/dx, d2f/dx2) of f = 1 at or below start, 0 at or above finish, cosine between.

    heating_shape(x, As, Af) is f(x, As, Af) and cooling_shape(x, Ms, Mf) is f(x, Mf, Ms).
    """
    if x <= start:
        return 1.0, 0.0, 0.0
    if x >= finish:
        return 0.0, 0.0, 0.0
    rate = math.pi / (finish - start)
    phase = math.pi * (x - start) / (finish - start)
    cos = math.cos(phase)
    return 0.5 * (cos + 1.0), -0.5 * rate * math.sin(phase), -0.5 * rate * rate * cos


@njit(cache=True)
def _residual(z, heating, xi, T_pred, latent, memory, c, code):
    """(r, dr/dz, ~d2r/dz2): r = z - branch(T(z) - sigma(z)/C), T(z) = T_pred + latent (z - xi).

    The branch falls (heating) or rises (cooling) with T - sigma/C, which rises with z, so
    dr/dz >= 1. The curvature leaves out the stress's own (exact for a dead weight): it only
    steers Halley's step.
    """
    t = T_pred + latent * (z - xi)
    s, ds = wire_stress_and_slope(code, z, t - c[AMBIENT], latent, c)
    if heating:
        f, df, d2f = _cosine_step(t - s / c[CA], c[AS], c[AF])
        dx = latent - ds / c[CA]
        return z - memory * f, 1.0 - memory * df * dx, -memory * d2f * dx * dx
    f, df, d2f = _cosine_step(t - s / c[CM], c[MF], c[MS])
    dx = latent - ds / c[CM]
    amplitude = 1.0 - memory
    return z - (memory + amplitude * f), 1.0 - amplitude * df * dx, -amplitude * d2f * dx * dx


@njit(cache=True)
def _solve(heating, lo, hi, guess, tolerance, xi, T_pred, latent, memory, c, code):
    """Root of the monotone residual on [lo, hi] (residual(lo) <= 0 <= residual(hi)).

    Halley from ``guess`` (clamped to the bracket), bisecting whenever a step leaves the
    bracket, which every evaluation narrows. The residual's slope is at least 1, so
    |residual(z)| <= ``tolerance`` bounds the error in z by the same amount; a root on the
    candidate's end is returned exactly.
    """
    end = lo if heating else hi  # the candidate's end, where the root may sit exactly
    z = min(max(guess, lo), hi)
    for _ in range(MAX_ITERATIONS):
        f, slope, curvature = _residual(z, heating, xi, T_pred, latent, memory, c, code)
        if abs(f) <= tolerance:
            if abs(z - end) <= tolerance and _root_at(
                end, heating, xi, T_pred, latent, memory, c, code
            ):
                return end
            return z
        if f < 0.0:
            lo = z
        else:
            hi = z
        z -= 2.0 * f * slope / (2.0 * slope * slope - f * curvature)  # Halley's step
        if not lo < z < hi:
            z = 0.5 * (lo + hi)
    return z


@njit(cache=True)
def _root_at(end, heating, xi, T_pred, latent, memory, c, code):
    """Whether the root is exactly the candidate's end (a saturated branch, or no feedback).

    Landing on it exactly matters: the next step compares xi with the branch exactly, and a
    sliver left to transform would re-anchor the memory at another state.
    """
    f = _residual(end, heating, xi, T_pred, latent, memory, c, code)[0]
    return f >= 0.0 if heating else f <= 0.0
