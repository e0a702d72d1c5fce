"""The cleaning stage on synthetic signals with known truth: noise, drift, spikes, derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from ingest.cleaning import CleaningSettings, clean_recording, clean_trace
from ingest.errors import FilterSettingError
from ingest.kalman import ChannelSettings, kinematic_block
from ingest.recording import Provenance, Recording, Trace

SOURCE = Provenance("synthetic", "0" * 64, "known truth")
RMSE_FACTOR_FORCE = 20.0  # steps held 5 s at 1 kHz: averaging ~5000 samples; measured 1200x
RMSE_FACTOR_ANGLE = 5.0  # a 1 Hz sine at 1 kHz is smooth over ~50 samples; measured 8.3x
RMSE_FACTOR_TEMPERATURE = (
    3.0  # 100 Hz, 2 s rise: the onset kink limits any q to ~4x (measured 4.06)
)
DRIFT_RESIDUAL_SIGMAS = 0.25  # clean force RMS error, in noise sigmas, after a 24-sigma drift
VELOCITY_RTOL = 0.02  # velocity RMS error / amplitude; measured 0.6 % (np.gradient: 134 %)


def spikes_at(
    rng: np.random.Generator, n: int, count: int, size: float
) -> tuple[np.ndarray, np.ndarray]:
    """``count`` spike positions (apart from the ends) and signed amplitudes of 10..30 ``size``."""
    where = np.sort(rng.choice(np.arange(50, n - 50), count, replace=False))
    return where, rng.choice([-1.0, 1.0], count) * rng.uniform(10.0, 30.0, count) * size


def force_case(
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Force steps 0 / 10 / 15 N, a 1.2 N linear drift, 0.05 N noise and 30 spikes, 60 s at 1 kHz."""
    t = np.arange(60_000) * 1e-3
    truth = np.where(t % 20.0 > 10.0, 10.0, 0.0) + np.where(t % 20.0 > 15.0, 5.0, 0.0)
    drift = 0.02 * t
    z = truth + drift + rng.normal(0.0, 0.05, t.size)
    where, size = spikes_at(rng, t.size, 30, 0.05)
    z[where] += size
    return t, truth, drift, z, where


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)))


def test_force_steps_drift_and_spikes(rng: np.random.Generator) -> None:
    t, truth, drift, z, where = force_case(rng)
    run, report = clean_trace(
        Trace(channel="force", unit="N", time=t, values=z, provenance=SOURCE),
        ChannelSettings(model="force"),
    )
    force, bias = run.states[:, 0], run.states[:, 1]
    raw_error = rmse(z, truth)
    assert rmse(force, truth) * RMSE_FACTOR_FORCE < raw_error
    # the drift (24 sigma over the record) is removed: it went into the bias state
    assert rmse(force, truth) < DRIFT_RESIDUAL_SIGMAS * 0.05
    assert rmse(bias, drift) < DRIFT_RESIDUAL_SIGMAS * 0.05
    # every spike is flagged, no clean sample is
    np.testing.assert_array_equal(np.flatnonzero(run.flags == 1), where)
    assert report.outliers == where.size and report.missing == 0
    assert report.measurement_sigma == pytest.approx(0.05, rel=0.1)  # MAD estimate, as ingest.noise


def test_angle_sine_with_velocity_and_mis_tracked_frames(rng: np.random.Generator) -> None:
    t = np.arange(10_000) * 1e-3
    truth = 1.0 * np.sin(2.0 * np.pi * t)
    velocity = 2.0 * np.pi * np.cos(2.0 * np.pi * t)
    z = truth + rng.normal(0.0, 0.01, t.size)
    where, size = spikes_at(rng, t.size, 12, 0.01)
    z[where] += size
    run, report = clean_trace(
        Trace(channel="angle", unit="rad", time=t, values=z, provenance=SOURCE),
        ChannelSettings(model="angle"),
    )
    clean = np.ones(t.size, dtype=bool)
    clean[where] = False
    assert rmse(run.states[:, 0], truth) * RMSE_FACTOR_ANGLE < rmse(z[clean], truth[clean])
    assert rmse(run.states[:, 1], velocity) < VELOCITY_RTOL * 2.0 * np.pi
    np.testing.assert_array_equal(np.flatnonzero(run.flags == 1), where)
    assert report.density_method.startswith("maximum likelihood")


