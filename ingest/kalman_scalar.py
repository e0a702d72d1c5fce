"""Kalman fast path for models of n <= 3 states (``ingest.kalman_fast``): scalar kernels.

All the stage's models (force 1 or 3 states, rate 2, angle 3) run here: states and symmetric
covariances are tuples of locals, no allocation, no array loops. When every transition matrix
is unit upper triangular (every kinematic model) the products by its exact zeros and ones are
skipped, which gives the same bits. The filter computes Pp H^T = F (P F^T H) + Q H and S from
the previous posterior (a shorter dependency chain than through Pp), with F^T H, Q H and
H Q H^T reused while the table entry repeats; the posterior Pp - K (Pp H^T)^T equals
filterpy's Joseph form for K = Pp H^T / S. The smoother inverts the prior by cofactors.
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

# A model of n < 3 states runs as 3 states: the padding states are constant (F = 1, Q = 0),
# unobserved (H = 0) and of unit variance, so every product with them is an exact zero and the
# real states get the numbers of an n-state recursion (adding exact zeros rounds nothing).
# A symmetric matrix is the 6-tuple (a00, a01, a02, a11, a12, a22).


@_jit
def _vec3(A, k, n):
    """Row k of the (N, n) array ``A`` as a 3-tuple, padded with zeros (indexing, no view)."""
    if n == 1:
        return A[k, 0], 0.0, 0.0
    if n == 2:
        return A[k, 0], A[k, 1], 0.0
    return A[k, 0], A[k, 1], A[k, 2]


@_jit
def _sym3(A, k, n, pad):
    """Symmetric A[k] of an (N, n, n) array as a 6-tuple, ``pad`` on the padded diagonal."""
    if n == 1:
        return A[k, 0, 0], 0.0, 0.0, pad, 0.0, pad
    if n == 2:
        return A[k, 0, 0], A[k, 0, 1], 0.0, A[k, 1, 1], 0.0, pad
    return A[k, 0, 0], A[k, 0, 1], A[k, 0, 2], A[k, 1, 1], A[k, 1, 2], A[k, 2, 2]


@_jit
def _mat3(A, k, n):
    """A[k] of an (N, n, n) array as a 9-tuple (row major), padded with the identity."""
    if n == 1:
        return A[k, 0, 0], 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    if n == 2:
        return A[k, 0, 0], A[k, 0, 1], 0.0, A[k, 1, 0], A[k, 1, 1], 0.0, 0.0, 0.0, 1.0
    return (A[k, 0, 0], A[k, 0, 1], A[k, 0, 2], A[k, 1, 0], A[k, 1, 1], A[k, 1, 2],
            A[k, 2, 0], A[k, 2, 1], A[k, 2, 2])  # fmt: skip


@_jit
def _store3(x, p, x_out, P_out, k, n):
    """Write the 3-tuple ``x`` and symmetric 6-tuple ``p`` into x_out[k], P_out[k] (n states)."""
    x_out[k, 0], P_out[k, 0, 0] = x[0], p[0]
    if n > 1:
        x_out[k, 1], P_out[k, 0, 1], P_out[k, 1, 0], P_out[k, 1, 1] = x[1], p[1], p[1], p[3]
    if n > 2:
        x_out[k, 2], P_out[k, 2, 2] = x[2], p[5]
        P_out[k, 0, 2], P_out[k, 2, 0], P_out[k, 1, 2], P_out[k, 2, 1] = p[2], p[2], p[4], p[4]


@_jit
def _add_diag(p, i, v):
    """p + v e_i e_i^T for a symmetric 6-tuple."""
    if i == 0:
        return p[0] + v, p[1], p[2], p[3], p[4], p[5]
    if i == 1:
        return p[0], p[1], p[2], p[3] + v, p[4], p[5]
    return p[0], p[1], p[2], p[3], p[4], p[5] + v


@_jit
def _matvec3(F, v, tri):
    """F v for a 9-tuple F; ``tri``: F is unit upper triangular (every kinematic model), and
    its exact 0 and 1 products are skipped: the same bits (x + 0 = x, 1 x = x), less work."""
    if tri:
        return v[0] + F[1] * v[1] + F[2] * v[2], v[1] + F[5] * v[2], v[2]
    return (F[0] * v[0] + F[1] * v[1] + F[2] * v[2],
            F[3] * v[0] + F[4] * v[1] + F[5] * v[2],
            F[6] * v[0] + F[7] * v[1] + F[8] * v[2])  # fmt: skip


@_jit
def _sym_vec(p, v):
    """P v for a symmetric 6-tuple P."""
    return (p[0] * v[0] + p[1] * v[1] + p[2] * v[2], p[1] * v[0] + p[3] * v[1] + p[4] * v[2],
            p[2] * v[0] + p[4] * v[1] + p[5] * v[2])  # fmt: skip


@_jit
def _dot3(u, v):
    """u . v for 3-tuples."""
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


@_jit
def _times_sym(A, p, tri):
    """A P (9-tuple) for a 9-tuple A and a symmetric 6-tuple P (``tri`` as ``_matvec3``)."""
    p00, p01, p02, p11, p12, p22 = p
    if tri:
        return (p00 + A[1] * p01 + A[2] * p02, p01 + A[1] * p11 + A[2] * p12,
                p02 + A[1] * p12 + A[2] * p22, p01 + A[5] * p02, p11 + A[5] * p12,
                p12 + A[5] * p22, p02, p12, p22)  # fmt: skip
    return (A[0] * p00 + A[1] * p01 + A[2] * p02, A[0] * p01 + A[1] * p11 + A[2] * p12,
            A[0] * p02 + A[1] * p12 + A[2] * p22, A[3] * p00 + A[4] * p01 + A[5] * p02,
            A[3] * p01 + A[4] * p11 + A[5] * p12, A[3] * p02 + A[4] * p12 + A[5] * p22,
            A[6] * p00 + A[7] * p01 + A[8] * p02, A[6] * p01 + A[7] * p11 + A[8] * p12,
            A[6] * p02 + A[7] * p12 + A[8] * p22)  # fmt: skip


@_jit
def _times_transpose(B, A, q, tri):
    """B A^T + Q (6-tuple) for 9-tuples B, A and a symmetric 6-tuple Q, when B A^T is
    symmetric (B = A P with P symmetric): the upper triangle only (``tri`` as ``_matvec3``)."""
    if tri:
        return (B[0] + B[1] * A[1] + B[2] * A[2] + q[0], B[1] + B[2] * A[5] + q[1], B[2] + q[2],
                B[4] + B[5] * A[5] + q[3], B[5] + q[4], B[8] + q[5])  # fmt: skip
    return (B[0] * A[0] + B[1] * A[1] + B[2] * A[2] + q[0],
            B[0] * A[3] + B[1] * A[4] + B[2] * A[5] + q[1],
            B[0] * A[6] + B[1] * A[7] + B[2] * A[8] + q[2],
            B[3] * A[3] + B[4] * A[4] + B[5] * A[5] + q[3],
            B[3] * A[6] + B[4] * A[7] + B[5] * A[8] + q[4],
            B[6] * A[6] + B[7] * A[7] + B[8] * A[8] + q[5])  # fmt: skip


@_jit
def _observation_terms(F, q, h):
    """c = F^T H, Q H and H . Q H: the parts of ``_update3`` that depend on the step only."""
    c = (F[0] * h[0] + F[3] * h[1] + F[6] * h[2], F[1] * h[0] + F[4] * h[1] + F[7] * h[2],
         F[2] * h[0] + F[5] * h[1] + F[8] * h[2])  # fmt: skip
    qh = _sym_vec(q, h)
    return c, qh, _dot3(h, qh)


@_jit
def _update3(F, P, pp, c, qh, hqh, r, tri):
    """Innovation variance S, gain K and posterior of the prior pp = F P F^T + Q.

    Pp H^T = F (P c) + Q H and S = c . P c + H . Q H + r (``_observation_terms``): the same
    numbers to rounding, but they depend on P through two products instead of four (the
    recursion is latency bound). The posterior is filterpy's Joseph form (I - K H) Pp
    (I - K H)^T + K r K^T, which equals Pp - K (Pp H^T)^T exactly for K = Pp H^T / S.
    """
    pc = _sym_vec(P, c)
    a = _matvec3(F, pc, tri)
    a = (a[0] + qh[0], a[1] + qh[1], a[2] + qh[2])
    S = _dot3(c, pc) + (hqh + r)
    w = 1.0 / S
    K = (a[0] * w, a[1] * w, a[2] * w)
    post = (pp[0] - a[0] * K[0], pp[1] - a[0] * K[1], pp[2] - a[0] * K[2],
            pp[3] - a[1] * K[1], pp[4] - a[1] * K[2], pp[5] - a[2] * K[2])  # fmt: skip
    return S, K, post


@_jit
def filter3(z, index, F_table, Q_table, tri, H, r, x0, P0, jump_state, gate, max_run,
             jump_scale, x_out, P_out, flags, jumps, loglik):  # fmt: skip
    """The forward pass (``ingest.kalman_matrix.filter_matrix``) for n <= 3 states, with scalar locals; every step's covariance is computed
    (the force model's slow bias mode never lets it converge bit for bit)."""
    N, n = x_out.shape
    h = _vec3(H.reshape((1, n)), 0, n)
    x0, P0 = x0.reshape((1, n)), P0.reshape((1, n, n))
    spike = np.zeros(N, dtype=np.uint8)
    run_len, run_start, run_old, run_S, run_last = 0, -1, 0.0, 0.0, 0.0
    identity, zero = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    x, P = _vec3(x0, 0, n), _sym3(P0, 0, n, 1.0)  # the posterior of the step before
    c, qh, hqh, c_key = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, -2  # memo: c_key's terms
    k = 0
    while k < N:
        rk = r[k] if r.size > 1 else r[0]
        key = -1 if k == 0 else index[k]  # the step's table entry (-1: none, the prior)
        if k == 0:
            F, q, x, P = identity, zero, _vec3(x0, 0, n), _sym3(P0, 0, n, 1.0)
        else:
            F, q = _mat3(F_table, key, n), _sym3(Q_table, key, n, 0.0)
        if jumps[k] != 0.0:
            q = _add_diag(q, jump_state, jumps[k])
        if key != c_key or jumps[k] != 0.0:  # same entry, no jump: the same terms, bit for bit
            c, qh, hqh = _observation_terms(F, q, h)
            c_key = key if jumps[k] == 0.0 else -2
        xp, pp = _matvec3(F, x, tri), _times_transpose(_times_sym(F, P, tri), F, q, tri)
        S, K, post = _update3(F, P, pp, c, qh, hqh, rk, tri)
        y = z[k] - h[0] * xp[0] - h[1] * xp[1] - h[2] * xp[2]
        loglik[k] = 0.0
        missing = math.isnan(z[k])
        gated = spike[k] == 1 or (y * y > gate * S and jumps[k] == 0.0)
        if gated and spike[k] == 0:
            run_len, run_start, run_old, run_S, run_last, rewind = gated_sample(
                z, k, y, S, run_len, run_start, run_old, run_S, run_last, gate, max_run,
                jump_scale, H, jump_state, spike, jumps,
            )  # fmt: skip
            if rewind:
                k = run_start
                if k > 0:  # back to the posterior before the run
                    x, P = _vec3(x_out, k - 1, n), _sym3(P_out, k - 1, n, 1.0)
                continue
        if missing or gated:
            flags[k] = FLAG_MISSING if missing else FLAG_OUTLIER
            if gated and not missing:  # counts as if on the gate: gating gains no likelihood
                loglik[k] = -0.5 * (LOG_2PI + math.log(S) + gate)
            x, P = xp, pp
        else:
            run_len = 0
            flags[k] = FLAG_CLEAN
            x = (xp[0] + K[0] * y, xp[1] + K[1] * y, xp[2] + K[2] * y)
            P = post
            loglik[k] = -0.5 * (LOG_2PI + math.log(S) + y * y / S)
        _store3(x, P, x_out, P_out, k, n)
        k += 1


@_jit
def _cofactors3(p):
    """Cofactors C (symmetric 6-tuple) and determinant of a symmetric 6-tuple: P^-1 = C / det."""
    p00, p01, p02, p11, p12, p22 = p
    c00, c01, c02 = p11 * p22 - p12 * p12, p02 * p12 - p01 * p22, p01 * p12 - p02 * p11
    C = (c00, c01, c02, p00 * p22 - p02 * p02, p01 * p02 - p00 * p12, p00 * p11 - p01 * p01)
    return C, p00 * c00 + p01 * c01 + p02 * c02


@_jit
def _gain3(M, C, w):
    """w M^T C (9-tuple) for a 9-tuple M and a symmetric 6-tuple C (the smoother gain for
    the cofactors C and w = 1 / det: the division runs alongside the products)."""
    c00, c01, c02, c11, c12, c22 = C
    return ((M[0] * c00 + M[3] * c01 + M[6] * c02) * w, (M[0] * c01 + M[3] * c11 + M[6] * c12) * w,
            (M[0] * c02 + M[3] * c12 + M[6] * c22) * w, (M[1] * c00 + M[4] * c01 + M[7] * c02) * w,
            (M[1] * c01 + M[4] * c11 + M[7] * c12) * w, (M[1] * c02 + M[4] * c12 + M[7] * c22) * w,
            (M[2] * c00 + M[5] * c01 + M[8] * c02) * w, (M[2] * c01 + M[5] * c11 + M[8] * c12) * w,
            (M[2] * c02 + M[5] * c12 + M[8] * c22) * w)  # fmt: skip


@_jit
def smooth3(index, F_table, Q_table, tri, jump_state, jumps, x_out, P_out):
    """The RTS smoother (``ingest.kalman_matrix.smooth_matrix``) for n <= 3 states, with scalar locals: the smoothed sample k+1 stays in
    registers, the filtered sample k is read and overwritten by its smoothed value."""
    N, n = x_out.shape
    if N == 0:
        return
    xs, Ps = _vec3(x_out, N - 1, n), _sym3(P_out, N - 1, n, 1.0)
    for k in range(N - 2, -1, -1):
        ti = index[k + 1]
        F = _mat3(F_table, ti, n)
        x, P = _vec3(x_out, k, n), _sym3(P_out, k, n, 1.0)
        q = _sym3(Q_table, ti, n, 0.0)
        if jumps[k + 1] != 0.0:
            q = _add_diag(q, jump_state, jumps[k + 1])
        fx, M = _matvec3(F, x, tri), _times_sym(F, P, tri)
        pp = _times_transpose(M, F, q, tri)
        C, det = _cofactors3(pp)
        G = _gain3(M, C, 1.0 / det)  # P F^T Pp^-1 = (M^T C) / det
        d0, d1, d2 = xs[0] - fx[0], xs[1] - fx[1], xs[2] - fx[2]
        xs = (x[0] + (G[0] * d0 + G[1] * d1 + G[2] * d2),
              x[1] + (G[3] * d0 + G[4] * d1 + G[5] * d2),
              x[2] + (G[6] * d0 + G[7] * d1 + G[8] * d2))  # fmt: skip
        D = (Ps[0] - pp[0], Ps[1] - pp[1], Ps[2] - pp[2],
             Ps[3] - pp[3], Ps[4] - pp[4], Ps[5] - pp[5])  # fmt: skip
        Ps = _times_transpose(_times_sym(G, D, False), G, P, False)
        _store3(xs, Ps, x_out, P_out, k, n)
