"""The numba fast path gives filterpy's numbers (the reference path), transient included."""

from __future__ import annotations

import numpy as np
import pytest

from ingest.kalman import (
    GATE_CHI2,
    JUMP_SCALE,
    MAX_SPIKE_RUN,
    ChannelSettings,
    angle_model,
    filter_values,
    force_model,
    rate_model,
    run_reference,
)
from ingest.kalman_fast import _unit_upper_triangular, run_fast

FAST_RTOL = 1e-9  # the bound: same numbers as filterpy to 1e-9 relative
N_RANDOM_MODELS = 6  # dimensions 1..4, each with gating, missing samples and several step tables


def assert_same_numbers(reference: tuple, fast: tuple) -> None:
    """States to FAST_RTOL of each state's largest magnitude; covariances to FAST_RTOL of
    sqrt(P_ii P_jj) (the scale of a correlation); flags and jump positions exactly."""
    x_ref, P_ref, flags_ref, jumps_ref, loglik_ref = reference
    x_fast, P_fast, flags_fast, jumps_fast, loglik_fast = fast
    np.testing.assert_array_equal(flags_fast, flags_ref)
    np.testing.assert_array_equal(jumps_fast > 0, jumps_ref > 0)
    scale_x = np.max(np.abs(x_ref), axis=0)
    assert np.all(np.abs(x_fast - x_ref) <= FAST_RTOL * scale_x)
    d = np.sqrt(np.einsum("kii->ki", P_ref))
    scale_P = d[:, :, None] * d[:, None, :]
    assert np.all(np.abs(P_fast - P_ref) <= FAST_RTOL * scale_P)
    assert loglik_fast == pytest.approx(loglik_ref, rel=FAST_RTOL)


def random_case(rng: np.random.Generator, n: int, N: int) -> tuple:
    """A random stable model (n states, 3 step tables), its simulated data, spikes and gaps."""
    tables = 3
    # 0.99 x a random orthogonal matrix: every product of tables shrinks, so the data stay bounded
    F = np.stack([0.99 * np.linalg.qr(rng.normal(size=(n, n)))[0] for _ in range(tables)])
    B = rng.normal(size=(tables, n, n)) * 0.1
    Q = B @ np.transpose(B, (0, 2, 1)) + 1e-6 * np.eye(n)
    H = rng.normal(size=n)
    r = rng.uniform(0.05, 1.0, N)  # per-sample measurement variance
    index = rng.integers(0, tables, N)
    x, z = rng.normal(size=n), np.empty(N)
    for k in range(N):
        x = F[index[k]] @ x + B[index[k]] @ rng.normal(size=n)
        z[k] = H @ x + rng.normal() * np.sqrt(r[k])
    spikes = rng.choice(np.arange(10, N), 8, replace=False)
    z[spikes] += rng.choice([-1.0, 1.0], 8) * 30.0 * np.std(np.diff(z))  # far beyond the gate
    z[rng.choice(np.arange(10, N), 3, replace=False)] = np.nan
    x0, P0 = np.zeros(n), np.diag(rng.uniform(1.0, 10.0, n))
    jump_state = int(np.argmax(np.abs(H)))
    return z, index, F, Q, H, r, x0, P0, jump_state


@pytest.mark.parametrize("smooth", [False, True])
def test_random_models_and_inputs(rng: np.random.Generator, smooth: bool) -> None:
    for trial in range(N_RANDOM_MODELS):
        n = 1 + trial % 4
        args = random_case(rng, n, 1500)
        settings = (GATE_CHI2, MAX_SPIKE_RUN, JUMP_SCALE, smooth)
        reference = run_reference(*args, *settings)
        fast = run_fast(*args, *settings)
        assert np.sum(reference[2] == 1) >= 8  # the injected spikes were gated
        assert_same_numbers(reference, fast)


def test_transient_from_a_wide_prior_is_not_a_steady_state_gain(rng: np.random.Generator) -> None:
    # the first samples after a wide prior have much larger covariances than the converged
    # ones: equality there shows the fast path runs the full time-varying recursion
    model = rate_model(0.01, 1.0, 1.0)
    t = np.arange(400) * 1e-3
    z = np.sin(3.0 * t) + rng.normal(0.0, 0.01, t.size)
    settings = ChannelSettings(model="rate")
    reference = filter_values(model, t, z, settings=settings, path="reference", smooth=False)
    fast = filter_values(model, t, z, settings=settings, path="fast", smooth=False)
    assert reference.covariances[1, 1, 1] > 10.0 * reference.covariances[-1, 1, 1]
    assert_same_numbers(
        (
            reference.states,
            reference.covariances,
            reference.flags,
            reference.jumps,
            reference.log_likelihood,
        ),
        (fast.states, fast.covariances, fast.flags, fast.jumps, fast.log_likelihood),
    )