def test_temperature_rise_with_missing_samples(rng: np.random.Generator) -> None:
    t = np.arange(2_000) * 1e-2
    truth = 23.0 + 40.0 * (1.0 - np.exp(-np.clip(t - 2.0, 0.0, None) / 2.0))
    z = truth + rng.normal(0.0, 0.2, t.size)
    gaps = np.array([300, 301, 302, 1200])
    z[gaps] = np.nan
    run, report = clean_trace(
        Trace(channel="temperature", unit="degC", time=t, values=z, provenance=SOURCE),
        ChannelSettings(model="rate"),
    )
    finite = np.isfinite(z)
    assert rmse(run.states[:, 0], truth) * RMSE_FACTOR_TEMPERATURE < rmse(z[finite], truth[finite])
    np.testing.assert_array_equal(np.flatnonzero(run.flags == 2), gaps)
    assert report.missing == gaps.size and report.outliers == 0
    sigma = np.sqrt(run.covariances[:, 0, 0])
    assert sigma[301] > sigma[250]  # a bridged gap is less certain than its neighbours


def test_smoother_sigma_matches_the_actual_error(rng: np.random.Generator) -> None:
    # with the true noise settings, the 1-sigma from the smoother covariance is the spread of
    # the actual error (the fit uses it as weight): the normalised error has unit RMS
    dt, q, sigma = 1e-3, 50.0, 0.05
    F, Q = kinematic_block(2, dt, q)
    L = np.linalg.cholesky(Q)
    x, truth = np.zeros(2), np.empty(20_000)
    for k in range(truth.size):
        x = F @ x + L @ rng.normal(size=2)
        truth[k] = x[0]
    t = np.arange(truth.size) * dt
    z = truth + rng.normal(0.0, sigma, t.size)
    settings = ChannelSettings(model="rate", measurement_sigma=sigma, density=q)
    run, _ = clean_trace(
        Trace(channel="strain", unit="1", time=t, values=z, provenance=SOURCE), settings
    )
    normalised = (run.states[:, 0] - truth) / np.sqrt(run.covariances[:, 0, 0])
    assert float(np.sqrt(np.mean(normalised**2))) == pytest.approx(
        1.0, abs=0.1
    )  # 20 000 correlated samples


def test_clean_recording_gives_sigma_velocity_and_a_report(rng: np.random.Generator) -> None:
    t, truth, _, z, where = force_case(rng)
    angle = np.sin(t) + rng.normal(0.0, 0.01, t.size)
    current = np.where(t > 1.0, 0.45, 0.0)
    recording = Recording(
        "synthetic",
        {
            "force": Trace(channel="force", unit="N", time=t, values=z, provenance=SOURCE),
            "angle": Trace(channel="angle", unit="rad", time=t, values=angle, provenance=SOURCE),
            "current": Trace(
                channel="current", unit="A", time=t, values=current, provenance=SOURCE
            ),
        },
    )
    cleaned = clean_recording(recording, CleaningSettings(quiet_segment=(0.0, 1.0)))
    clean = cleaned.recording
    assert set(clean.channels) == {"force", "angle", "current", "angular_velocity"}
    assert clean["force"].sigma is not None and clean["angular_velocity"].unit == "rad/s"
    np.testing.assert_array_equal(clean["current"].values, current)  # drives pass through
    report = cleaned.report()["channels"]
    assert report["force"]["outliers"] == where.size
    assert report["force"]["measurement_sigma_method"].startswith("quiet segment 0..1 s")
    assert "current" not in report
    off = clean_recording(recording, CleaningSettings(enabled=False))
    assert off.recording is recording and not off.enabled


def test_halving_the_process_noise_smooths_more(rng: np.random.Generator) -> None:
    t = np.arange(5_000) * 1e-3
    z = np.sin(2.0 * np.pi * t) + rng.normal(0.0, 0.01, t.size)
    recording = Recording(
        "s", {"angle": Trace(channel="angle", unit="rad", time=t, values=z, provenance=SOURCE)}
    )
    base = clean_recording(recording, CleaningSettings())
    half = clean_recording(recording, CleaningSettings(process_noise_factor=0.5))
    ratio = (
        half.channels["angle"].report.densities["angle"]
        / base.channels["angle"].report.densities["angle"]
    )
    assert ratio == pytest.approx(0.5, rel=1e-12)
    assert np.median(half.recording["angle"].sigma) < np.median(base.recording["angle"].sigma)


def test_bad_settings_name_the_setting() -> None:
    with pytest.raises(FilterSettingError, match="expected force, angle or rate, found 'spline'"):
        ChannelSettings(model="spline")
    with pytest.raises(FilterSettingError, match="process_noise_factor"):
        CleaningSettings(process_noise_factor=0.0)
