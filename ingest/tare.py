"""Zeroing (tare) of a channel at a reference: a quiet time window, or an extreme of another.

Pure numerics on arrays. The reference value is the median of the samples in the window
(robust to a spike), or the channel's value interpolated at the time where a reference
channel reaches its maximum or minimum (an isobaric export zeroes strain at the hot end).
"""

from __future__ import annotations

import numpy as np


def tare_window(time: np.ndarray, values: np.ndarray, *, start_s: float, end_s: float) -> float:
    """Median of the finite ``values`` with ``start_s <= time <= end_s``.

    Raises
    ------
    ValueError
        If the window holds no finite sample.
    """
    inside = (time >= start_s) & (time <= end_s) & np.isfinite(values)
    if not np.any(inside):
        raise ValueError(f"tare window [{start_s}, {end_s}] s holds no finite sample")
    return float(np.median(values[inside]))


def tare_at_extreme(
    time: np.ndarray,
    values: np.ndarray,
    ref_time: np.ndarray,
    *,
    ref_values: np.ndarray,
    which: str,
) -> float:
    """Value of the channel at the time where the reference channel is at its ``max``/``min``."""
    if which not in ("max", "min"):
        raise ValueError(f"expected 'max' or 'min', found '{which}'")
    finite = np.isfinite(ref_values)
    if not np.any(finite):
        raise ValueError("reference channel has no finite sample")
    pick = np.nanargmax if which == "max" else np.nanargmin
    at = float(ref_time[int(pick(np.where(finite, ref_values, np.nan)))])
    good = np.isfinite(values)
    return float(np.interp(at, time[good], values[good]))
