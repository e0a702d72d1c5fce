"""A video sensor's angle convention: ``zero``, then ``sign``, then ``offset``.

Pure numerics on arrays. The tracked angle [rad] becomes
``sign * (angle - angle_at_zero) + offset``: the reference is taken on the tracker's own angle,
the sign turns the zeroed angle into the device's direction (e.g. +1 when the cam turns the
way the device calls positive), and the offset [deg in the manifest, rad here] is added last,
in the device's convention. Sigma is unchanged: the reference is one constant shared by every
sample, not noise of each.
"""

from __future__ import annotations

import numpy as np

from ingest.tare import tare_window

# A zero time inside an untracked run longer than this many median frame steps is refused:
# interpolating across a gap would invent the reference.
ZERO_GAP_STEPS = 1.5


def zero_at_time(time: np.ndarray, angle: np.ndarray, at_s: float) -> float:
    """The tracked angle interpolated at ``at_s`` [s] between its neighbouring tracked frames.

    Raises
    ------
    ValueError
        If ``at_s`` is outside the tracked frames, or inside a gap of the tracking.
    """
    good = np.isfinite(angle)
    t, a = np.asarray(time)[good], np.asarray(angle)[good]
    if t.size == 0 or not t[0] <= at_s <= t[-1]:
        span = f"[{t[0]:.6g}, {t[-1]:.6g}] s" if t.size else "none"
        raise ValueError(f"time {at_s:.6g} s is outside the tracked frames ({span})")
    after = int(np.searchsorted(t, at_s))
    if t[after] != at_s and after > 0:
        step = float(np.median(np.diff(t))) if t.size > 1 else np.inf
        if t[after] - t[after - 1] > ZERO_GAP_STEPS * step:
            raise ValueError(
                f"time {at_s:.6g} s falls in a tracking gap ({t[after - 1]:.6g} to "
                f"{t[after]:.6g} s); give a tracked time or a window"
            )
    return float(np.interp(at_s, t, a))


def zero_over_window(time: np.ndarray, angle: np.ndarray, window: tuple[float, float]) -> float:
    """Median of the tracked angle over ``window`` [t0, t1] [s] (as a channel's ``tare:``)."""
    try:
        return tare_window(np.asarray(time), np.asarray(angle), start_s=window[0], end_s=window[1])
    except ValueError:
        raise ValueError(
            f"window [{window[0]:.6g}, {window[1]:.6g}] s holds no tracked frame"
        ) from None


def apply_convention(
    angle: np.ndarray, *, reference: float, sign: int, offset_deg: float
) -> np.ndarray:
    """``sign * (angle - reference) + radians(offset_deg)`` [rad]; NaN (gaps) stay NaN."""
    return sign * (np.asarray(angle, dtype=np.float64) - reference) + np.radians(offset_deg)
