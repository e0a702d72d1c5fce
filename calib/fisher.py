"""Fisher information of weighted least squares, and what it predicts for target parameters.

Pure numerics, no I/O. With weighted residuals r(x) = (model(x) - data) / sigma and white
Gaussian noise, the Fisher information of x is F = J^T J (J = dr/dx), and the Cramer-Rao bound
on the covariance of an unbiased estimate is F^-1. Information from independent experiments
adds. The covariance of the target parameters, every other parameter being estimated too
(nuisances), is the inverse of the Schur complement F_tt - F_tn F_nn^-1 F_nt, which equals the
target block of F^-1.

Criteria of a planned experiment, both invariant to the parameters' units:

- D-optimal: ``d_gain = log det C_before - log det C_after`` of the target block (nats; the
  log of the factor by which the volume of the confidence ellipsoid squared shrinks);
- A-optimal: ``a_gain = 1 - mean_i(C_after_ii / C_before_ii)``, the mean fractional decrease
  of the targets' variances (the trace of the covariance with each target scaled by its
  standard error before, so that parameters in Pa and in degC count alike).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

Residuals = Callable[[np.ndarray], np.ndarray]


def jacobian(
    residuals: Residuals,
    x: np.ndarray,
    steps: np.ndarray,
    *,
    lower: np.ndarray | None = None,
    upper: np.ndarray | None = None,
) -> np.ndarray:
    """d residuals / d x, one column per parameter: central differences with ``steps[i]``
    (error O(h^2)); one-sided (O(h)) where a central step would leave [lower, upper]."""
    x = np.asarray(x, dtype=float)
    steps = np.asarray(steps, dtype=float)
    if steps.shape != x.shape or not np.all(steps > 0):
        raise ValueError("jacobian: expected one positive step per parameter")
    lower = np.full(x.shape, -np.inf) if lower is None else np.asarray(lower, dtype=float)
    upper = np.full(x.shape, np.inf) if upper is None else np.asarray(upper, dtype=float)
    columns = []
    centre = None
    for i, h in enumerate(steps):
        up, down = x.copy(), x.copy()
        up[i] = min(x[i] + h, upper[i])
        down[i] = max(x[i] - h, lower[i])
        if up[i] == x[i] or down[i] == x[i]:  # at a bound: one side, the centre's residuals
            centre = residuals(x) if centre is None else centre
            r_up = centre if up[i] == x[i] else residuals(up)
            r_down = centre if down[i] == x[i] else residuals(down)
        else:
            r_up, r_down = residuals(up), residuals(down)
        columns.append((r_up - r_down) / (up[i] - down[i]))
    return np.column_stack(columns) if columns else np.zeros((0, 0))


def information(weighted_jacobian: np.ndarray) -> np.ndarray:
    """Fisher information J^T J of weighted residuals (unit noise after weighting)."""
    j = np.asarray(weighted_jacobian, dtype=float)
    return j.T @ j


def embed(block: np.ndarray, columns: Sequence[int], size: int) -> np.ndarray:
    """A size x size matrix with ``block`` at rows and columns ``columns`` (others zero)."""
    out = np.zeros((size, size))
    index = np.asarray(columns, dtype=int)
    out[np.ix_(index, index)] = block
    return out


# an eigenvalue of the information scaled to unit diagonal below this: a direction the data do
# not determine (a singular value of the column-normalised Jacobian below 1e-6, the rank
# tolerance of calib.identification)
SINGULAR = 1e-12


def target_covariance(info: np.ndarray, targets: Sequence[int]) -> np.ndarray:
    """Covariance of the ``targets`` (indices into ``info``) with all other parameters estimated:
    the inverse of the Schur complement of the nuisance block.

    The matrix is first scaled to unit diagonal (the covariance is invariant to units, its
    conditioning is not). A nuisance without information (a zero column of J) is uncoupled and
    left out; nuisances confounded among themselves are handled by the pseudo-inverse. A target
    the data do not determine (alone or with the others) raises numpy's LinAlgError.
    """
    info = np.asarray(info, dtype=float)
    diagonal = np.diag(info)
    t = np.asarray(targets, dtype=int)
    if np.any(diagonal[t] <= 0):
        raise np.linalg.LinAlgError("a target has no information (zero column)")
    others = np.setdiff1d(np.arange(info.shape[0]), t)
    n = others[diagonal[others] > 0]
    scale = np.zeros(diagonal.shape)
    used = np.concatenate([t, n])
    scale[used] = 1.0 / np.sqrt(diagonal[used])
    scaled = info * np.outer(scale, scale)
    schur = scaled[np.ix_(t, t)]
    if n.size:
        coupling = scaled[np.ix_(t, n)]
        nuisance = np.linalg.pinv(scaled[np.ix_(n, n)], rcond=SINGULAR, hermitian=True)
        schur = schur - coupling @ nuisance @ coupling.T
    if np.linalg.eigvalsh(schur).min() <= SINGULAR:
        raise np.linalg.LinAlgError("the targets are not determined (rank-deficient)")
    covariance = np.linalg.inv(schur)
    return covariance * np.outer(scale[t], scale[t])


def d_gain(before: np.ndarray, after: np.ndarray) -> float:
    """log det before - log det after (nats): the D-optimal gain, > 0 when ``after`` is smaller."""
    sign_b, logdet_b = np.linalg.slogdet(before)
    sign_a, logdet_a = np.linalg.slogdet(after)
    if sign_b <= 0 or sign_a <= 0:
        raise np.linalg.LinAlgError("a covariance is not positive definite")
    return float(logdet_b - logdet_a)


def a_gain(before: np.ndarray, after: np.ndarray) -> float:
    """1 - mean(after_ii / before_ii): the A-optimal gain on variances scaled by ``before``."""
    return float(1.0 - np.mean(np.diag(after) / np.diag(before)))
