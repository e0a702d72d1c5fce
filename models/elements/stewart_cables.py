"""Cable-suspended Stewart module of seed 002: a bending column and three cables.

The column is an inextensible circular arc of length h, bending angle phi and bending-plane
azimuth theta (SEED_NOTES B 2.1). Its radius is rho = h / phi and the upper-platform centre is::

    p = (rho (1 - cos phi) cos theta, rho (1 - cos phi) sin theta, rho sin phi)

Nodes A_i = B_i = r (cos psi_i, sin psi_i, 0), psi = 90, -30, 210 deg (node 1 at (0, r)).
Straight cables have l_i = ||p + R B_i - A_i|| (paper eq 2 in vector form) with one of:

- ``euler``: R = R_y(beta) R_x(alpha), beta = arctan(tan phi cos theta),
  alpha = -arcsin(sin phi sin theta) (the eq 1 fix: the platform normal is the arc tangent);
- ``euler_tan``: the printed eq 1 with its division read as a product, the small-angle variant
  tan beta = tan phi cos theta, tan alpha = -tan phi sin theta;
- ``torsion_free``: rotation by phi about the axis (-sin theta, cos theta, 0) (no twist).

``guided`` cables run through the spacer discs along the column: l_i = h - r phi cos(psi_i - theta).

``bending_from_lengths`` inverts any of them for (phi, theta) by Levenberg-Marquardt on
(phi cos theta, phi sin theta), which is smooth through the straight pose, started from the
guided model's exact inverse.

References
----------
.. [1] Seed 002, "On the soft origami robots with shape memory alloys artificial muscles",
   eqs 1-2; SEED_NOTES B 2.1.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares

from models.errors import SetupError, SimulationError

NODE_ANGLES = np.deg2rad([90.0, -30.0, 210.0])  # psi_i of nodes 1, 2, 3 (SEED_NOTES B 2.1)
CABLE_MODELS = ("euler", "euler_tan", "torsion_free", "guided")
INVERSE_XTOL = 1e-15  # relative step tolerance of the inverse; reaches machine precision
INVERSE_RESIDUAL = 1e-9  # largest |l - l(phi, theta)| accepted as a solution, as a fraction of h


def check_cable_model(model: str) -> None:
    """Raise SetupError unless ``model`` is one of CABLE_MODELS."""
    if model not in CABLE_MODELS:
        raise SetupError(
            f"geometry.cable_model: expected one of {', '.join(CABLE_MODELS)}, found {model!r}"
        )


def nodes(radius: float) -> np.ndarray:
    """Cable nodes A_i = B_i [m], shape (3, 3): row i is node i + 1 in platform coordinates."""
    return radius * np.stack([np.cos(NODE_ANGLES), np.sin(NODE_ANGLES), np.zeros(3)], axis=1)


def platform_centre(phi: np.ndarray, theta: np.ndarray, height: float) -> np.ndarray:
    """Upper-platform centre p [m], shape (..., 3), of an arc of length ``height`` [m].

    rho (1 - cos phi) = h sin(phi/2) sinc(phi/2) and rho sin phi = h sinc(phi), which stay exact
    at phi = 0 (np.sinc(x) = sin(pi x) / (pi x)).
    """
    phi, theta = np.broadcast_arrays(np.asarray(phi, float), np.asarray(theta, float))
    radial = height * np.sin(phi / 2.0) * np.sinc(phi / (2.0 * np.pi))
    axial = height * np.sinc(phi / np.pi)
    return np.stack([radial * np.cos(theta), radial * np.sin(theta), axial], axis=-1)


def euler_angles(phi: np.ndarray, theta: np.ndarray, model: str = "euler") -> tuple:
    """(alpha, beta) [rad] of R = R_y(beta) R_x(alpha) for the ``euler`` or ``euler_tan`` model."""
    phi, theta = np.asarray(phi, float), np.asarray(theta, float)
    beta = np.arctan(np.tan(phi) * np.cos(theta))  # eq 1 fix, exact and small-angle alike
    if model == "euler":
        alpha = -np.arcsin(np.sin(phi) * np.sin(theta))  # eq 1 fix (SEED_NOTES B 2.1)
    elif model == "euler_tan":
        alpha = -np.arctan(np.tan(phi) * np.sin(theta))
    else:
        raise SetupError(f"euler_angles: model must be 'euler' or 'euler_tan', found {model!r}")
    return alpha, beta


def rotation(phi: np.ndarray, theta: np.ndarray, model: str = "euler") -> np.ndarray:
    """Platform orientation R, shape (..., 3, 3), for a straight-cable model."""
    phi, theta = np.broadcast_arrays(np.asarray(phi, float), np.asarray(theta, float))
    if model == "torsion_free":
        # Rodrigues: R = I + sin(phi) K + (1 - cos phi) K^2, axis k = (-sin theta, cos theta, 0)
        kx, ky = -np.sin(theta), np.cos(theta)
        zero = np.zeros_like(phi)
        K = np.stack(
            [
                np.stack([zero, zero, ky], -1),
                np.stack([zero, zero, -kx], -1),
                np.stack([-ky, kx, zero], -1),
            ],
            -2,
        )
        s, c = np.sin(phi)[..., None, None], np.cos(phi)[..., None, None]
        return np.eye(3) + s * K + (1.0 - c) * (K @ K)
    alpha, beta = euler_angles(phi, theta, model)
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    one, zero = np.ones_like(ca), np.zeros_like(ca)
    r_y = np.stack(
        [
            np.stack([cb, zero, sb], -1),
            np.stack([zero, one, zero], -1),
            np.stack([-sb, zero, cb], -1),
        ],
        -2,
    )
    r_x = np.stack(
        [
            np.stack([one, zero, zero], -1),
            np.stack([zero, ca, -sa], -1),
            np.stack([zero, sa, ca], -1),
        ],
        -2,
    )
    return r_y @ r_x


def cable_lengths(
    phi: np.ndarray, theta: np.ndarray, height: float, *, radius: float, model: str = "euler"
) -> np.ndarray:
    """Cable lengths l_1..l_3 [m], shape (..., 3), at bending ``phi`` and azimuth ``theta`` [rad].

    Parameters
    ----------
    phi, theta : bending angle and bending-plane azimuth [rad] (broadcast together).
    height : arc length h of the column [m].
    radius : radius r of the node circle [m].
    model : one of CABLE_MODELS (see the module docstring).
    """
    check_cable_model(model)
    phi, theta = np.broadcast_arrays(np.asarray(phi, float), np.asarray(theta, float))
    if model == "guided":
        return height - radius * phi[..., None] * np.cos(NODE_ANGLES - theta[..., None])
    b = nodes(radius)
    centre = platform_centre(phi, theta, height)
    turned = np.einsum("...jk,ik->...ij", rotation(phi, theta, model), b)
    return np.linalg.norm(centre[..., None, :] + turned - b, axis=-1)  # eq 2, vector form


def printed_cable_lengths(
    phi: float, theta: float, height: float, *, radius: float
) -> tuple[float, float, float]:
    """Paper eq 2 as printed, with the fixes of SEED_NOTES B 2.1 (sqrt 3 / 2; l_3 mirrors l_2)."""
    alpha, beta = (float(a) for a in euler_angles(phi, theta, "euler"))
    x, y, z = (float(c) for c in platform_centre(phi, theta, height))
    r, s3 = radius, math.sqrt(3.0) / 2.0
    sa, ca, sb, cb = math.sin(alpha), math.cos(alpha), math.sin(beta), math.cos(beta)
    l1 = math.sqrt((r * sa * sb + x) ** 2 + (r * ca - r + y) ** 2 + (r * sa * cb + z) ** 2)
    l2 = math.sqrt(
        (-r * s3 + r * s3 * cb - r / 2 * sa * sb + x) ** 2
        + (r / 2 - r / 2 * ca + y) ** 2
        + (z - r * s3 * sb - r / 2 * sa * cb) ** 2
    )
    l3 = math.sqrt(
        (r * s3 - r * s3 * cb - r / 2 * sa * sb + x) ** 2
        + (r / 2 - r / 2 * ca + y) ** 2
        + (z + r * s3 * sb - r / 2 * sa * cb) ** 2
    )
    return l1, l2, l3


def guided_inverse(lengths: np.ndarray, radius: float) -> tuple[float, float]:
    """Exact (phi, theta) of guided cables: sum_i l_i (cos, sin) psi_i = -(3/2) r phi (cos, sin) theta."""
    lengths = np.asarray(lengths, float)
    u = -2.0 / (3.0 * radius) * float(np.dot(lengths, np.cos(NODE_ANGLES)))
    v = -2.0 / (3.0 * radius) * float(np.dot(lengths, np.sin(NODE_ANGLES)))
    return math.hypot(u, v), math.atan2(v, u)


def bending_from_lengths(
    lengths: np.ndarray, height: float, radius: float, *, model: str = "euler"
) -> tuple[float, float]:
    """Forward kinematics: (phi, theta) [rad] whose cable lengths are ``lengths`` [m].

    Solves in (u, v) = phi (cos theta, sin theta) by Levenberg-Marquardt from the guided
    model's exact inverse. Raises SimulationError when no pose reproduces the lengths to
    INVERSE_RESIDUAL * h (inconsistent lengths). theta is returned in (-pi, pi].
    """
    check_cable_model(model)
    lengths = np.asarray(lengths, float)
    if lengths.shape != (3,):
        raise SimulationError(f"cable lengths: expected 3 values, found shape {lengths.shape}")
    phi0, theta0 = guided_inverse(lengths, radius)
    if model == "guided":
        return phi0, theta0

    def residual(x: np.ndarray) -> np.ndarray:
        phi, theta = math.hypot(x[0], x[1]), math.atan2(x[1], x[0])
        return (cable_lengths(phi, theta, height, radius=radius, model=model) - lengths) / height

    start = np.array([phi0 * math.cos(theta0), phi0 * math.sin(theta0)])
    fit = least_squares(
        residual, start, method="lm", xtol=INVERSE_XTOL, ftol=INVERSE_XTOL, gtol=INVERSE_XTOL
    )
    worst = float(np.max(np.abs(fit.fun)))
    if not worst <= INVERSE_RESIDUAL:
        raise SimulationError(
            f"cable lengths {lengths.tolist()} m: no {model} pose reproduces them "
            f"(residual {worst:.3g} of h, expected <= {INVERSE_RESIDUAL:g})"
        )
    return math.hypot(fit.x[0], fit.x[1]), math.atan2(fit.x[1], fit.x[0])
