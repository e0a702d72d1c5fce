"""The cleaning stage as `calib fit` runs it: the quiet segment before the first step, the
manifest's sigma, and constant channels (issue 11, items 5 and 7)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.stats import chi2

from calib.cleaning_stage import clean_session, quiet_segment
from calib.errors import bad_input_errors
from ingest.errors import ManifestError
from ingest.noise_tuning import quiet_samples, quiet_segment_sigma
from ingest.session import load_session

RATE_HZ = 10.0  # the case: a 10 Hz logger, the current switched on at 4.0 s
STEP_S = 4.0
T_SIGMA_C = 0.093  # the thermocouple's known white noise [degC]
X_SIGMA_MM = 0.002  # the displacement's known white noise [mm]
QUIET_P = 1e-6  # two-sided probability that a correct sigma estimate falls outside the bounds
SI_RTOL = 1e-12  # a sigma converted mm -> m is a product of two short decimals: a few ulps


def sigma_bounds(samples: int) -> tuple[float, float]:
    """Bounds of sigma_hat / sigma from a line fit to ``samples`` white-noise samples: with
    n - 2 degrees of freedom, (n - 2) sigma_hat^2 / sigma^2 is chi-square(n - 2)."""
    dof = samples - 2
    low, high = chi2.ppf([QUIET_P / 2, 1 - QUIET_P / 2], dof)
    return math.sqrt(low / dof), math.sqrt(high / dof)


def heating(t: np.ndarray, onset_s: float) -> np.ndarray:
    """Thermocouple reading [degC]: 23 degC, then a fast rise from ``onset_s`` (a sample at the
    onset already carries most of it, as a logger that stamps the end of its averaging does)."""
    rise = 35.0 * (1.0 - np.exp(-(t - onset_s + 0.1) / 0.15))
    return 23.0 + np.where(t >= onset_s, rise, 0.0)


def write_session(folder: Path, columns: dict[str, np.ndarray], channels: dict, **manifest) -> Path:
    """A session folder: session.yaml and log.csv (t_s first, then ``columns``)."""
    names = list(columns)
    rows = np.column_stack([columns[n] for n in names])
    lines = [",".join(names)] + [",".join(f"{v:.10g}" for v in row) for row in rows]
    (folder / "log.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    document = {
        "session": "s1",
        "device": "sma_wire",
        "ambient_c": 23.0,
        "geometry": {"wire": {"diameter_m": 2.54e-4, "length_m": 0.1}},
        "protocol": {"kind": "current", "unit": "A",
                     "steps": [[0.0, 0.0], [STEP_S, 0.6], [8.0, 0.0]]},  # fmt: skip
        "sensors": {"logger": {"file": "log.csv", "format": "csv",
                               "time": {"column": "t_s", "unit": "s"}, "channels": channels}},
    } | manifest  # fmt: skip
    (folder / "session.yaml").write_text(yaml.safe_dump(document), encoding="utf-8")
    return folder


def wire_session(folder: Path, rng: np.random.Generator, onset_s: float, **temperature) -> Path:
    t = np.arange(int(12 * RATE_HZ)) / RATE_HZ
    temp = heating(t, onset_s) + rng.normal(0.0, T_SIGMA_C, t.size)
    x_mm = 0.5 * (heating(t, onset_s) - 23.0) / 35.0 + rng.normal(0.0, X_SIGMA_MM, t.size)
    channels = {"temperature": {"column": "T_C", "unit": "degC"} | temperature,
                "displacement": {"column": "x_mm", "unit": "mm"}}  # fmt: skip
    return write_session(folder, {"t_s": t, "T_C": temp, "x_mm": x_mm}, channels)


@pytest.mark.parametrize(
    "onset_s",
    [STEP_S, STEP_S - 1.0 / RATE_HZ],
    ids=["response at the step's sample", "response one sample early (latency, sync offset)"],
)
def test_the_quiet_segment_stops_before_the_first_step(
    tmp_path: Path, rng: np.random.Generator, onset_s: float
) -> None:
    session = load_session(wire_session(tmp_path, rng, onset_s))
    assert quiet_segment(session) == (0.0, STEP_S)
    t = session.recording["temperature"].time
    used = quiet_samples(t, 0.0, STEP_S)
    assert t[used].max() == pytest.approx(STEP_S - 2.0 / RATE_HZ)  # 3.8 s: 3.9 s and 4.0 s left out
    report = clean_session(session).channels["temperature"].report
    low, high = sigma_bounds(int(used.sum()))
    assert low < report.measurement_sigma / T_SIGMA_C < high  # the issue found 4.19 / 0.093 = 45
    assert report.measurement_sigma_method.startswith("quiet segment 0..4 s")


def test_quiet_segment_sigma_leaves_out_the_sample_before_the_change(
    rng: np.random.Generator,
) -> None:
    # wherever the change falls between two samples, the one before it is not used
    t = np.arange(100) / RATE_HZ
    for change_s in (4.0, 3.95, 3.91, 3.99):
        x = rng.normal(0.0, T_SIGMA_C, t.size)
        x[t >= change_s - 1.0 / RATE_HZ] += 30.0  # the response starts one period early
        low, high = sigma_bounds(39)
        assert low < quiet_segment_sigma(t, x, start_s=0.0, end_s=change_s) / T_SIGMA_C < high
        assert np.count_nonzero(quiet_samples(t, 0.0, change_s)) == 39  # 0.0 .. 3.8 s


def test_the_manifest_sigma_is_the_measurement_noise(
    tmp_path: Path, rng: np.random.Generator
) -> None:
    folder = wire_session(tmp_path, rng, STEP_S, sigma=0.25)
    text = (folder / "session.yaml").read_text(encoding="utf-8")
    manifest = yaml.safe_load(text)
    manifest["sensors"]["logger"]["channels"]["displacement"]["sigma"] = 0.01  # mm
    (folder / "session.yaml").write_text(yaml.safe_dump(manifest), encoding="utf-8")
    cleaned = clean_session(load_session(folder))
    temperature = cleaned.channels["temperature"].report
    assert temperature.measurement_sigma == 0.25
    assert temperature.measurement_sigma_method == "given in session.yaml"
    displacement = cleaned.channels["displacement"].report
    assert displacement.measurement_sigma == pytest.approx(1e-5, rel=SI_RTOL)  # 0.01 mm in m
    assert displacement.measurement_sigma_method == "given in session.yaml"


def stress_session(folder: Path, rng: np.random.Generator, **stress) -> Path:
    """A wire session whose stress column reads exactly 100 MPa throughout."""
    t = np.arange(int(12 * RATE_HZ)) / RATE_HZ
    temp = heating(t, STEP_S) + rng.normal(0.0, T_SIGMA_C, t.size)
    channels = {"temperature": {"column": "T_C", "unit": "degC"},
                "stress": {"column": "S_MPa", "unit": "MPa"} | stress}  # fmt: skip
    return write_session(folder, {"t_s": t, "T_C": temp, "S_MPa": np.full(t.size, 100.0)}, channels)


def test_a_constant_fitted_channel_without_sigma_is_bad_input(
    tmp_path: Path, rng: np.random.Generator
) -> None:
    session = load_session(stress_session(tmp_path, rng))
    with pytest.raises(ManifestError) as caught:
        clean_session(session)
    error = caught.value
    assert isinstance(error, bad_input_errors())  # calib fit exits 2; batch records bad input
    assert error.path == str(tmp_path.resolve() / "session.yaml")
    assert error.key == "sensors.logger.channels.stress"
    assert error.problem == (
        "the channel is constant (every sample is 100000000.0 Pa), so its measurement noise "
        "cannot be estimated; give its 1-sigma noise as sigma: (in the column's unit)"
    )
    assert "\n" not in str(error)


def test_a_constant_channel_with_its_sigma_is_cleaned(
    tmp_path: Path, rng: np.random.Generator
) -> None:
    cleaned = clean_session(load_session(stress_session(tmp_path, rng, sigma=0.5)))  # MPa
    report = cleaned.channels["stress"].report
    assert report.measurement_sigma == pytest.approx(5e5, rel=SI_RTOL)
    assert report.measurement_sigma_method == "given in session.yaml"
    np.testing.assert_allclose(cleaned.recording["stress"].values, 1e8, rtol=SI_RTOL)


def test_a_constant_channel_that_is_not_fitted_passes_through(
    tmp_path: Path, rng: np.random.Generator
) -> None:
    session = load_session(stress_session(tmp_path, rng))
    cleaned = clean_session(session, fitted={"temperature", "displacement"})
    assert "stress" not in cleaned.channels and "temperature" in cleaned.channels
    assert cleaned.recording["stress"] is session.recording["stress"]


def test_a_constant_imposed_input_passes_through(tmp_path: Path, rng: np.random.Generator) -> None:
    # an isobaric test: the stress is imposed (recorded, exactly 100 MPa), the strain is fitted
    t = np.arange(200) / RATE_HZ
    temp = 20.0 + 4.0 * t + rng.normal(0.0, T_SIGMA_C, t.size)
    strain = 0.04 / (1.0 + np.exp(temp - 60.0)) + rng.normal(0.0, 1e-5, t.size)
    channels = {"temperature": {"column": "T_C", "unit": "degC"},
                "stress": {"column": "S_MPa", "unit": "MPa"},
                "strain": {"column": "e", "unit": "1"}}  # fmt: skip
    protocol = {"inputs": {"temperature": {"channel": "temperature"},
                           "stress": {"channel": "stress"}}}  # fmt: skip
    columns = {"t_s": t, "T_C": temp, "S_MPa": np.full(t.size, 100.0), "e": strain}
    folder = write_session(tmp_path, columns, channels, device="isobaric", protocol=protocol)
    session = load_session(folder)
    cleaned = clean_session(session)
    assert set(cleaned.channels) == {"temperature", "strain"}
    assert cleaned.recording["stress"] is session.recording["stress"]
