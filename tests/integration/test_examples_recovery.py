"""The fit on each bundled example recovers the parameters it was generated with."""

from __future__ import annotations

import pytest
import yaml
from smacal_testing import EXAMPLES

from calib.pipeline import fit_sessions

RECOVERY_SIGMAS = 3.0  # the bound: within 3 standard errors
RECOVERY_RTOL = 0.05  # and within 5 % of the true value


@pytest.mark.parametrize("name", ["wire-bias-spring", "wire-blocked"])
def test_fit_recovers_the_truth(name: str) -> None:
    truth = yaml.safe_load((EXAMPLES / name / "truth.yaml").read_text())["parameters"]
    result = fit_sessions([EXAMPLES / name])
    assert result.status == "converged"
    assert set(truth) == {n for n, p in result.parameters.items() if p.vary}
    for parameter, value in truth.items():
        estimate = result.parameters[parameter]
        assert abs(estimate.value - value) <= RECOVERY_SIGMAS * estimate.stderr, parameter
        assert abs(estimate.value - value) <= RECOVERY_RTOL * abs(value), parameter
