"""Stewart-cable module of seed 002: checks 002-1 and 002-2, and the SEED_NOTES B 2.3 table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.elements.stewart_cables import (
    CABLE_MODELS,
    bending_from_lengths,
    cable_lengths,
    guided_inverse,
    nodes,
    printed_cable_lengths,
    rotation,
)
from models.errors import SetupError, SimulationError

IDENTITY_M = 1e-15  # check 002-1: identities in metres (h = 2 mm, so a few ulps of h)
ROUND_TRIP_DEG = 1e-6  # check 002-2: forward-kinematics round trip
TABLE_MM = 5e-5  # SEED_NOTES B 2.3 prints 4 decimals in mm: half a unit of the last place
PERCENT_ROUNDING = 0.05  # SEED_NOTES B 2.1 quotes one decimal of a percentage
ORTHONORMAL = 1e-15  # R^T R = I: rounding of a product of sines and cosines

H, R = 2.0e-3, 1.2e-3  # SEED_NOTES B 2.2: column arc length and node radius (ASSUMED)
deg = np.deg2rad

# SEED_NOTES B 2.3: (phi, theta) -> (Euler, torsion-free, guided) lengths in mm
TABLE = [
    ((6, 0), (1.9991, 1.8903, 2.1079), (1.9991, 1.8903, 2.1079), (2.0000, 1.8912, 2.1088)),
    ((12, 0), (1.9963, 1.7791, 2.2136), (1.9963, 1.7791, 2.2136), (2.0000, 1.7823, 2.2177)),
    ((18, 0), (1.9918, 1.6666, 2.3169), (1.9918, 1.6666, 2.3169), (2.0000, 1.6735, 2.3265)),
    ((24, 0), (1.9854, 1.5533, 2.4175), (1.9854, 1.5533, 2.4175), (2.0000, 1.5647, 2.4353)),
    ((30, 0), (1.9772, 1.4393, 2.5152), (1.9772, 1.4393, 2.5152), (2.0000, 1.4559, 2.5441)),
    ((30, 60), (1.4519, 1.9587, 2.5258), (1.4393, 1.9772, 2.5152), (1.4559, 2.0000, 2.5441)),
    ((30, 120), (1.4519, 2.5258, 1.9587), (1.4393, 2.5152, 1.9772), (1.4559, 2.5441, 2.0000)),
    ((30, 180), (1.9772, 2.5152, 1.4393), (1.9772, 2.5152, 1.4393), (2.0000, 2.5441, 1.4559)),
    ((30, 240), (2.5058, 1.9986, 1.4319), (2.5152, 1.9772, 1.4393), (2.5441, 2.0000, 1.4559)),
    ((30, 300), (2.5058, 1.4319, 1.9986), (2.5152, 1.4393, 1.9772), (2.5441, 1.4559, 2.0000)),
]


def test_nodes_lie_on_the_circle_with_node_1_at_0_r() -> None:
    b = nodes(R)
    np.testing.assert_allclose(np.hypot(b[:, 0], b[:, 1]), R, rtol=0, atol=IDENTITY_M)
    np.testing.assert_allclose(b[0], [0.0, R, 0.0], rtol=0, atol=IDENTITY_M)


@pytest.mark.parametrize("model", CABLE_MODELS)
def test_straight_column_gives_cables_of_length_h(model: str) -> None:
    # check 002-1: at phi = 0 every cable is as long as the column, whatever the azimuth
    theta = deg(np.linspace(-180.0, 180.0, 13))
    np.testing.assert_allclose(
        cable_lengths(0.0, theta, H, radius=R, model=model), H, rtol=0, atol=IDENTITY_M
    )


def test_printed_eq_2_with_fixes_equals_the_vector_form() -> None:
    # check 002-1: eq 2 as printed (sqrt 3 / 2, l_3 mirrored) against ||p + R B_i - A_i||
    for phi in deg([0.0, 3.0, 17.0, 30.0, 45.0]):
        for theta in deg([-150.0, -45.0, 0.0, 33.0, 90.0, 200.0]):
            printed = printed_cable_lengths(phi, theta, H, radius=R)
            vector = cable_lengths(phi, theta, H, radius=R, model="euler")
            np.testing.assert_allclose(printed, vector, rtol=0, atol=IDENTITY_M)


def test_torsion_free_cables_have_the_120_degree_symmetry() -> None:
    # check 002-1: turning the bending plane by 120 deg relabels the cables (l_i -> l_{i+1})
    phi = deg(np.linspace(1.0, 30.0, 7))[:, None]
    theta = deg(np.linspace(-180.0, 180.0, 11))[None, :]
    turned = cable_lengths(phi, theta + deg(120.0), H, radius=R, model="torsion_free")
    base = cable_lengths(phi, theta, H, radius=R, model="torsion_free")
    np.testing.assert_allclose(turned, np.roll(base, -1, axis=-1), rtol=0, atol=IDENTITY_M)


def test_euler_convention_breaks_the_symmetry_by_its_twist() -> None:
    # SEED_NOTES B 2.1: the Euler twist is up to 1.1 % of h at 30 deg (table azimuths of B 2.3)
    theta = deg(np.arange(0.0, 360.0, 60.0))
    gap = np.abs(
        cable_lengths(deg(30.0), theta, H, radius=R, model="euler")
        - cable_lengths(deg(30.0), theta, H, radius=R, model="torsion_free")
    ).max()
    assert abs(100.0 * gap / H - 1.1) <= PERCENT_ROUNDING


def test_guided_cables_keep_their_sum_and_differ_from_straight_ones_by_1_5_percent() -> None:
    phi = deg(np.linspace(0.0, 30.0, 7))[:, None]
    theta = deg(np.linspace(-180.0, 180.0, 361))[None, :]
    guided = cable_lengths(phi, theta, H, radius=R, model="guided")
    # check 002-1: sum of guided lengths = 3 h (sum_i cos(psi_i - theta) = 0)
    np.testing.assert_allclose(guided.sum(axis=-1), 3.0 * H, rtol=0, atol=IDENTITY_M)
    # SEED_NOTES B 2.1: guided vs straight (torsion-free) cables, up to 1.5 % of h at 30 deg
    gap = np.abs(
        guided[-1] - cable_lengths(phi[-1], theta, H, radius=R, model="torsion_free")[0]
    ).max()
    assert abs(100.0 * gap / H - 1.5) <= PERCENT_ROUNDING


@pytest.mark.parametrize("row", TABLE, ids=lambda row: f"{row[0][0]}-{row[0][1]}")
def test_cable_lengths_reproduce_the_seed_notes_table(row) -> None:
    (phi, theta), *expected = row
    for model, mm in zip(("euler", "torsion_free", "guided"), expected, strict=True):
        got = cable_lengths(deg(phi), deg(theta), H, radius=R, model=model) * 1e3
        np.testing.assert_allclose(got, mm, rtol=0, atol=TABLE_MM, err_msg=model)


@pytest.mark.parametrize("model", ["euler", "euler_tan", "torsion_free"])
def test_rotations_are_proper_and_put_the_normal_on_the_arc_tangent(model: str) -> None:
    phi, theta = deg(np.array([5.0, 20.0, 30.0])), deg(np.array([-120.0, 10.0, 75.0]))
    rot = rotation(phi, theta, model)
    eye = np.broadcast_to(np.eye(3), rot.shape)
    np.testing.assert_allclose(np.swapaxes(rot, -1, -2) @ rot, eye, rtol=0, atol=ORTHONORMAL)
    np.testing.assert_allclose(np.linalg.det(rot), 1.0, rtol=0, atol=ORTHONORMAL)
    tangent = np.stack(
        [np.sin(phi) * np.cos(theta), np.sin(phi) * np.sin(theta), np.cos(phi)], axis=-1
    )
    normal = rot[..., :, 2]
    if model == "euler_tan":  # the small-angle variant tilts the normal off the tangent
        assert np.abs(normal - tangent).max() > 1e-3
    else:  # the eq 1 fix and the axis-angle rotation are exact
        np.testing.assert_allclose(normal, tangent, rtol=0, atol=ORTHONORMAL)


@pytest.mark.parametrize("model", CABLE_MODELS)
def test_forward_kinematics_round_trip(model: str, rng: np.random.Generator) -> None:
    # check 002-2: (phi, theta) -> lengths -> (phi, theta), within 1e-6 deg
    for phi, theta in zip(rng.uniform(0.5, 30.0, 40), rng.uniform(-179.0, 180.0, 40), strict=True):
        lengths = cable_lengths(deg(phi), deg(theta), H, radius=R, model=model)
        got_phi, got_theta = bending_from_lengths(lengths, H, R, model=model)
        assert abs(math.degrees(got_phi) - phi) <= ROUND_TRIP_DEG
        wrapped = (math.degrees(got_theta) - theta + 180.0) % 360.0 - 180.0
        assert abs(wrapped) <= ROUND_TRIP_DEG


def test_forward_kinematics_of_the_straight_pose_gives_zero_bending() -> None:
    phi, _ = bending_from_lengths(np.full(3, H), H, R, model="euler")
    assert math.degrees(phi) <= ROUND_TRIP_DEG


def test_guided_inverse_is_exact_closed_form() -> None:
    # second implementation: invert l_i = h - r phi cos(psi_i - theta) by hand for one pose
    phi, theta = deg(21.0), deg(-47.0)
    lengths = cable_lengths(phi, theta, H, radius=R, model="guided")
    got = guided_inverse(lengths, R)
    assert abs(math.degrees(got[0] - phi)) <= ROUND_TRIP_DEG
    assert abs(math.degrees(got[1] - theta)) <= ROUND_TRIP_DEG


def test_inconsistent_lengths_and_models_raise() -> None:
    with pytest.raises(SimulationError, match="no euler pose"):
        bending_from_lengths(np.array([1.0e-3, 3.0e-3, 1.0e-3]), H, R, model="euler")
    with pytest.raises(SimulationError, match="expected 3 values"):
        bending_from_lengths(np.array([H, H]), H, R, model="euler")
    with pytest.raises(SetupError, match="cable_model"):
        cable_lengths(0.1, 0.0, H, radius=R, model="chebyshev")
