"""Fast path of the Kalman stage: the same filter, gating and RTS smoother as the filterpy
reference (``ingest.kalman.run_reference``), compiled with numba.

The numbers are the full time-varying recursion, transient included; nothing is replaced by a
steady-state gain. Every shortcut below is exact algebra (only the rounding differs from
filterpy's, far below the 1e-9 the tests check):

- models of n <= 3 states (all the stage's models: force 1 or 3, rate 2, angle 3) run in
  scalar kernels (``_filter3``, ``_smooth3``): states and symmetric covariances are tuples of
  locals, no allocation, no array loops; n < 3 is padded to 3 with constant, unobserved
  states of unit variance, whose products are exact zeros. When every transition matrix is
  unit upper triangular (every kinematic model) the products by its exact zeros and ones are
  skipped, which gives the same bits. The filter computes Pp H^T = F (P F^T H) + Q H and S
  from the previous posterior (a shorter dependency chain than through Pp), with F^T H, Q H
  and H Q H^T reused while the table entry repeats; the posterior Pp - K (Pp H^T)^T equals
  filterpy's Joseph form for K = Pp H^T / S. The smoother inverts the prior by cofactors.
  Speed (benchmarks/bench_kalman.py, 600 000 samples, filter + smoother, 2-core development
  machine): 12-12.5 M samples/s for the 3-state force model (filter ~45 % of the time,
  smoother ~55 %), 14 M/s for the 2-state rate model; less when other jobs share the cores.
- models of n >= 4 states (``_filter``, ``_smooth``: generic n, fixed scratch arrays) reuse a
  step's covariance part when its inputs are bit-for-bit those of the step before (same table
  entry, measurement variance and prior covariance, no jump), which happens once the
  covariance has converged to its floating-point fixed point; their update is the Joseph form
  expanded exactly (Pp - K h^T - h K^T + K S K^T with h = Pp H^T), and the smoother inverts
  by Gauss-Jordan elimination.

Conventions (shared with the reference): sample 0 takes the prior ``x0, P0`` without a
prediction; step k >= 1 predicts with ``F_table[index[k]]`` and ``Q_table[index[k]]`` (plus a
jump variance on state ``jump_state`` where a level change was found), then updates with the
scalar measurement ``z[k]`` of variance ``r[k]`` (``r`` may have length 1). Flags: 0 clean,
1 outlier (gated and bridged: prediction only), 2 missing (NaN, bridged).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

FLAG_CLEAN = 0
FLAG_OUTLIER = 1
FLAG_MISSING = 2
LOG_2PI = math.log(2.0 * math.pi)
# compiled once and cached; divisions follow IEEE (S > 0 always: r > 0), no Python error checks
_jit = njit(cache=True, error_model="numpy")
RUN_WAIT_FACTOR = 4  # a gated run that has not settled after 4 (max_run + 1) samples is resolved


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
def _new_level(z, start, end, settled):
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
def _resolve_run(z, start, end, old, new, margin, spike):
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
def _filter(z, index, F_table, Q_table, H, r, x0, P0, jump_state, gate, max_run, jump_scale,
            x_out, P_out, flags, jumps, loglik):  # fmt: skip
    """Forward pass with gating and rewinds; fills x_out, P_out, flags, jumps, loglik terms.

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
            margin = math.sqrt(gate * run_S) if run_len > 0 else 0.0
            settled = run_len > 0 and abs(z[k] - run_last) <= margin
            if run_len == 0:
                run_start, run_old, run_S = k, z[k] - y, c_S
            run_len += 1
            run_last = z[k]
            if run_len > max_run and (settled or run_len > RUN_WAIT_FACTOR * (max_run + 1)):
                new = _new_level(z, run_start, k, settled)
                j = _resolve_run(z, run_start, k, run_old, new, math.sqrt(gate * run_S), spike)
                jumps[j] = jump_scale * (z[j] - run_old) ** 2 / (H[jump_state] * H[jump_state])
                k, run_len = run_start, 0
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
def _smooth(index, F_table, Q_table, jump_state, jumps, x_out, P_out):
    """RTS smoother in place over the filtered x_out, P_out (filterpy's rts_smoother algebra).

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


# ---------------------------------------------------------------- n <= 3: scalar kernels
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
def _filter3(z, index, F_table, Q_table, tri, H, r, x0, P0, jump_state, gate, max_run,
             jump_scale, x_out, P_out, flags, jumps, loglik):  # fmt: skip
    """``_filter`` for n <= 3 states, with scalar locals; every step's covariance is computed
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
            margin = math.sqrt(gate * run_S) if run_len > 0 else 0.0
            settled = run_len > 0 and abs(z[k] - run_last) <= margin
            if run_len == 0:
                run_start, run_old, run_S = k, z[k] - y, S
            run_len += 1
            run_last = z[k]
            if run_len > max_run and (settled or run_len > RUN_WAIT_FACTOR * (max_run + 1)):
                new = _new_level(z, run_start, k, settled)
                j = _resolve_run(z, run_start, k, run_old, new, math.sqrt(gate * run_S), spike)
                jumps[j] = jump_scale * (z[j] - run_old) ** 2 / (H[jump_state] * H[jump_state])
                k, run_len = run_start, 0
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
def _smooth3(index, F_table, Q_table, tri, jump_state, jumps, x_out, P_out):
    """``_smooth`` for n <= 3 states, with scalar locals: the smoothed sample k+1 stays in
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
    (_filter3 if n <= 3 else _filter)(
        np.ascontiguousarray(z, dtype=np.float64), index, *tables,
        np.ascontiguousarray(H, dtype=np.float64), np.ascontiguousarray(r, dtype=np.float64),
        np.array(x0, dtype=np.float64), np.array(P0, dtype=np.float64), int(jump_state),
        float(gate), int(max_run), float(jump_scale), x_out, P_out, flags, jumps, loglik,
    )  # fmt: skip
    if smooth:
        (_smooth3 if n <= 3 else _smooth)(index, *tables, int(jump_state), jumps, x_out, P_out)
    return x_out, P_out, flags, jumps, float(loglik.sum())


def _unit_upper_triangular(F_table: np.ndarray) -> bool:
    """True when every transition matrix has ones on the diagonal and zeros below it."""
    lower = np.tril_indices(F_table.shape[1], -1)
    diagonal = np.diagonal(F_table, axis1=1, axis2=2)
    return bool(np.all(diagonal == 1.0) and np.all(F_table[:, lower[0], lower[1]] == 0.0))
