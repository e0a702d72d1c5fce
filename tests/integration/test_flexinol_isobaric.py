"""Real data: Flexinol isobaric curves at five stress levels, fitted jointly with `isobaric`.

Data: maestrolab/calibrating NiTi_flexinol (SOURCES.md 1.5), strain against temperature under
50-200 MPa. Starting values come from the data (tangent method + Clausius-Clapeyron); each curve
gets its own strain offset (the exports zero the strain at the hot end).
"""

from __future__ import annotations

import numpy as np
from smacal_testing import SHARED

from calib.fit import fit
from calib.problem import ExperimentData, Nuisance, Problem, Target
from calib.tangent_method import clausius_clapeyron, tangent_temperatures
from ingest.noise import estimate_noise_sigma
from models.devices.isobaric import Isobaric
from models.parameters import ParameterSet
from models.protocol import Protocol

FOLDER = SHARED / "data/external/maestrolab_calibrating/data/NiTi_flexinol"
STRESSES_MPA = (50, 100, 150, 172, 200)
FREE = ("As", "Af", "Ms", "Mf", "CA", "CM", "eps_L")
# The cosine law with a constant eps_L leaves the sloped plateaus of the real curves (R-phase,
# thermal strain) unmodelled: measured NRMSE 3.9-4.3 %; 5 % bounds it.
NRMSE_BOUND = 0.05
CA_RANGE = (5e6, 15e6)  # Pa/degC: NiTi wires in the literature (Liang & Rogers 10.3 MPa/K)


def experiment(mpa: int) -> tuple[ExperimentData, np.ndarray, np.ndarray]:
    data = np.loadtxt(FOLDER / f"filtered_data_{mpa}MPa.txt", skiprows=1)
    temperature, strain = data[:, 0], data[:, 1]
    index = np.arange(temperature.size, dtype=float)  # the files carry no time: one step per row
    inputs = {
        "temperature": Protocol("temperature", "degC", index, temperature, "linear"),
        "stress": Protocol.steps("stress", "Pa", [[0.0, mpa * 1e6]]),
    }
    sigma = np.full(index.size, estimate_noise_sigma(strain))
    target = Target("strain", "1", index, strain, sigma, "estimated from the data")
    device = Isobaric()
    return (
        ExperimentData(f"{mpa}MPa", device.setup({}, 23.0), inputs, (target,), {}, {}, 23.0),
        temperature,
        strain,
    )


def test_joint_fit_of_five_stress_levels() -> None:
    device = Isobaric()
    loaded = [experiment(mpa) for mpa in STRESSES_MPA]
    start = clausius_clapeyron(
        np.array(STRESSES_MPA) * 1e6, [tangent_temperatures(T, e) for _, T, e in loaded]
    )
    params = ParameterSet.from_specs(device.parameters, FREE).with_values(
        {
            "As": start.As,
            "Af": start.Af,
            "Ms": start.Ms,
            "Mf": start.Mf,
            "CA": start.CA,
            "CM": start.CM,
        }
    )
    problem = Problem(
        device,
        tuple(e for e, _, _ in loaded),
        params,
        (Nuisance("offset.strain", "1", -0.05, 0.05),),
    )
    result = fit(problem).result
    assert result.status == "converged", result.message
    for session, channels in result.metrics.items():
        assert channels["strain"].nrmse < NRMSE_BOUND, session
    p = result.parameters
    assert CA_RANGE[0] < p["CA"].value < CA_RANGE[1] and CA_RANGE[0] < p["CM"].value < CA_RANGE[1]
    assert p["Mf"].value < p["Ms"].value and p["As"].value < p["Af"].value
    # the data are far from white noise around the model: the fit must say so
    assert any("reduced chi-square" in w for w in result.warnings)
