"""Noise estimated from second differences, against signals with known noise."""

from __future__ import annotations

import numpy as np
import pytest

from ingest.errors import IngestError, NoiseEstimateError
from ingest.noise import estimate_noise_sigma, noise_problem

NOISE_RTOL = 0.10  # 4000 samples: the MAD estimate scatters by about 2 %; 10 % is the bound


def test_white_noise_on_a_smooth_signal_with_a_step(rng: np.random.Generator) -> None:
    t = np.linspace(0.0, 40.0, 4000)
    signal = 3.0 * np.sin(0.3 * t) + np.where(t > 20.0, 1.5, 0.0)  # a step is an outlier, not noise
    values = signal + rng.normal(0.0, 0.02, t.size)
    assert estimate_noise_sigma(values) == pytest.approx(0.02, rel=NOISE_RTOL)


def test_quantised_quiet_channel_gets_the_resolution_floor() -> None:
    # a logger that resolves 0.1 and sees one change: the noise is below the resolution
    values = np.array([1.0] * 6 + [1.1] * 6)
    assert estimate_noise_sigma(values) == pytest.approx(0.1 / np.sqrt(12.0), rel=1e-9)


def test_constant_and_short_channels_raise() -> None:
    with pytest.raises(ValueError, match="constant"):
        estimate_noise_sigma(np.ones(10))
    with pytest.raises(ValueError, match="at least 5"):
        estimate_noise_sigma(np.array([1.0, 2.0, np.nan]))


def test_a_constant_channel_is_an_ingest_error_that_says_to_give_sigma() -> None:
    # an IngestError: calib fit treats it as bad input (exit 2), not as an internal error
    with pytest.raises(NoiseEstimateError) as caught:
        estimate_noise_sigma(np.full(20, 1e8))
    assert isinstance(caught.value, IngestError)
    assert str(caught.value) == (
        "the channel is constant (every sample is 100000000.0); give its sigma in the manifest"
    )
    assert (
        noise_problem(np.full(20, 1e8)) == "the channel is constant (every sample is 100000000.0)"
    )
    assert noise_problem(np.array([1.0, 1.0, 1.0, 1.0, 1.0 + 1e-12])) is None
