"""Real data: Flexinol isobaric curves, four stress levels fitted jointly, the fifth predicted.

Data: maestrolab/calibrating NiTi_flexinol (SOURCES.md 1.5), strain against temperature under
50-200 MPa. The model form of support.isobaric_curves (Liang-Rogers kinetics, the saturating
transformation strain H(sigma), a fitted alpha) starts from the data (tangent method +
Clausius-Clapeyron). The exports zero the strain at the hot end of each loop (the strain is 0
where the temperature peaks), so every curve, fitted or held out, is compared with the model's
strain zeroed at its hottest sample: no offset is fitted, and nothing at all to the 172 MPa curve.
"""

from __future__ import annotations

import numpy as np
from smacal_testing import external, requires_shared
from support.isobaric_curves import Curve, held_out_problem, joint_problem

from calib.fit import fit

FOLDER = external("maestrolab_calibrating/data/NiTi_flexinol")
pytestmark = requires_shared(FOLDER)  # no licence stated: read from ../shared only
FITTED_MPA = (50, 100, 150, 200)
HELD_OUT_MPA = 172
# issue 11's target for the held-out curve (an independent reconstruction reached 2.3-2.8 %);
# measured 2.86 %
HELD_OUT_NRMSE_BOUND = 0.03
# the fitted curves, measured 2.8-3.1 %: the sloped plateaus (R-phase?) are only a linear alpha
FITTED_NRMSE_BOUND = 0.035
# the export's zero is the strain minimum; at the hottest sample the strain is within 0.2 % of
# the loop's range of it (measured up to 0.1 %: 10 quanta of 4.2e-6 at 100 MPa)
HOT_END_ZERO_TOL = 2e-3
CA_RANGE = (5e6, 15e6)  # Pa/degC: NiTi wires in the literature (Liang & Rogers 10.3 MPa/K)


def curve(mpa: int) -> Curve:
    data = np.loadtxt(FOLDER / f"filtered_data_{mpa}MPa.txt", skiprows=1)
    # columns Temperature [degC], Strain [1], Stress [MPa] (noisy about the nominal stress)
    return Curve(f"{mpa}MPa", data[:, 0], data[:, 1], mpa * 1e6, strain_zero="hottest")


def test_the_export_zeroes_the_strain_at_the_hot_end() -> None:
    # the convention the model is aligned by: the measured strain is ~0 at the hottest sample
    for mpa in (*FITTED_MPA, HELD_OUT_MPA):
        c = curve(mpa)
        assert c.strain.min() == 0.0
        assert c.strain[np.argmax(c.temperature)] <= HOT_END_ZERO_TOL * np.ptp(c.strain), mpa


def test_four_stress_levels_predict_the_held_out_172_mpa_curve() -> None:
    problem = joint_problem([curve(mpa) for mpa in FITTED_MPA])
    assert problem.nuisances == ()  # aligned by the export's zero, no fitted offset
    held_out = held_out_problem([curve(HELD_OUT_MPA)], problem)
    result = fit(problem, validation=held_out).result
    assert result.status == "converged", result.message
    assert result.validation[f"{HELD_OUT_MPA}MPa"]["strain"].nrmse <= HELD_OUT_NRMSE_BOUND
    for session, channels in result.metrics.items():
        assert channels["strain"].nrmse <= FITTED_NRMSE_BOUND, session
    p = result.parameters
    assert CA_RANGE[0] < p["CA"].value < CA_RANGE[1] and CA_RANGE[0] < p["CM"].value < CA_RANGE[1]
    assert p["Mf"].value < p["Ms"].value and p["As"].value < p["Af"].value
    # the data are far from white noise around the model: the fit must say so
    assert any("reduced chi-square" in w for w in result.warnings)
