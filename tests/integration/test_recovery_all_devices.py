"""Every registered device: parameters recovered from its own synthetic seed experiment, and the
seed 001 identifiability finding reproduced."""

from __future__ import annotations

import numpy as np
import pytest

from calib.fit import fit
from calib.problem import ExperimentData, Problem, Target
from models.base import Device
from models.parameters import ParameterSet
from models.registry import DEVICES

RECOVERY_SIGMAS = 3.0  # a correct fit lands within 3 standard errors of the truth
NOISE_FRACTION = 1e-3  # white noise of 0.1 % of each channel's range
OFFSET = 1.03  # the truth is the defaults moved by 3 %; the fit starts at the defaults
# the P+ seed experiment only heats (a curvature step): the cooling law never acts
FREE = {"esmaa_bending_pplus": ("k_H", "beta_H", "h")}
CORRELATION_ATOL = 0.01  # fit-based correlations against SEED_NOTES' Fisher-information values


def synthetic(device: Device, params: ParameterSet, rng: np.random.Generator, samples: int = 400,
              noise: dict[str, float] | None = None) -> ExperimentData:  # fmt: skip
    """The device's seed experiment simulated with ``params``, with white noise on each output."""
    seed = device.seed_experiment()
    setup = device.setup(seed.geometry, seed.ambient_c)
    time = np.linspace(0.0, seed.t_end, samples)
    sim = device.simulate(params, seed.inputs, time, setup=setup)
    imposed = {p.kind for p in seed.inputs.values()}
    targets = []
    for o in device.outputs:
        values = sim[o.name]
        if o.name in imposed or np.ptp(values) == 0 or (noise and o.name not in noise):
            continue
        sigma = noise[o.name] if noise else NOISE_FRACTION * np.ptp(values)
        noisy = values + rng.normal(0.0, sigma, time.size)
        targets.append(
            Target(
                channel=o.name,
                unit=o.unit,
                time=time,
                values=noisy,
                sigma=np.full(time.size, sigma),
                sigma_method="known",
            )
        )
    return ExperimentData(
        session="seed",
        setup=setup,
        inputs=seed.inputs,
        targets=tuple(targets),
        meta={},
        geometry=seed.geometry,
        ambient_c=seed.ambient_c,
    )


@pytest.mark.parametrize("name", sorted(DEVICES))
def test_parameters_are_recovered(name: str, rng: np.random.Generator) -> None:
    device = DEVICES[name]
    free = FREE.get(name, device.default_free)
    start = ParameterSet.from_specs(device.parameters, free)
    truth = start.with_values({n: start[n] * OFFSET for n in free})
    result = fit(Problem(device, experiments=(synthetic(device, truth, rng),), params=start)).result
    assert result.status == "converged", result.message
    for n in free:
        p = result.parameters[n]
        assert p.stderr is not None, n
        assert abs(p.value - truth[n]) <= RECOVERY_SIGMAS * p.stderr, n


# a poorer experiment than the recovery's (1 % noise, 100 samples) makes more pairs correlate
HINT_NOISE_FRACTION = 1e-2


@pytest.mark.parametrize("name", sorted(DEVICES))
def test_every_confounded_pair_comes_with_a_hint(name: str, rng: np.random.Generator) -> None:
    device = DEVICES[name]
    free = FREE.get(name, device.default_free)
    start = ParameterSet.from_specs(device.parameters, free)
    truth = start.with_values({n: start[n] * OFFSET for n in free})
    seed = synthetic(device, truth, rng, samples=100)
    noisy = tuple(
        type(t)(
            channel=t.channel,
            unit=t.unit,
            time=t.time,
            values=t.values + rng.normal(0.0, HINT_NOISE_FRACTION * np.ptp(t.values), t.time.size),
            sigma=np.full(t.time.size, HINT_NOISE_FRACTION * np.ptp(t.values)),
            sigma_method="known",
        )
        for t in seed.targets
    )
    experiment = ExperimentData(
        session=seed.session,
        setup=seed.setup,
        inputs=seed.inputs,
        targets=noisy,
        meta={},
        geometry=seed.geometry,
        ambient_c=seed.ambient_c,
    )
    result = fit(Problem(device, experiments=(experiment,), params=start)).result
    unseparated = [w for w in result.warnings if "cannot separate them" in w]
    assert all("to separate them" in w for w in unseparated), unseparated


def test_bipennate_force_and_angle_confound_h_and_ca(rng: np.random.Generator) -> None:
    # SEED_NOTES B 1.6, design D1: blocked F(t) + free angle(t) at 4 A over 0-10 s, every 0.1 s,
    # sigma_F = 1.5 N, sigma_angle = 1 deg, free A_f, C_A, h, G_A, G_M:
    # C_A-h +0.997, A_f-h -0.979, A_f-C_A -0.967
    device = DEVICES["bipennate_rotary"]
    params = ParameterSet.from_specs(device.parameters, ("Af", "CA", "h", "Ga", "Gm"))
    noise = {"force": 1.5, "angle": np.radians(1.0)}
    experiment = synthetic(device, params, rng, samples=101, noise=noise)
    experiment = ExperimentData(
        session=experiment.session,
        setup=experiment.setup,
        inputs=experiment.inputs,
        targets=tuple(
            type(t)(
                channel=t.channel,
                unit=t.unit,
                time=t.time[t.time <= 10.0],
                values=t.values[t.time <= 10.0],
                sigma=t.sigma[t.time <= 10.0],
                sigma_method=t.sigma_method,
            )
            for t in experiment.targets
        ),
        meta={},
        geometry=experiment.geometry,
        ambient_c=experiment.ambient_c,
    )
    result = fit(Problem(device, experiments=(experiment,), params=params)).result
    r = result.correlation
    assert r["CA"]["h"] == pytest.approx(0.997, abs=CORRELATION_ATOL)
    assert r["Af"]["h"] == pytest.approx(-0.979, abs=CORRELATION_ATOL)
    assert r["Af"]["CA"] == pytest.approx(-0.967, abs=CORRELATION_ATOL)
    assert any("'CA' and 'h' are correlated" in w and "cooling phase" in w for w in result.warnings)
