"""--profile-ci keeps its profile curves in fit.json, and the report draws them.

Real fits of synthetic sessions (support.synthetic): the curve's zero is the estimate, its
interval ends lie where it crosses the threshold (to the spacing of the refits around the
crossing), the threshold is the F-test's 95 % point computed here from chi-square and the degrees
of freedom, and a point of the curve is checked by refitting with the parameter held by hand.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from scipy.stats import f as f_distribution
from support.synthetic import DEVICE, problem, session

from calib.fit import FitOptions, fit
from calib.problem import Problem
from calib.report_document import report_document
from calib.result import FitResult
from calib.result_records import MethodInfo
from reports.html import render_report

BLOCKED = {"kind": "blocked", "preload_n": 2.0}
FREE = ("CA", "h")
# A refit held at the estimate cannot beat the best fit by more than the optimiser's own
# tolerance: lmfit's default ftol 1e-8 (relative) of a chi-square of ~600 is ~6e-6.
RISE_ATOL = 1e-4
# Recomputing a point of the curve by a separate refit converges to lmfit's default tolerances:
# the chi-square rise agrees to well under 1 % (measured ~1e-6 relative).
REFIT_RTOL = 0.01


@pytest.fixture(scope="module")
def blocked_fit() -> tuple[Problem, FitResult]:
    rng = np.random.default_rng(20261217)  # module-scoped: the rng fixture is per test
    p = problem([session(rng, "b", BLOCKED, ("force", "temperature"), duration=15.0)], FREE)
    return p, fit(p, options=FitOptions(profile_ci=True)).result


def _crossing_bracket(values: np.ndarray, rise: np.ndarray, threshold: float, side: int):
    """The two neighbouring refits between which the curve crosses ``threshold`` on ``side``
    (-1 below the estimate, +1 above), and the crossing by linear interpolation."""
    centre = int(np.argmin(rise))
    order = range(centre, 0, -1) if side < 0 else range(centre, values.size - 1)
    for k in order:
        j = k - 1 if side < 0 else k + 1
        if (rise[k] - threshold) * (rise[j] - threshold) <= 0:
            crossing = np.interp(threshold, sorted([rise[k], rise[j]]),
                                 [values[k], values[j]] if rise[k] <= rise[j] else
                                 [values[j], values[k]])  # fmt: skip
            return sorted([values[k], values[j]]), float(crossing)
    raise AssertionError(f"the curve does not cross the threshold on side {side}")


def _check_curve(result: FitResult, name: str) -> None:
    record = result.method_record.profile
    assert record is not None and record.curves is not None
    curve = record.curves.curves[name]
    values, rise = np.asarray(curve.values), np.asarray(curve.delta_chisqr)
    assert np.all(np.diff(values) > 0)  # stored by value
    estimate = result.parameters[name].value
    assert values[np.argmin(rise)] == estimate and rise.min() == 0.0  # the minimum: the estimate
    assert np.all(rise >= -RISE_ATOL)
    threshold = record.curves.threshold
    lo, hi = record.intervals[name]
    for side, end in ((-1, lo), (1, hi)):
        (left, right), crossing = _crossing_bracket(values, rise, threshold, side)
        assert left <= end <= right  # the interval end is where the curve crosses, to its grid
        assert abs(crossing - end) <= right - left


def test_the_threshold_is_the_f_tests_95_percent_point(blocked_fit) -> None:
    _, result = blocked_fit
    curves = result.method_record.profile.curves
    nfree = result.ndata - result.nvarys
    expected = result.chisqr / nfree * f_distribution.ppf(0.95, 1, nfree)
    assert curves.threshold == pytest.approx(expected, rel=1e-12)
    assert curves.level == 0.95 and "F-test" in curves.method
    assert set(curves.curves) == set(FREE)


@pytest.mark.parametrize("name", FREE)
def test_a_directly_fitted_parameters_curve_crosses_at_its_interval(blocked_fit, name) -> None:
    _check_curve(blocked_fit[1], name)


def test_a_point_of_the_curve_is_a_refit_with_the_parameter_held(blocked_fit) -> None:
    p, result = blocked_fit
    curve = result.method_record.profile.curves.curves["CA"]
    k = int(np.argmax(curve.delta_chisqr))  # the farthest refit: the largest rise
    held = p.params.with_values({"CA": curve.values[k]}).with_overrides({"CA": {"vary": False}})
    refit = fit(Problem(DEVICE, experiments=p.experiments, params=held)).result
    assert refit.chisqr - result.chisqr == pytest.approx(curve.delta_chisqr[k], rel=REFIT_RTOL)


def test_an_upper_end_fitted_through_its_width_keeps_its_curve(rng) -> None:
    sessions = [session(rng, "dw", {"kind": "dead_weight", "mass_kg": 0.5},
                        ("displacement", "temperature"), duration=15.0)]  # fmt: skip
    result = fit(problem(sessions, ("As", "Af", "h")), options=FitOptions(profile_ci=True)).result
    assert set(result.method_record.profile.curves.curves) == {"As", "Af", "h"}
    for name in ("As", "Af", "h"):
        _check_curve(result, name)


def test_curves_round_trip_and_an_old_fit_json_without_them_still_reads(blocked_fit) -> None:
    _, result = blocked_fit
    again = FitResult.from_json(result.to_json())
    assert again.method_info == result.method_info
    info = result.method_info
    assert json.dumps(MethodInfo.from_dict(info).to_dict()) == json.dumps(info)
    old = json.loads(result.to_json())
    del old["method_info"]["profile_ci95_curves"]  # as written before the curves were kept
    read = FitResult.from_dict(old)
    assert read.method_record.profile.curves is None
    assert read.method_record.profile.intervals["CA"] == tuple(info["profile_ci95"]["CA"])
    page = render_report(report_document(read))
    assert 'id="profiles"' not in page and "profile likelihood" in page  # the interval column


def test_a_malformed_curve_names_its_field(blocked_fit) -> None:
    _, result = blocked_fit
    bad = json.loads(result.to_json())
    bad["method_info"]["profile_ci95_curves"]["curves"]["h"]["delta_chisqr"].pop()
    with pytest.raises(ValueError, match=r"profile_ci95_curves\.curves\.h"):
        FitResult.from_dict(bad).method_record  # noqa: B018


def test_the_report_draws_a_panel_per_profile_with_threshold_and_method(blocked_fit) -> None:
    _, result = blocked_fit
    document = report_document(result)
    assert document.profiles is not None
    assert [c.name for c in document.profiles.curves] == list(FREE)
    page = render_report(document)
    figure = page[
        page.index('<figure class="profiles"') : page.index(
            "</figure>", page.index('id="profiles"')
        )
    ]
    threshold = document.profiles.threshold
    assert f"Δχ² = {threshold:.4g}" in figure and "F-test" in figure
    assert figure.count("Δχ² [1]") == len(FREE)  # one panel (y label) per parameter
    # the curves stay out of the method-details table (the figure shows them)
    assert all("curves" not in d.key for d in document.method_details)
    dropped = dataclasses.replace(result, method_info={"profile_ci95": {"CA": [1.0, 2.0]}})
    assert report_document(dropped).profiles is None
