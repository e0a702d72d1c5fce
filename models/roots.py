"""Bracketed root of a monotone scalar residual by the Illinois method, compiled with numba.

Regula falsi on a bracket [lo, hi] with residual(lo) < 0 < residual(hi), the stale end's
residual halved when the same end moves twice (the Illinois modification), bisecting whenever
the secant leaves the bracket. Used by the kinetics solves of the steppers
(``models.devices.bipennate.stepper``, ``models.elements.snake_joint``).

Every residual has one signature, ``residual(z, heating, p, c, code)``: the branch (a bool), a
tuple of floats, the caller's constants array and an integer code; each stepper's kinetics
residual fits it. Only floats travel in the tuple: an array inside it costs reference counting
on every evaluation (about 6 % of the blocked bipennate run, measured).

``illinois`` is inlined into its callers (``inline="always"``) and not cached itself: a cached
function that takes a jitted function as an argument gets a new cache key in every process
(issue 11), and one that passes it to a compiled (not inlined) function cannot be cached at all
(numba: "uses dynamic globals"). Inlined, it is compiled and cached with each cached caller.
"""

from __future__ import annotations

from numba import njit


@njit(inline="always")
def illinois(residual, lo, hi, heating, p, c, code, tolerance, max_iterations):
    """Root of the increasing ``residual(z, heating, p, c, code)`` on [lo, hi].

    An end whose residual already has the root's sign (``residual(lo) >= 0`` or
    ``residual(hi) <= 0``) is returned as it is. Otherwise the iteration stops at the first z
    with ``|residual(z)| <= tolerance``, or after ``max_iterations`` steps (the last z).
    """
    f_lo = residual(lo, heating, p, c, code)
    f_hi = residual(hi, heating, p, c, code)
    if f_lo >= 0.0:
        return lo
    if f_hi <= 0.0:
        return hi
    side, z = 0, lo
    for _ in range(max_iterations):
        z = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        if not lo < z < hi:
            z = 0.5 * (lo + hi)
        f = residual(z, heating, p, c, code)
        if abs(f) <= tolerance:
            return z
        if f < 0.0:
            lo, f_lo = z, f
            if side == -1:
                f_hi *= 0.5
            side = -1
        else:
            hi, f_hi = z, f
            if side == 1:
                f_lo *= 0.5
            side = 1
    return z
