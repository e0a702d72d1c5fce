"""Noise settings from the data: a quiet segment, and maximum likelihood over the process noise."""

from __future__ import annotations

import numpy as np
import pytest

from ingest.cleaning import clean_trace
from ingest.errors import NoiseTuningError
from ingest.kalman import ChannelSettings
from ingest.noise_tuning import maximize_likelihood, quiet_segment_sigma
from ingest.recording import Provenance, Trace

SOURCE = Provenance("synthetic", "0" * 64, "known truth")
NOISE_RTOL = 0.10  # the bound; measured 0.16 % and 0.21 % (20 000 and 10 000 quiet samples)
ML_DENSITY_RTOL = 0.10  # the 10 % for noise estimates; measured 0.06 % (20 000 samples)


def test_quiet_segment_sigma_with_a_slow_drift(rng: np.random.Generator) -> None:
    t = np.arange(30_000) * 1e-3
    values = 5.0 + 0.01 * t + rng.normal(0.0, 0.03, t.size)  # an offset and a slow drift
    values[20_000:] += 4.0 * np.sin(t[20_000:])  # the stimulus starts after the quiet segment
    assert quiet_segment_sigma(t, values, start_s=0.0, end_s=19.999) == pytest.approx(
        0.03, rel=NOISE_RTOL
    )


def test_quiet_segment_needs_samples() -> None:
    t = np.arange(100) * 0.1
    with pytest.raises(
        NoiseTuningError, match=r"force: quiet segment 20.0..30.0 s: expected at least 10"
    ):
        quiet_segment_sigma(t, np.zeros(100), start_s=20.0, end_s=30.0, what="force")


def test_maximum_likelihood_recovers_the_process_noise(rng: np.random.Generator) -> None:
    # a random walk of known density q observed with known white noise (truth by construction)
    dt, q, sigma = 1e-3, 4.0, 0.02
    steps = rng.normal(0.0, np.sqrt(q * dt), 20_000)
    t = np.arange(steps.size) * dt
    z = np.cumsum(steps) + rng.normal(0.0, sigma, t.size)
    settings = ChannelSettings(model="force", measurement_sigma=sigma, bias_density=1e-12)
    _, report = clean_trace(
        Trace(channel="force", unit="N", time=t, values=z, provenance=SOURCE), settings
    )
    assert report.densities["force"] == pytest.approx(q, rel=ML_DENSITY_RTOL)
    assert report.density_method.startswith("maximum likelihood")


def test_maximize_likelihood_finds_the_peak_of_a_known_curve() -> None:
    # log-likelihood peaked at q = 3e-4 (analytic): the search must land there
    found = maximize_likelihood(lambda q: -((np.log10(q) - np.log10(3e-4)) ** 2), 1.0)
    assert found.value == pytest.approx(3e-4, rel=0.03)  # xatol 0.005 decades = 1.2 %
    assert not found.at_bound


def test_measurement_noise_in_the_report_comes_from_the_quiet_segment(
    rng: np.random.Generator,
) -> None:
    t = np.arange(40_000) * 1e-3
    z = np.where(t > 10.0, 2.0 * np.sin(t - 10.0), 0.0) + rng.normal(0.0, 0.004, t.size)
    _, report = clean_trace(
        Trace(channel="curvature", unit="1/m", time=t, values=z, provenance=SOURCE),
        ChannelSettings(model="rate"),
        quiet=(0.0, 10.0),
    )
    assert report.measurement_sigma == pytest.approx(0.004, rel=NOISE_RTOL)
    assert report.measurement_sigma_method == (
        "quiet segment 0..10 s, up to one sample before the change (residual of a line fit)"
    )
