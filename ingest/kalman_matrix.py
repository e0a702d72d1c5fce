"""Kalman fast path for models of n >= 4 states (``ingest.kalman_fast``): generic n, fixed
scratch arrays.

A step's covariance part is reused when its inputs are bit-for-bit those of the step before
(same table entry, measurement variance and prior covariance, no jump), which happens once the
covariance has converged to its floating-point fixed point. The update is the Joseph form
expanded exactly (Pp - K h^T - h K^T + K S K^T with h = Pp H^T); the smoother inverts by
Gauss-Jordan elimination.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ingest.kalman_gating import (
    FLAG_CLEAN,
    FLAG_MISSING,
    FLAG_OUTLIER,
    KERNEL_OPTIONS,
    LOG_2PI,
    gated_sample,
)

_jit = njit(**KERNEL_OPTIONS)


@_jit
def _same(a, b):
    """True when two (n, n) arrays are equal element for element."""
    n = a.shape[0]
    for i in range(n):
        for j in range(n):
            if a[i, j] != b[i, j]:
                return False
    return True


@_jit
def _sandwich(A, P, out, tmp):
    """out = A P A^T for a symmetric P (square matrices), using tmp as scratch."""
    n = P.shape[0]
    for i in range(n):
        for j in range(n):
            s = 0.0
            for m in range(n):
                s += A[i, m] * P[m, j]
            tmp[i, j] = s
    for i in range(n):  # the result is symmetric (P is): upper triangle, then mirror
        for j in range(i, n):
            s = 0.0
            for m in range(n):
                s += tmp[i, m] * A[j, m]
            out[i, j] = s
            out[j, i] = s


@_jit
def _invert(A, out, work):
    """out = inverse of A by Gauss-Jordan elimination with partial pivoting."""
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            work[i, j] = A[i, j]
            out[i, j] = 1.0 if i == j else 0.0
    for c in range(n):
        p = c
        for i in range(c + 1, n):
            if abs(work[i, c]) > abs(work[p, c]):
                p = i
        if p != c:
            for j in range(n):
                work[c, j], work[p, j] = work[p, j], work[c, j]
                out[c, j], out[p, j] = out[p, j], out[c, j]
        d = work[c, c]
        for j in range(n):
            work[c, j] /= d
            out[c, j] /= d
        for i in range(n):
            if i != c:
                f = work[i, c]
                if f != 0.0:
                    for j in range(n):
                        work[i, j] -= f * work[c, j]
                        out[i, j] -= f * out[c, j]


@_jit
def _covariance_step(F, Q, jump, jump_state, H, r, P, Pp, Ppost, K, tmp, ikh, use_predict):
    """Prior Pp, innovation variance S, gain K and Joseph-form posterior Ppost; returns S.

    ``tmp`` and ``ikh`` are (n, n) scratch arrays.
    """
    n = P.shape[0]
    if use_predict:
        _sandwich(F, P, Pp, tmp)
        for i in range(n):
            for j in range(n):
                Pp[i, j] += Q[i, j]
    else:
        for i in range(n):
            for j in range(n):
                Pp[i, j] = P[i, j]
    Pp[jump_state, jump_state] += jump
    S = r
    pht = ikh[0]  # P H^T (scratch row)
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += Pp[i, j] * H[j]
        pht[i] = s
        S += H[i] * s
    for i in range(n):
        K[i] = pht[i] / S
    # Joseph form (I - K H) Pp (I - K H)^T + K r K^T, as filterpy, expanded exactly:
    # Pp - K (Pp H^T)^T - (Pp H^T) K^T + K S K^T  (n^2 work instead of 2 n^3)
    for i in range(n):
        for j in range(i, n):
            v = Pp[i, j] - K[i] * pht[j] - pht[i] * K[j] + K[i] * S * K[j]
            Ppost[i, j] = v
            Ppost[j, i] = v
    return S


@_jit
def _copy(src, dst):
    """dst[:, :] = src for (n, n) arrays, as a plain loop (no temporary)."""
    n = src.shape[0]
    for i in range(n):
        for j in range(n):
            dst[i, j] = src[i, j]


@_jit
def filter_matrix(z, index, F_table, Q_table, H, r, x0, P0, jump_state, gate, max_run, jump_scale,
            x_out, P_out, flags, jumps, loglik):  # fmt: skip
    """Forward pass (n >= 4 states) with gating and rewinds; fills x_out, P_out, flags, jumps, loglik terms.

    The cache (c_*) holds the covariance part of the last computed step: prior c_Pp,
    innovation variance c_S, gain c_K and posterior c_Ppost for the prior covariance c_in.
    """
    N, n = x_out.shape
    xp, tmp, ikh = np.empty(n), np.empty((n, n)), np.empty((n, n))
    c_in, c_Pp, c_Ppost, c_K = np.empty((n, n)), np.empty((n, n)), np.empty((n, n)), np.empty(n)
    c_ok, c_ti, c_r, c_S = False, -1, 0.0, 0.0
    spike = np.zeros(N, dtype=np.uint8)  # samples a resolved run showed to be spikes
    run_len, run_start, run_old, run_S, run_last = 0, -1, 0.0, 0.0, 0.0
    k = 0
    while k < N:
        ti = index[k]
        rk = r[k] if r.size > 1 else r[0]
        F = F_table[ti]
        x = x0 if k == 0 else x_out[k - 1]
        P = P0 if k == 0 else P_out[k - 1]
        if not (c_ok and jumps[k] == 0.0 and ti == c_ti and rk == c_r and _same(P, c_in)):
            _copy(P, c_in)
            c_S = _covariance_step(
                F, Q_table[ti], jumps[k], jump_state, H, rk, P, c_Pp, c_Ppost, c_K, tmp, ikh, k > 0
            )
            c_ok, c_ti, c_r = k > 0 and jumps[k] == 0.0, ti, rk
        y = z[k]
        for i in range(n):
            s = 0.0
            if k > 0:
                for j in range(n):
                    s += F[i, j] * x[j]
            else:
                s = x[i]
            xp[i] = s
            y -= H[i] * s
        loglik[k] = 0.0
        missing = math.isnan(z[k])
        gated = spike[k] == 1 or (y * y > gate * c_S and jumps[k] == 0.0)
        if gated and spike[k] == 0:
            run_len, run_start, run_old, run_S, run_last, rewind = gated_sample(
                z, k, y, c_S, run_len, run_start, run_old, run_S, run_last, gate, max_run,
                jump_scale, H, jump_state, spike, jumps,
            )  # fmt: skip
            if rewind:
                k = run_start
                continue
        if missing or gated:
            flags[k] = FLAG_MISSING if missing else FLAG_OUTLIER
            if gated and not missing:  # counts as if on the gate: gating gains no likelihood
                loglik[k] = -0.5 * (LOG_2PI + math.log(c_S) + gate)
            for i in range(n):
                x_out[k, i] = xp[i]
            _copy(c_Pp, P_out[k])
        else:
            run_len = 0
            flags[k] = FLAG_CLEAN
            for i in range(n):
                x_out[k, i] = xp[i] + c_K[i] * y
            _copy(c_Ppost, P_out[k])
            loglik[k] = -0.5 * (LOG_2PI + math.log(c_S) + y * y / c_S)
        k += 1


@_jit
def smooth_matrix(index, F_table, Q_table, jump_state, jumps, x_out, P_out):
    """RTS smoother (n >= 4 states) in place over the filtered x_out, P_out (filterpy's rts_smoother algebra).

    Cached: the prior c_Pp and gain c_Ks of the last computed step (for filtered covariance
    c_in), and the smoothed covariance c_Pout computed from the next one c_Pnext.
    """
    N, n = x_out.shape
    Pi, tmp, work, D = np.empty((n, n)), np.empty((n, n)), np.empty((n, n)), np.empty((n, n))
    c_in, c_Pp, c_Ks = np.empty((n, n)), np.empty((n, n)), np.empty((n, n))
    c_Pnext, c_Pout = np.empty((n, n)), np.empty((n, n))
    c_ok, c_out_ok, c_ti = False, False, -1
    dx = np.empty(n)
    for k in range(N - 2, -1, -1):
        ti = index[k + 1]
        F, Pk = F_table[ti], P_out[k]
        hit = c_ok and jumps[k + 1] == 0.0 and ti == c_ti and _same(Pk, c_in)
        if not hit:
            _copy(Pk, c_in)
            _sandwich(F, Pk, c_Pp, tmp)
            Q = Q_table[ti]
            for i in range(n):
                for j in range(n):
                    c_Pp[i, j] += Q[i, j]
            c_Pp[jump_state, jump_state] += jumps[k + 1]
            _invert(c_Pp, Pi, work)
            for i in range(n):  # Ks = P F^T Pp^-1
                for j in range(n):
                    s = 0.0
                    for m in range(n):
                        s += Pk[i, m] * F[j, m]
                    tmp[i, j] = s
            for i in range(n):
                for j in range(n):
                    s = 0.0
                    for m in range(n):
                        s += tmp[i, m] * Pi[m, j]
                    c_Ks[i, j] = s
            c_ok, c_ti, c_out_ok = jumps[k + 1] == 0.0, ti, False
        for i in range(n):
            s = x_out[k + 1, i]
            for j in range(n):
                s -= F[i, j] * x_out[k, j]
            dx[i] = s
        for i in range(n):
            s = 0.0
            for j in range(n):
                s += c_Ks[i, j] * dx[j]
            x_out[k, i] += s
        if hit and c_out_ok and _same(P_out[k + 1], c_Pnext):
            _copy(c_Pout, Pk)
            continue
        _copy(P_out[k + 1], c_Pnext)
        for i in range(n):
            for j in range(n):
                D[i, j] = P_out[k + 1, i, j] - c_Pp[i, j]
        _sandwich(c_Ks, D, work, tmp)
        for i in range(n):
            for j in range(n):
                Pk[i, j] += work[i, j]
        _copy(Pk, c_Pout)
        c_out_ok = c_ok
