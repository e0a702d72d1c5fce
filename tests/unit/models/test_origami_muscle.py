"""origami_muscle device: check 002-4, the module kinematics, exactness and setup errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ingest.channels import CHANNELS
from models.constitutive.bouc_wen import muscle_force
from models.devices.origami_muscle import OrigamiMuscle
from models.elements.stewart_cables import cable_lengths
from models.errors import ProtocolError, SetupError
from models.parameters import ParameterSet
from models.protocol import Protocol

DEFINITIONAL = 1e-9  # check 002-4: r_m and A are calibrated on these numbers (rounding only)
EXACT = 1e-12  # the Bouc recursion has no step: sampling more densely changes only rounding
TABLE_MM = 5e-5  # SEED_NOTES B 2.3 prints 4 decimals in mm
PRINTED_2 = 5e-3  # half a unit of the 2nd decimal printed in SEED_NOTES B 2.3

DEVICE = OrigamiMuscle()
PARAMS = ParameterSet.from_specs(DEVICE.parameters)
QUARTER = math.pi / 2.0


def run(bend: Protocol, time: np.ndarray, geometry: dict | None = None):
    setup = DEVICE.setup(geometry or {}, 23.0)
    return DEVICE.simulate(PARAMS, {"bend": bend}, time, setup=setup)


def ramp(values: list[float]) -> Protocol:
    return Protocol(
        kind="angle",
        time=np.arange(float(len(values))),
        values=np.array(values),
        interpolation="linear",
    )


def test_stroke_and_force_at_90_degrees() -> None:
    # check 002-4: 3 mm at 90 deg, 10 N at 3 mm (definitional after the calibration)
    sim = run(ramp([0.0, QUARTER]), np.linspace(0.0, 1.0, 11))
    assert sim["displacement"][-1] == pytest.approx(3.0e-3, rel=DEFINITIONAL)
    assert sim["force"][-1] == pytest.approx(10.0, rel=DEFINITIONAL)


def test_module_cables_at_90_degrees_match_the_6_degree_row() -> None:
    # 15 modules share 90 deg: 6 deg each; SEED_NOTES B 2.3 row (6 deg, 0 deg), Euler
    sim = run(ramp([0.0, QUARTER]), np.array([0.0, 1.0]))
    got = [sim[f"cable_length_{i}"][-1] * 1e3 for i in (1, 2, 3)]
    np.testing.assert_allclose(got, [1.9991, 1.8903, 2.1079], rtol=0, atol=TABLE_MM)
    np.testing.assert_allclose(
        [sim[f"cable_length_{i}"][0] for i in (1, 2, 3)], PARAMS["h_column"], rtol=EXACT
    )


def test_geometry_options_reach_the_kinematics() -> None:
    geometry = {"n_modules": 3, "azimuth_rad": 1.0, "cable_model": "torsion_free"}
    sim = run(ramp([0.0, QUARTER]), np.array([0.0, 1.0]), geometry)
    expected = cable_lengths(
        QUARTER / 3, 1.0, PARAMS["h_column"], radius=PARAMS["r"], model="torsion_free"
    )
    got = np.array([sim[f"cable_length_{i}"][-1] for i in (1, 2, 3)])
    np.testing.assert_allclose(got, expected, rtol=EXACT)


def test_cyclic_run_shakes_down_to_the_stabilised_peak() -> None:
    experiment = DEVICE.seed_experiment()
    setup = DEVICE.setup(experiment.geometry, experiment.ambient_c)
    sim = DEVICE.simulate(PARAMS, experiment.inputs, np.linspace(0.0, 4.0, 401), setup=setup)
    heads = {h.name.split(" (")[0]: h.value for h in DEVICE.headlines(sim)}
    assert heads["first-loading peak force"] == pytest.approx(10.0, rel=DEFINITIONAL)
    # SEED_NOTES B 2.3: stabilised cyclic peak 9.81 N (reached after one cycle)
    assert abs(heads["last-cycle peak force"] - 9.81) <= PRINTED_2


def test_held_steps_between_output_times_are_followed_exactly() -> None:
    # break points at 0.3 and 0.7 s fall between coarse outputs; the jumps are monotone branches
    steps = Protocol.steps("angle", [[0.0, 0.2], [0.3, 1.4], [0.7, -0.5], [1.3, 0.9]])
    coarse_t = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    coarse, fine = run(steps, coarse_t), run(steps, np.linspace(0.0, 2.0, 401))
    for channel in ("force", "displacement", "cable_length_2"):
        np.testing.assert_allclose(coarse[channel], fine[channel][::100], rtol=EXACT, atol=0)
    # second implementation: the path of angles the protocol takes, straight from the virgin state
    u = PARAMS["r_m"] * np.array([0.0, 0.2, 1.4, -0.5, 0.9])
    expected = muscle_force(u, PARAMS["A0"], PARAMS["A"], beta=PARAMS["beta"])
    np.testing.assert_allclose(coarse["force"][[1, 2, 4]], expected[[2, 3, 4]], rtol=EXACT)


def test_outputs_are_canonical_channels() -> None:
    for spec in DEVICE.outputs:
        assert CHANNELS[spec.name].unit == spec.unit, spec.name


@pytest.mark.parametrize(
    ("geometry", "key"),
    [({"modules": 15}, "geometry.modules"), ({"n_modules": 0}, "geometry.n_modules"),
     ({"azimuth_rad": "north"}, "geometry.azimuth_rad"),
     ({"cable_model": "bezier"}, "geometry.cable_model")],
)  # fmt: skip
def test_bad_geometry_names_the_key(geometry: dict, key: str) -> None:
    with pytest.raises(SetupError, match=key):
        DEVICE.setup(geometry, 23.0)


def test_wrong_input_kind_is_rejected() -> None:
    with pytest.raises(ProtocolError, match="'bend' must be a angle"):
        run(Protocol.steps("current", [[0.0, 1.0]]), np.array([0.0, 1.0]))
