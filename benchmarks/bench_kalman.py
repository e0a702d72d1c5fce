"""Benchmark: Kalman filter + RTS smoother, numba fast path against the filterpy reference.

Scenario: a 10-minute 1 kHz force log (600 000 samples): steps of 10 and 5 N, a 0.6 N linear
drift, 0.05 N white noise and 300 spikes, cleaned with the force model (force + drifting bias,
3 states) at fixed noise settings, gating on. The fast path runs the whole log; filterpy
(``ingest.kalman.run_reference``: KalmanFilter predict/update + rts_smoother, per-sample
Python) runs the first ``--reference-samples`` samples, and its rate is extrapolated to the
whole log: its cost per sample does not depend on the length (it is a plain loop), which the
benchmark checks by timing two subset lengths. The two paths are also compared on that subset.
Peak memory of the fast path is traced with tracemalloc (numpy allocations; the compiled
kernel allocates only n x n scratch) and divided by the size of its input and output arrays.
Also timed: a 2-state model (value + rate, e.g. strain) on a 600 000-sample sine (the fast
path's scalar kernels run it padded to 3 states), and the maximum-likelihood choice of the
process noise on the whole force log.

    python benchmarks/bench_kalman.py [--quick]

The last line printed is one JSON object (benchmark contract in DESIGN.md).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
import tracemalloc

import _support  # noqa: F401  (this checkout and tests/ on sys.path: see _support.py)
import numpy as np

from ingest.cleaning import build_model, clean_series
from ingest.kalman import ChannelSettings, FilterRun, filter_values

N_SAMPLES = 600_000
RATE_HZ = 1000.0
SIGMA = 0.05  # N
SETTINGS = ChannelSettings(model="force")


def force_log(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Time [s] and force [N] of the scenario."""
    t = np.arange(n) / RATE_HZ
    truth = np.where(t % 20.0 > 10.0, 10.0, 0.0) + np.where(t % 20.0 > 15.0, 5.0, 0.0)
    z = truth + 0.001 * t + rng.normal(0.0, SIGMA, n)
    spikes = rng.choice(n, max(1, n // 2000), replace=False)
    z[spikes] += rng.choice([-1.0, 1.0], spikes.size) * 1.5
    return t, z


def best_seconds(function, repeats: int) -> float:
    """Median wall time of ``repeats`` calls after one warm-up call."""
    function()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def max_relative_difference(a: FilterRun, b: FilterRun) -> tuple[float, float]:
    """(states, covariances) differences, scaled as in tests/unit/ingest/test_kalman_fast.py."""
    dx = np.max(np.abs(a.states - b.states) / np.max(np.abs(b.states), axis=0))
    d = np.sqrt(np.einsum("kii->ki", b.covariances))
    dP = np.max(np.abs(a.covariances - b.covariances) / (d[:, :, None] * d[:, None, :]))
    return float(dx), float(dP)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="under a minute")
    parser.add_argument("--reference-samples", type=int, default=None,
                        help="filterpy subset length (default 20 000, quick 5 000)")  # fmt: skip
    args = parser.parse_args()
    repeats = 5 if args.quick else 15
    n_ref = args.reference_samples or (5_000 if args.quick else 20_000)

    rng = np.random.default_rng(20261213)
    t, z = force_log(rng, N_SAMPLES)
    model = build_model("force", t, z, sigma=SIGMA, density=1e-6, bias_density=None)

    def fast() -> FilterRun:
        return filter_values(model, t, z, settings=SETTINGS, path="fast")

    fast_s = best_seconds(fast, repeats)
    tracemalloc.start()
    run = fast()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    io_bytes = (
        t.nbytes
        + z.nbytes
        + sum(a.nbytes for a in (run.states, run.covariances, run.flags, run.jumps))
    )

    def reference(n: int) -> FilterRun:
        return filter_values(model, t[:n], z[:n], settings=SETTINGS, path="reference")

    ref_repeats = 2 if args.quick else 3
    ref_half_s = best_seconds(lambda: reference(n_ref // 2), ref_repeats)
    ref_s = best_seconds(lambda: reference(n_ref), ref_repeats)
    dx, dP = max_relative_difference(
        filter_values(model, t[:n_ref], z[:n_ref], settings=SETTINGS), reference(n_ref)
    )

    # a 2-state model (strain, temperature), on the same scalar kernels as the force model
    strain = np.sin(t) + rng.normal(0.0, 0.01, t.size)
    rate_model = build_model("rate", t, strain, sigma=0.01, density=1.0, bias_density=None)
    rate_s = best_seconds(
        lambda: filter_values(rate_model, t, strain, settings=ChannelSettings(model="rate")),
        repeats,
    )

    start = time.perf_counter()
    _, report = clean_series(
        "force", "N", t, values=z, settings=ChannelSettings(model="force", measurement_sigma=SIGMA)
    )
    tuning_s = time.perf_counter() - start

    fast_rate = N_SAMPLES / fast_s
    ref_rate = n_ref / ref_s
    figures = {
        "samples": N_SAMPLES,
        "fast_samples_per_s": round(fast_rate),
        "filterpy_samples_per_s": round(ref_rate),
        "filterpy_subset_samples": n_ref,
        "filterpy_rate_half_subset_over_full": round((n_ref / 2 / ref_half_s) / ref_rate, 3),
        "filterpy_extrapolated_s_for_600k": round(N_SAMPLES / ref_rate, 1),
        "ratio_fast_to_filterpy": round(fast_rate / ref_rate, 1),
        "fast_s_for_600k": round(fast_s, 4),
        "fast_rate_model_samples_per_s": round(N_SAMPLES / rate_s),
        "fast_peak_memory_MB": round(peak / 1e6, 1),
        "input_output_MB": round(io_bytes / 1e6, 1),
        "peak_memory_over_input_output": round(peak / io_bytes, 2),
        "max_rel_diff_states": dx,
        "max_rel_diff_covariances": dP,
        "outliers_flagged": int(np.sum(run.flags == 1)),
        "ml_tuning_s_for_600k": round(tuning_s, 2),
        "ml_filter_runs": int(report.density_method.split("(")[1].split()[0]),
    }
    units = {
        "samples": "1", "fast_samples_per_s": "1/s", "filterpy_samples_per_s": "1/s",
        "filterpy_subset_samples": "1", "filterpy_rate_half_subset_over_full": "1",
        "filterpy_extrapolated_s_for_600k": "s", "ratio_fast_to_filterpy": "1",
        "fast_s_for_600k": "s", "fast_rate_model_samples_per_s": "1/s", "fast_peak_memory_MB": "MB", "input_output_MB": "MB",
        "peak_memory_over_input_output": "1", "max_rel_diff_states": "1",
        "max_rel_diff_covariances": "1", "outliers_flagged": "1", "ml_tuning_s_for_600k": "s",
        "ml_filter_runs": "1",
    }  # fmt: skip
    print(
        f"600 000 samples, filter + smoother: fast {fast_s * 1e3:.1f} ms ({fast_rate / 1e6:.2f} M/s); "
        f"filterpy {ref_rate:.0f}/s on {n_ref} samples (extrapolated {N_SAMPLES / ref_rate:.0f} s); "
        f"ratio {fast_rate / ref_rate:.0f}; peak memory {peak / 1e6:.1f} MB = "
        f"{peak / io_bytes:.2f} x input+output; max rel diff {dx:.1e} (x), {dP:.1e} (P)"
    )
    print(json.dumps({"benchmark": "kalman", "figures": figures, "units": units}))


if __name__ == "__main__":
    main()
