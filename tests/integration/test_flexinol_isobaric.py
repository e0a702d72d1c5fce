"""Real data: Flexinol isobaric curves at five stress levels, fitted jointly with `isobaric`.

Data: maestrolab/calibrating NiTi_flexinol (SOURCES.md 1.5), strain against temperature under
50-200 MPa. Starting values come from the data (tangent method + Clausius-Clapeyron); each curve
gets its own strain offset (the exports zero the strain at the hot end).
"""

from __future__ import annotations

import numpy as np
from smacal_testing import SHARED

from calib.fit import fit
from calib.isobaric_curves import Curve, joint_problem

FOLDER = SHARED / "data/external/maestrolab_calibrating/data/NiTi_flexinol"
STRESSES_MPA = (50, 100, 150, 172, 200)
# The cosine law with a constant eps_L leaves the sloped plateaus of the real curves (R-phase,
# thermal strain) unmodelled: measured NRMSE 3.9-4.3 %; 5 % bounds it.
NRMSE_BOUND = 0.05
CA_RANGE = (5e6, 15e6)  # Pa/degC: NiTi wires in the literature (Liang & Rogers 10.3 MPa/K)


def curve(mpa: int) -> Curve:
    data = np.loadtxt(FOLDER / f"filtered_data_{mpa}MPa.txt", skiprows=1)
    return Curve(f"{mpa}MPa", data[:, 0], data[:, 1], mpa * 1e6)


def test_joint_fit_of_five_stress_levels() -> None:
    result = fit(joint_problem([curve(mpa) for mpa in STRESSES_MPA])).result
    assert result.status == "converged", result.message
    for session, channels in result.metrics.items():
        assert channels["strain"].nrmse < NRMSE_BOUND, session
    p = result.parameters
    assert CA_RANGE[0] < p["CA"].value < CA_RANGE[1] and CA_RANGE[0] < p["CM"].value < CA_RANGE[1]
    assert p["Mf"].value < p["Ms"].value and p["As"].value < p["Af"].value
    # the data are far from white noise around the model: the fit must say so
    assert any("reduced chi-square" in w for w in result.warnings)
