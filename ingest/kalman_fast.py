"""Fast path of the Kalman stage: the same filter, gating and RTS smoother as the filterpy
reference (``ingest.kalman.run_reference``), compiled with numba.

The numbers are the full time-varying recursion, transient included; nothing is replaced by a
steady-state gain. Every shortcut is exact algebra (only the rounding differs from filterpy's,
far below the 1e-9 the tests check). ``run_fast`` picks the kernels by the model's size:

- n <= 3 states (all the stage's models: force 1 or 3, rate 2, angle 3): the scalar kernels of
  ``ingest.kalman_scalar``; n < 3 is padded to 3 with constant, unobserved states of unit
  variance, whose products are exact zeros.
  Speed (benchmarks/bench_kalman.py, 600 000 samples, filter + smoother, 2-core development
  machine): 12-12.5 M samples/s for the 3-state force model (filter ~45 % of the time,
  smoother ~55 %), 14 M/s for the 2-state rate model; less when other jobs share the cores.
- n >= 4 states: the generic kernels of ``ingest.kalman_matrix``.

Both forward passes gate through ``ingest.kalman_gating``.

Conventions (shared with the reference): sample 0 takes the prior ``x0, P0`` without a
prediction; step k >= 1 predicts with ``F_table[index[k]]`` and ``Q_table[index[k]]`` (plus a
jump variance on state ``jump_state`` where a level change was found), then updates with the
scalar measurement ``z[k]`` of variance ``r[k]`` (``r`` may have length 1). Flags: 0 clean,
1 outlier (gated and bridged: prediction only), 2 missing (NaN, bridged).
"""

from __future__ import annotations

import numpy as np

from ingest.kalman_matrix import filter_matrix, smooth_matrix
from ingest.kalman_scalar import filter3, smooth3


def run_fast(
    z: np.ndarray,
    index: np.ndarray,
    F_table: np.ndarray,
    Q_table: np.ndarray,
    H: np.ndarray,
    r: np.ndarray,
    x0: np.ndarray,
    P0: np.ndarray,
    jump_state: int,
    gate: float,
    max_run: int,
    jump_scale: float,
    smooth: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """Filter (and smooth) the scalar measurements ``z`` with gating; numba fast path.

    Parameters
    ----------
    z : (N,) measurements; NaN is a missing sample.
    index : (N,) int, entry of the tables that takes sample k-1 to sample k (entry 0 unused).
    F_table, Q_table : (m, n, n) transition matrices and process-noise covariances.
    H : (n,) measurement row.
    r : (N,) or (1,) measurement variance per sample.
    x0, P0 : prior state (n,) and covariance (n, n) at sample 0.
    jump_state : state whose variance a found level change inflates.
    gate : chi-square threshold on y^2 / S (1 degree of freedom); ``inf`` disables gating.
    max_run : longest run of gated samples treated as spikes; a longer run is a level change.
    jump_scale : a level change adds ``jump_scale * y^2 / H[jump_state]^2`` to that state's variance.
    smooth : run the RTS smoother after the filter (else the filtered values are returned).

    Returns
    -------
    x : (N, n) states; P : (N, n, n) covariances; flags : (N,) uint8;
    jumps : (N,) jump variance added at each sample (0 where none); loglik : float, the
    log-likelihood: the updated samples' Gaussian terms, plus, for each gated sample, the term
    it would have on the gate (y^2 / S = gate), so no setting gains likelihood by gating.
    """
    N, n = z.size, H.size
    index = np.ascontiguousarray(index, dtype=np.int64)
    F_table = np.ascontiguousarray(F_table, dtype=np.float64)
    Q_table = np.ascontiguousarray(Q_table, dtype=np.float64)
    x_out, P_out = np.empty((N, n)), np.empty((N, n, n))
    flags, jumps, loglik = np.zeros(N, dtype=np.uint8), np.zeros(N), np.zeros(N)
    # the scalar kernels of n <= 3 states take one more table argument: F's triangular form
    tables = (F_table, Q_table, _unit_upper_triangular(F_table)) if n <= 3 else (F_table, Q_table)
    (filter3 if n <= 3 else filter_matrix)(
        np.ascontiguousarray(z, dtype=np.float64), index, *tables,
        np.ascontiguousarray(H, dtype=np.float64), np.ascontiguousarray(r, dtype=np.float64),
        np.array(x0, dtype=np.float64), np.array(P0, dtype=np.float64), int(jump_state),
        float(gate), int(max_run), float(jump_scale), x_out, P_out, flags, jumps, loglik,
    )  # fmt: skip
    if smooth:
        (smooth3 if n <= 3 else smooth_matrix)(index, *tables, int(jump_state), jumps, x_out, P_out)
    return x_out, P_out, flags, jumps, float(loglik.sum())


def _unit_upper_triangular(F_table: np.ndarray) -> bool:
    """True when every transition matrix has ones on the diagonal and zeros below it."""
    lower = np.tril_indices(F_table.shape[1], -1)
    diagonal = np.diagonal(F_table, axis1=1, axis2=2)
    return bool(np.all(diagonal == 1.0) and np.all(F_table[:, lower[0], lower[1]] == 0.0))
