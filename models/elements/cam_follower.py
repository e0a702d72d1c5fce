"""Elliptic cam driven by a roller follower (seed 001 eqs 16-21).

Semi-axes a > b of the cam, roller radius r, cam rotation theta from the major axis::

    (16) R = a b / sqrt(a^2 sin^2 theta + b^2 cos^2 theta)
    (17) alpha = pi - arctan((b^2/a^2) cot theta)        (the (90 deg, 180 deg) branch)
    (18/19) Gamma = -F R cos(alpha - theta) = F l(theta)
    (20) tan(theta + beta) = (R sin theta - r cos alpha) / (R cos theta + r sin alpha)
    (21) x_f = a + r - sqrt(R^2 + r^2 - 2 R r sin(theta - alpha))

On the (90, 180) deg branch of eq 17 the three are consistent: x_f(0) = 0, beta(0) = 0,
x_f(90 deg) = a - b, and the lever arm l peaks at a - b at theta* = arctan((b/a)^(3/2)). The
principal arctan branch would put the follower inside the cam (SEED_NOTES B 1.1). Eq 21 is
inverted for theta by Newton-Raphson with a bisection fallback.

References
----------
.. [1] Seed 001, eqs 16-21; SEED_NOTES B 1.1.
"""

from __future__ import annotations

import math

from numba import njit

THETA_TOLERANCE = 1e-14  # rad; Newton / bisection stop (about 6e-13 deg)
MAX_ITERATIONS = 200  # Newton converges in < 10 steps away from theta = 0, bisection in ~50


@njit(cache=True)
def cam_radius(theta: float, a: float, b: float) -> float:
    """Eq 16: polar radius R [m] of the ellipse at angle ``theta`` [rad]."""
    s, c = math.sin(theta), math.cos(theta)
    return a * b / math.sqrt(a * a * s * s + b * b * c * c)


@njit(cache=True)
def tangent_angle(theta: float, a: float, b: float) -> float:
    """Eq 17: alpha = pi - arctan((b/a)^2 cot theta) [rad], in [90, 180] deg for theta in [0, 90]."""
    k = (b / a) ** 2
    return math.pi - math.atan2(k * math.cos(theta), math.sin(theta))  # cot = cos/sin, safe at 0


@njit(cache=True)
def lever_arm(theta: float, a: float, b: float) -> float:
    """Eqs 18/19: l(theta) = -R cos(alpha - theta) [m], so that Gamma = F l."""
    return -cam_radius(theta, a, b) * math.cos(tangent_angle(theta, a, b) - theta)


@njit(cache=True)
def peak_lever_angle(a: float, b: float) -> float:
    """theta* = arctan((b/a)^(3/2)) [rad], where l(theta) peaks at a - b."""
    return math.atan((b / a) ** 1.5)


@njit(cache=True)
def output_angle(theta: float, a: float, b: float, r: float) -> float:
    """Eq 20: theta + beta [rad], the direction of the follower centre from the cam centre."""
    R = cam_radius(theta, a, b)
    alpha = tangent_angle(theta, a, b)
    return math.atan2(
        R * math.sin(theta) - r * math.cos(alpha), R * math.cos(theta) + r * math.sin(alpha)
    )


@njit(cache=True)
def cam_follower_displacement(theta: float, a: float, b: float, r: float) -> float:
    """Eq 21: follower displacement x_f [m] at cam angle ``theta`` [rad]."""
    R = cam_radius(theta, a, b)
    alpha = tangent_angle(theta, a, b)
    return a + r - math.sqrt(R * R + r * r - 2.0 * R * r * math.sin(theta - alpha))


@njit(cache=True)
def displacement_slope(theta: float, a: float, b: float, r: float) -> float:
    """d x_f / d theta [m/rad] of eq 21 (chain rule through eqs 16 and 17)."""
    s, c = math.sin(theta), math.cos(theta)
    R = cam_radius(theta, a, b)
    dR = -(R**3) * (a * a - b * b) * s * c / (a * a * b * b)
    k = (b / a) ** 2
    dalpha = k / (s * s + k * k * c * c)  # d/dtheta of eq 17
    phi = theta - tangent_angle(theta, a, b)
    root = math.sqrt(R * R + r * r - 2.0 * R * r * math.sin(phi))
    droot = (R * dR - r * dR * math.sin(phi) - R * r * math.cos(phi) * (1.0 - dalpha)) / root
    return -droot


@njit(cache=True)
def output_slope(theta: float, a: float, b: float, r: float) -> float:
    """d(theta + beta)/d theta [1] of eq 20 (chain rule through eqs 16 and 17)."""
    s, c = math.sin(theta), math.cos(theta)
    R = cam_radius(theta, a, b)
    dR = -(R**3) * (a * a - b * b) * s * c / (a * a * b * b)
    k = (b / a) ** 2
    alpha = tangent_angle(theta, a, b)
    dalpha = k / (s * s + k * k * c * c)
    num = R * s - r * math.cos(alpha)
    den = R * c + r * math.sin(alpha)
    dnum = dR * s + R * c + r * math.sin(alpha) * dalpha
    dden = dR * c - R * s + r * math.cos(alpha) * dalpha
    return (dnum * den - num * dden) / (num * num + den * den)


@njit(cache=True)
def _newton_bisection(target: float, which: int, a: float, b: float, r: float) -> float:
    """Theta in [0, 90 deg] where x_f (``which`` = 0) or theta + beta (1) equals ``target``.

    Newton-Raphson inside a bracket that every step shrinks; a Newton step that leaves the
    bracket (near theta = 0 the slope of x_f vanishes, x_f ~ theta^2) becomes a bisection.
    """
    lo, hi = 0.0, 0.5 * math.pi
    theta = 0.5 * (lo + hi)
    for _ in range(MAX_ITERATIONS):
        if which == 0:
            f = cam_follower_displacement(theta, a, b, r) - target
            slope = displacement_slope(theta, a, b, r)
        else:
            f = output_angle(theta, a, b, r) - target
            slope = output_slope(theta, a, b, r)
        if f > 0.0:
            hi = theta
        else:
            lo = theta
        step = theta - f / slope if slope > 0.0 else -1.0
        if not lo < step < hi:
            step = 0.5 * (lo + hi)
        if abs(step - theta) <= THETA_TOLERANCE or hi - lo <= THETA_TOLERANCE:
            return step
        theta = step
    return theta


@njit(cache=True)
def cam_angle(x_f: float, a: float, b: float, r: float) -> float:
    """Theta [rad] in [0, 90 deg] at follower displacement ``x_f`` [m] (eq 21 inverted).

    Displacements outside [0, a - b] return the bracket end (0 or 90 deg).
    """
    if x_f <= 0.0:
        return 0.0
    if x_f >= cam_follower_displacement(0.5 * math.pi, a, b, r):
        return 0.5 * math.pi
    return _newton_bisection(x_f, 0, a, b, r)


@njit(cache=True)
def cam_angle_at_output(angle: float, a: float, b: float, r: float) -> float:
    """Theta [rad] at which eq 20 gives theta + beta = ``angle`` [rad] (eq 20 inverted).

    theta + beta rises monotonically with theta on [0, 90 deg]; outside [0, 90 deg] the
    bracket end is returned.
    """
    if angle <= 0.0:
        return 0.0
    if angle >= output_angle(0.5 * math.pi, a, b, r):
        return 0.5 * math.pi
    return _newton_bisection(angle, 1, a, b, r)
