"""Sensor models on arrays: Wheatstone bridge volts -> strain -> curvature.

Pure numerics, no I/O. Bridge output ``v_out`` is the amplifier output divided by its gain.
With ``r = v_out / v_excitation`` and gauge factor GF, for small strain (linearised bridge):
quarter bridge (one active gauge) ``strain = 4 r / GF``; half bridge (two active gauges in
bending, one in tension and one in compression) ``strain = 2 r / GF``; full bridge (four
active gauges in bending) ``strain = r / GF``. A bending element whose gauge lies at distance
``c`` from the neutral axis has curvature ``kappa = strain / c``.
"""

from __future__ import annotations

import numpy as np

BRIDGE_FACTORS: dict[str, float] = {"quarter": 4.0, "half": 2.0, "full": 1.0}
"""strain = factor * (v_out / v_excitation) / gauge_factor for each bridge arrangement."""


def bridge_to_strain(
    v_amplified: np.ndarray,
    *,
    bridge: str,
    gauge_factor: float,
    excitation_v: float,
    gain: float = 1.0,
) -> np.ndarray:
    """Strain [1] from the amplified bridge output [V] of a linearised Wheatstone bridge.

    Raises
    ------
    ValueError
        Unknown bridge type, or a gauge factor, excitation or gain that is not positive.
    """
    if bridge not in BRIDGE_FACTORS:
        raise ValueError(f"bridge type '{bridge}': expected one of {', '.join(BRIDGE_FACTORS)}")
    for name, value in (
        ("gauge_factor", gauge_factor),
        ("excitation_v", excitation_v),
        ("gain", gain),
    ):
        if not value > 0:
            raise ValueError(f"{name} must be > 0, found {value!r}")
    ratio = np.asarray(v_amplified, dtype=np.float64) / gain / excitation_v
    return BRIDGE_FACTORS[bridge] * ratio / gauge_factor


def strain_to_curvature(strain: np.ndarray, distance_m: float) -> np.ndarray:
    """Curvature [1/m] = surface strain / distance from the neutral axis [m]."""
    if not distance_m > 0:
        raise ValueError(f"distance_m must be > 0, found {distance_m!r}")
    return np.asarray(strain, dtype=np.float64) / distance_m
