"""Elastic rod bent by an embedded SMA wire pair: the static curvature model of seed 003.

Eqs 18-26 (Love / Tadjbakhsh-Lagoudas reduction, SEED_NOTES A 2.1)::

    (18) k_2 = k' E^a I^a / (E I + d_1 k' E^a I^a),   alpha = E I / (E^a I^a)
    (19) k_2 = k' / (alpha + d_1 k')
    (21) k_max = k'_max2 / (alpha + d_1 k'_max2)   ->  k'_max2 = alpha k_max / (1 - d_1 k_max)
    (25) k_2 = k' / alpha                          (w1 heated, d_1 = 0), so k_max = k_r / alpha
    (26) k_2 = (1 - R_m) k'_max / alpha                     w1 (actuating, "U" memory) heated
         k_2 = R_m k'_max2 / (alpha + d_1 R_m k'_max2)      w2 (restoring, straight) heated

with I = pi R_r^4 / 4 (rod) and I^a = pi r_s^4 / 4 (wire), k'_max = k_r. The paper gives eq 26
as two cases, one per heated wire. The device combines them as the lesser curvature, since each
wire can only pull the rod towards its own memory shape: with w2 martensite (R_m2 = 1) the w2
branch is k_max and the w1 branch governs; with w1 austenite (R_m1 = 0) the w1 branch is k_max
and the w2 branch governs, so each case of eq 26 is reproduced where the paper uses it.
"""

from __future__ import annotations

import math

from numba import njit

from models.errors import ParameterError


def second_moment(radius: float) -> float:
    """I = pi r^4 / 4 [m^4] of a solid circular section of radius ``radius`` [m]."""
    return math.pi * radius**4 / 4.0


def stiffness_ratio(E_rod: float, rod_radius: float, E_wire: float, *, wire_radius: float) -> float:
    """alpha = E I / (E^a I^a) [1] (definition after eq 18)."""
    return E_rod * second_moment(rod_radius) / (E_wire * second_moment(wire_radius))


def recovered_curvature(k_wire: float, alpha: float, offset: float) -> float:
    """Rod curvature k_2 [1/m] for a wire curvature k' [1/m] at ``offset`` d_1 [m] (eq 19)."""
    return k_wire / (alpha + offset * k_wire)


def max_curvature(k_r: float, alpha: float) -> float:
    """k_max = k_r / alpha [1/m]: eq 25 with the wire fully austenite (R_m1 = 0)."""
    return k_r / alpha


def restoring_wire_curvature(k_max: float, alpha: float, offset: float) -> float:
    """k'_max2 [1/m] of the restoring wire that holds the rod at ``k_max``: eq 21 inverted."""
    if not offset * k_max < 1.0:
        raise ParameterError(
            f"parameter 'd_1': d_1 k_max must be < 1 for eq 21 to invert, found {offset * k_max!r}"
        )
    return alpha * k_max / (1.0 - offset * k_max)


@njit(cache=True)
def actuating_branch(R_m1: float, k_r: float, alpha: float) -> float:
    """Eq 26, w1 heated: (1 - R_m1) k'_max / alpha [1/m]."""
    return (1.0 - R_m1) * k_r / alpha


@njit(cache=True)
def restoring_branch(R_m2: float, k_max2: float, alpha: float, offset: float) -> float:
    """Eq 26, w2 heated: R_m2 k'_max2 / (alpha + d_1 R_m2 k'_max2) [1/m]."""
    k_wire = R_m2 * k_max2
    return k_wire / (alpha + offset * k_wire)


@njit(cache=True)
def rod_curvature(
    R_m1: float, R_m2: float, k_r: float, k_max2: float, alpha: float, offset: float
) -> float:
    """Curvature [1/m] with both wires: the lesser of the two cases of eq 26 (module docstring)."""
    return min(actuating_branch(R_m1, k_r, alpha), restoring_branch(R_m2, k_max2, alpha, offset))
