"""Per-session nuisance parameters: time offsets, sensor offsets and ambient temperature."""

from __future__ import annotations

import numpy as np
import pytest
from support.synthetic import DEVICE, TRUTH, problem, session

from calib.errors import CalibError
from calib.fit import fit
from calib.problem import Ambient, ChannelOffset, GeometryValue, Nuisance, TimeOffset

RECOVERY_SIGMAS = 3.0  # a correct fit lands within 3 standard errors of the truth
BLOCKED = {"kind": "blocked", "preload_n": 2.0}


def test_time_and_force_offsets_are_recovered_per_session(rng: np.random.Generator) -> None:
    truths = {"a": (0.35, 0.4), "b": (-0.2, -0.25)}  # (time offset [s], force zero error [N])
    sessions = [
        session(rng, n, BLOCKED, ("force", "temperature"), time_offset=dt, offsets={"force": df})
        for n, (dt, df) in truths.items()
    ]
    nuisances = (Nuisance(TimeOffset(), -2.0, 2.0), Nuisance(ChannelOffset("force"), -5.0, 5.0))
    result = fit(problem(sessions, ("CA", "h"), nuisances)).result
    assert result.status == "converged"
    for name, (dt, df) in truths.items():
        for key, true in ((f"time_offset[{name}]", dt), (f"offset.force[{name}]", df)):
            p = result.parameters[key]
            assert abs(p.value - true) <= RECOVERY_SIGMAS * p.stderr, key
    for name in ("CA", "h"):
        p = result.parameters[name]
        assert abs(p.value - TRUTH[name]) <= RECOVERY_SIGMAS * p.stderr, name


def test_ambient_temperature_per_session(rng: np.random.Generator) -> None:
    # the manifest says 23 degC, the room was 26.5 degC
    one = session(rng, "warm", BLOCKED, ("force", "temperature"), ambient_c=26.5)
    one = type(one)(
        session=one.session,
        setup=one.setup,
        inputs=one.inputs,
        targets=one.targets,
        meta={},
        geometry=one.geometry,
        ambient_c=23.0,
    )
    result = fit(problem([one], ("h",), (Nuisance(Ambient(), 0.0, 50.0),))).result
    p = result.parameters["ambient_c[warm]"]
    assert p.initial == 23.0 and abs(p.value - 26.5) <= RECOVERY_SIGMAS * p.stderr


def test_offset_of_a_channel_that_is_not_fitted_is_an_error(rng: np.random.Generator) -> None:
    sessions = [session(rng, "a", BLOCKED, ("temperature",))]
    with pytest.raises(CalibError, match="'offset.force': no fitted channel 'force'"):
        problem(sessions, ("h",), (Nuisance(ChannelOffset("force"), -1.0, 1.0),))


def test_geometry_path_that_does_not_exist_is_an_error(rng: np.random.Generator) -> None:
    sessions = [session(rng, "a", BLOCKED, ("force",))]
    with pytest.raises(CalibError, match="the geometry has no 'spring'"):
        problem(
            sessions, ("h",), (Nuisance(GeometryValue(("spring", "preload_n"), "N"), 0.0, 10.0),)
        )


def test_a_geometry_value_moves_that_number_of_the_setup_only(rng: np.random.Generator) -> None:
    one = session(rng, "a", BLOCKED, ("force",))
    preload = Nuisance(GeometryValue(("load", "preload_n"), "N"), 0.0, 10.0)
    p = problem([one], ("h",), (preload,))
    assert p.initial_nuisances() == [{"geometry.load.preload_n": 2.0}]
    (moved,) = p.simulate(p.params, [{"geometry.load.preload_n": 3.5}])
    geometry = {"wire": dict(one.geometry["wire"]), "load": BLOCKED | {"preload_n": 3.5}}
    expected = DEVICE.simulate(p.params, one.inputs, one.times, setup=DEVICE.setup(geometry, 23.0))
    np.testing.assert_array_equal(moved["force"], expected["force"])
    assert one.geometry["load"]["preload_n"] == 2.0  # the experiment's own geometry is kept
    assert (preload.name, preload.unit) == ("geometry.load.preload_n", "N")
