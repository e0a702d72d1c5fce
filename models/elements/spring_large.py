"""Large-deformation helical SMA spring and its bipennate installation (seed 001 eqs 1-9, 15).

Notation of SEED_NOTES B 1.1: subscript 0 is the unloaded, memorised coil (mean diameter D_0,
pitch angle alpha_0), "inst" the installed, pre-stretched state. The number of active coils n
and the wire length l = n pi D_0 / cos alpha_0 stay constant while the pitch angle alpha and
the coil diameter D = D_0 cos alpha / cos alpha_0 change::

    (2) L = n (pi D tan alpha + d) = l sin alpha + n d
    (4) x = L_0 - L = l (sin alpha_0 - sin alpha)              (x < 0: extension)
    (5) alpha = arcsin(sin alpha_0 - x cos alpha_0 / (pi n D_0))
    (1) x = -(8 n D^3 / (d^4 cos alpha)) (cos^2 alpha / G + 2 sin^2 alpha / E) F,  E = 2G(1+nu)
    (6) tau = K 8 F D / (pi d^3),  K = 1 (SEED_NOTES) or the Wahl factor (option)
    (7) x = -(n pi D_0^2 cos alpha / (G d cos^2 alpha_0)) ((1 + nu cos^2 alpha)/(1+nu)) tau
    (9) gamma = d (1+nu) cos alpha_0 (sin alpha - sin alpha_0) / (D_0 cos alpha (1 + nu cos^2 alpha))

Pennation (eq 15 with its constraint): the fixed anchor sits at lateral offset w, so
L sin alpha_p = L_inst sin alpha_p,inst = w, and the follower moves by
x_f = L_inst cos alpha_p,inst - L cos alpha_p; N_s springs pull it with N_s F cos alpha_p.

Scalar functions, compiled with numba for the device stepper.

References
----------
.. [1] Seed 001, eqs 1-9 and 15; SEED_NOTES B 1.1.
"""

from __future__ import annotations

import math

from numba import njit

SINE_TOLERANCE = 1e-15  # bisection on sin(alpha) stops at this width (rounding level)


@njit(cache=True)
def wire_length(n: float, D0: float, alpha0: float) -> float:
    """l = n pi D_0 / cos alpha_0 [m]: the wire length of the coil, constant."""
    return n * math.pi * D0 / math.cos(alpha0)


@njit(cache=True)
def coil_diameter(alpha: float, D0: float, alpha0: float) -> float:
    """D = D_0 cos alpha / cos alpha_0 [m] at pitch angle ``alpha`` [rad]."""
    return D0 * math.cos(alpha) / math.cos(alpha0)


@njit(cache=True)
def spring_length(alpha: float, n: float, D0: float, alpha0: float, d: float) -> float:
    """Eq 2: L = n (pi D tan alpha + d) [m]."""
    return n * (math.pi * coil_diameter(alpha, D0, alpha0) * math.tan(alpha) + d)


@njit(cache=True)
def spring_length_from_sine(s: float, n: float, D0: float, alpha0: float, d: float) -> float:
    """Eq 2 in its second form: L = l sin alpha + n d [m], ``s`` = sin alpha."""
    return wire_length(n, D0, alpha0) * s + n * d


@njit(cache=True)
def deflection(alpha: float, n: float, D0: float, alpha0: float) -> float:
    """Eq 4: x = L_0 - L = l (sin alpha_0 - sin alpha) [m]; negative when stretched."""
    return wire_length(n, D0, alpha0) * (math.sin(alpha0) - math.sin(alpha))


@njit(cache=True)
def pitch_angle(x: float, n: float, D0: float, alpha0: float) -> float:
    """Eq 5: the pitch angle [rad] at deflection ``x`` [m] (inverse of eq 4)."""
    return math.asin(math.sin(alpha0) - x * math.cos(alpha0) / (math.pi * n * D0))


@njit(cache=True)
def wahl_factor(index: float) -> float:
    """K_W = (4C - 1)/(4C - 4) + 0.615/C for the spring index C = D/d."""
    return (4.0 * index - 1.0) / (4.0 * index - 4.0) + 0.615 / index


@njit(cache=True)
def stress_factor(D: float, d: float, wahl: bool) -> float:
    """Eq 6: tau / F [1/m^2] = K 8 D / (pi d^3), K = K_W(D/d) if ``wahl`` else 1."""
    k = wahl_factor(D / d) if wahl else 1.0
    return k * 8.0 * D / (math.pi * d**3)


@njit(cache=True)
def deflection_from_force(
    F: float, alpha: float, n: float, D0: float, alpha0: float, d: float, G: float, nu: float
) -> float:
    """Eq 1: deflection x [m] of the coil at pitch ``alpha`` under axial force F [N]."""
    D = coil_diameter(alpha, D0, alpha0)
    E = 2.0 * G * (1.0 + nu)
    c, s = math.cos(alpha), math.sin(alpha)
    return -(8.0 * n * D**3 / (d**4 * c)) * (c * c / G + 2.0 * s * s / E) * F


@njit(cache=True)
def deflection_from_stress(
    tau: float, alpha: float, n: float, D0: float, alpha0: float, d: float, G: float, nu: float
) -> float:
    """Eq 7: deflection x [m] of the coil at pitch ``alpha`` under surface shear stress tau [Pa]."""
    c, c0 = math.cos(alpha), math.cos(alpha0)
    return (
        -(n * math.pi * D0 * D0 * c / (G * d * c0 * c0)) * ((1.0 + nu * c * c) / (1.0 + nu)) * tau
    )


@njit(cache=True)
def surface_shear_strain(s: float, d: float, D0: float, alpha0: float, nu: float) -> float:
    """Eq 9: total surface shear strain [1] at ``s`` = sin alpha."""
    c2 = 1.0 - s * s
    return (
        d
        * (1.0 + nu)
        * math.cos(alpha0)
        * (s - math.sin(alpha0))
        / (D0 * math.sqrt(c2) * (1.0 + nu * c2))
    )


@njit(cache=True)
def sine_at_strain(gamma: float, d: float, D0: float, alpha0: float, nu: float) -> float:
    """sin alpha at which eq 9 gives ``gamma`` (eq 9 rises monotonically in sin alpha).

    Bisection on (-1, 1): the strain runs to infinity as alpha -> 90 deg.
    """
    lo, hi = -0.999999, 0.999999
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if surface_shear_strain(mid, d, D0, alpha0, nu) < gamma:
            lo = mid
        else:
            hi = mid
        if hi - lo <= SINE_TOLERANCE:
            break
    return 0.5 * (lo + hi)


@njit(cache=True)
def cos_pennation(L: float, w: float) -> float:
    """cos alpha_p from the constraint L sin alpha_p = w (eq 15); L > w is required."""
    q = w / L
    return math.sqrt(1.0 - q * q)


@njit(cache=True)
def follower_displacement(L: float, L_inst: float, alpha_p_inst: float) -> float:
    """Eq 15: x_f = L_inst cos alpha_p,inst - L cos alpha_p [m], with L sin alpha_p = w."""
    w = L_inst * math.sin(alpha_p_inst)
    return L_inst * math.cos(alpha_p_inst) - L * cos_pennation(L, w)