@pytest.mark.parametrize("name", ["force", "angle", "rate"])
def test_quantity_models_with_steps_spikes_and_jittered_clock(
    rng: np.random.Generator, name: str
) -> None:
    t = np.cumsum(rng.uniform(0.9e-3, 1.1e-3, 3000))  # a jittered clock: many step tables
    truth = np.where(t > 1.5, 2.0, 0.0) + 0.3 * np.sin(4.0 * t)
    z = truth + rng.normal(0.0, 0.02, t.size)
    z[[400, 1200, 2500]] += 1.0  # spikes of 50 sigma
    model = {
        "force": force_model(0.02, 1e-2, 1e-6, bias_rate_sigma=0.01),
        "angle": angle_model(0.02, 1e3, 10.0, acceleration_sigma=1e3),
        "rate": rate_model(0.02, 10.0, 10.0),
    }[name]
    settings = ChannelSettings(model=name)
    reference = filter_values(model, t, z, settings=settings, path="reference")
    fast = filter_values(model, t, z, settings=settings, path="fast")
    assert set(np.flatnonzero(reference.flags == 1)) >= {400, 1200, 2500}
    assert np.any(reference.jumps > 0)  # the step at 1.5 s is a level change
    assert_same_numbers(
        (reference.states, reference.covariances, reference.flags, reference.jumps, reference.log_likelihood),
        (fast.states, fast.covariances, fast.flags, fast.jumps, fast.log_likelihood),
    )  # fmt: skip


def kinematic_case(rng: np.random.Generator, n: int, N: int) -> tuple:
    """A random model with unit upper triangular transitions (the scalar kernels' fast case),
    per-sample variances, spikes, gaps and a level step (a found jump)."""
    tables = 4
    F = np.stack([np.eye(n) + np.triu(rng.normal(size=(n, n)) * 0.01, 1) for _ in range(tables)])
    B = rng.normal(size=(tables, n, n)) * 0.01
    Q = B @ np.transpose(B, (0, 2, 1)) + 1e-6 * np.eye(n)
    H = np.zeros(n)
    H[0] = 1.0
    r = rng.uniform(0.5, 2.0, N) * 1e-2
    index = rng.integers(0, tables, N)
    z = np.cumsum(rng.normal(0.0, 0.01, N)) + rng.normal(0.0, 0.1, N)
    z[N // 2 :] += 5.0  # 50 sigma: a level change, not a spike
    z[rng.choice(np.arange(10, N // 2 - 10), 6, replace=False)] += 3.0
    z[rng.choice(np.arange(10, N), 3, replace=False)] = np.nan
    x0, P0 = np.zeros(n), np.diag(rng.uniform(1.0, 10.0, n))
    return z, index, F, Q, H, r, x0, P0, 0


@pytest.mark.parametrize("smooth", [False, True])
@pytest.mark.parametrize("n", [1, 2, 3])
def test_scalar_kernels_on_triangular_models(
    rng: np.random.Generator, n: int, smooth: bool
) -> None:
    # n <= 3 runs padded to 3 states, with the products by the exact zeros and ones of a unit
    # upper triangular F skipped: each dimension, with gating, a jump, gaps and varying r
    args = kinematic_case(rng, n, 2000)
    assert _unit_upper_triangular(args[2])
    settings = (GATE_CHI2, MAX_SPIKE_RUN, JUMP_SCALE, smooth)
    reference = run_reference(*args, *settings)
    assert np.sum(reference[2] == 1) >= 6 and np.sum(reference[2] == 2) == 3
    assert np.any(reference[3] > 0)
    assert_same_numbers(reference, run_fast(*args, *settings))


def test_triangular_detection(rng: np.random.Generator) -> None:
    F = np.stack([np.eye(3) + np.triu(rng.normal(size=(3, 3)), 1) for _ in range(2)])
    assert _unit_upper_triangular(F)
    F[1, 2, 1] = 1e-300  # one entry below the diagonal: the general products
    assert not _unit_upper_triangular(F)
    assert not _unit_upper_triangular(2.0 * np.eye(3)[None])
