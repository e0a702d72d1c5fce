"""Gating of the Kalman fast path (``ingest.kalman_fast``): outliers, spikes and level changes.

A sample whose innovation y has y^2 / S above the gate is gated. Gated samples in a row form a
run; a run longer than ``max_run`` whose last two samples agree (within the gate), or one that
has not settled after RUN_WAIT_FACTOR (max_run + 1) samples, is a level change: the filter goes
back to the run's first sample, the run's samples outside the span between the old and the new
level stay flagged as spikes, and the first other sample gets the jump variance (the rules of
``ingest.kalman``, which the filterpy reference follows too). Compiled with numba, called from
both forward passes (``ingest.kalman_matrix``, ``ingest.kalman_scalar``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

FLAG_CLEAN = 0
FLAG_OUTLIER = 1
FLAG_MISSING = 2
LOG_2PI = math.log(2.0 * math.pi)
# every fast-path kernel: compiled once and cached; divisions follow IEEE (S > 0 always: r > 0),
# no Python error checks
KERNEL_OPTIONS = {"cache": True, "error_model": "numpy"}
_jit = njit(**KERNEL_OPTIONS)
RUN_WAIT_FACTOR = 4  # a gated run that has not settled after 4 (max_run + 1) samples is resolved


@_jit
def new_level(z, start, end, settled):
    """The level a run of gated samples start..end leads to: its last sample once two agree
    (settled), else (a run too long to wait for) the median of its finite samples."""
    if settled:
        return z[end]
    count = 0
    values = np.empty(end - start + 1)
    for i in range(start, end + 1):
        if not math.isnan(z[i]):
            values[count] = z[i]
            count += 1
    return np.median(values[:count])


@_jit
def resolve_run(z, start, end, old, new, margin, spike):
    """Mark the spikes of a run of gated samples start..end; return the level change's sample.

    A sample outside [min(old, new) - margin, max(old, new) + margin] (old: the level
    predicted at ``start``) belongs to neither level and is a spike: a glitch, not part of
    the transition. The level change goes on the first sample that is not one.
    """
    lo, hi = min(old, new) - margin, max(old, new) + margin
    first = -1
    for i in range(start, end + 1):
        if math.isnan(z[i]):
            continue
        if z[i] < lo or z[i] > hi:
            spike[i] = 1
        elif first < 0:
            first = i
    if first < 0:  # every sample is outside: the median-level fallback keeps the last one
        spike[end] = 0
        first = end
    return first


@_jit
def gated_sample(z, k, y, S, run_len, run_start, run_old, run_S, run_last, gate, max_run,
                 jump_scale, H, jump_state, spike, jumps):  # fmt: skip
    """Sample k is gated (and not a known spike): it extends the run of gated samples, or starts
    one (innovation ``y``, variance ``S``). Returns the run's state (length, first sample, level
    predicted there, S there, last value) and whether to rewind: the run is a level change, its
    spikes are marked in ``spike`` and its jump variance set in ``jumps``; the pass goes back to
    the run's first sample.

    Only gated samples come here (a few in a long record): the forward passes keep the gate test
    itself and the clean-sample path inline.
    """
    margin = math.sqrt(gate * run_S) if run_len > 0 else 0.0
    settled = run_len > 0 and abs(z[k] - run_last) <= margin
    if run_len == 0:
        run_start, run_old, run_S = k, z[k] - y, S
    run_len += 1
    run_last = z[k]
    if run_len > max_run and (settled or run_len > RUN_WAIT_FACTOR * (max_run + 1)):
        new = new_level(z, run_start, k, settled)
        j = resolve_run(z, run_start, k, run_old, new, math.sqrt(gate * run_S), spike)
        jumps[j] = jump_scale * (z[j] - run_old) ** 2 / (H[jump_state] * H[jump_state])
        return 0, run_start, run_old, run_S, run_last, True
    return run_len, run_start, run_old, run_S, run_last, False
