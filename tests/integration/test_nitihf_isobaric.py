"""Real data: NiTiHf isobaric curves at six stress levels (7-400 MPa), fitted jointly.

Data: maestrolab/SMA-REACT cal_sample_2 (SOURCES.md 1.6; BSD-3-Clause, Copyright 2024 Jacob
Mingear and Patrick Walgren), the curves behind Bigelow et al., Materialia 21 (2022) 101297,
Fig. 2a, filtered and resampled by the repository's script. The transformation strain grows from
about 0.15 % at 7 MPa to 3 % at 400 MPa, so one eps_L cannot serve them all; the saturating
H(sigma) of support.isobaric_curves' model form (the same form and start as for Flexinol) can.
The strain zero of these files is not documented: each curve gets a fitted strain offset.
"""

from __future__ import annotations

import math

import numpy as np
from smacal_testing import external
from support.isobaric_curves import Curve, joint_problem

from calib.fit import fit

FOLDER = external("maestrolab_SMA-REACT/input/cal_sample_2")
STRESSES_MPA = (7, 50, 100, 200, 300, 400)
JUDGED_MPA = (50, 100, 200, 300, 400)  # 7 MPa hardly transforms: reported, not judged
# issue 11's target for each judged curve (one eps_L gave 12-18 % on four of five); measured
# 2.5-4.9 %
NRMSE_BOUND = 0.06


def curve(mpa: int) -> Curve:
    data = np.loadtxt(FOLDER / f"{mpa} MPa.txt")
    # columns temperature [degC], strain [%], stress [MPa]; the model's strain is in 1
    return Curve(f"{mpa}MPa", data[:, 0], data[:, 1] / 100.0, mpa * 1e6)


def test_six_stress_levels_fit_with_one_saturating_transformation_strain() -> None:
    problem = joint_problem([curve(mpa) for mpa in STRESSES_MPA])
    assert [n.name for n in problem.nuisances] == ["offset.strain"]
    result = fit(problem).result
    assert result.status == "converged", result.message
    nrmse = {s: m["strain"].nrmse for s, m in result.metrics.items()}
    for mpa in JUDGED_MPA:
        assert nrmse[f"{mpa}MPa"] <= NRMSE_BOUND, (mpa, nrmse)
    assert math.isfinite(nrmse["7MPa"])  # reported by benchmarks/bench_fit.py
    p = {name: e.value for name, e in result.parameters.items()}
    assert p["As"] < p["Af"] and p["Mf"] < p["Ms"]
    # the data fix the saturation: k_H is inside its bounds, and H rises over the stresses
    spec = problem.params.parameter("k_H")
    assert spec.lower < p["k_H"] < spec.upper
    h = p["H_sat"] * -np.expm1(-p["k_H"] * np.array([50e6, 400e6]))
    assert h[0] < 0.5 * h[1]
