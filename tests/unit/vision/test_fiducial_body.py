"""Several fiducials on one rigid body: the similarity fit and the learned layout."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from vision.config import TrackConfig
from vision.errors import TrackConfigError
from vision.fiducial_body import CORNER_FLOOR_PX, RigidBody, fit_similarity
from vision.fiducials import fiducial_angle

# Noise-free points: the closed form and OpenCV's iterative fit agree to rounding.
EXACT_RAD = 1e-9
# OpenCV's LMEDS fit stops its Levenberg-Marquardt refinement at ~5e-9 (measured).
OPENCV_REL = 1e-7
# The predicted rotation sigma against the scatter of 2000 noisy fits: the sample std of 2000
# draws is good to 1/sqrt(2 * 2000) = 1.6 %, and the first-order formula is exact for small noise.
SIGMA_RTOL = 0.08
N_DRAWS = 2000
NOISE_PX = 1.0  # above the corner floor, so the residual estimate is what is tested


def _square(centre: tuple[float, float], side: float, angle: float) -> np.ndarray:
    """OpenCV corner order of a tag turned by ``angle`` counter-clockwise as seen (y down)."""
    local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float) * side / 2.0
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, s], [-s, c]])  # x' = c x + s y, y' = -s x + c y: ccw as seen
    return np.asarray(centre) + local @ rot.T


def _sheet(angle: float, shift=(320.0, 240.0), scale: float = 1.0) -> dict[int, np.ndarray]:
    """Four tags on a sheet turned by ``angle`` about its centre, then moved and scaled."""
    layout = {1: (-60, -60), 2: (60, -60), 3: (-60, 60), 4: (60, 60)}
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, s], [-s, c]])
    out = {}
    for marker_id, centre in layout.items():
        corners = _square(centre, 40.0, 0.0)
        out[marker_id] = np.asarray(shift) + scale * corners @ rot.T
    return out


def test_similarity_agrees_with_opencv(rng) -> None:
    source = rng.uniform(0, 400, (12, 2))
    angle, scale, shift = 0.7, 1.3, np.array([25.0, -40.0])
    c, s = np.cos(angle), np.sin(angle)
    target = shift + scale * source @ np.array([[c, s], [-s, c]]).T
    fit = fit_similarity(source, target)
    matrix, _ = cv2.estimateAffinePartial2D(source, target, method=cv2.LMEDS)
    # OpenCV's matrix maps y down; its rotation as seen is atan2(-m10, m00)
    assert fit.rotation == pytest.approx(np.arctan2(-matrix[1, 0], matrix[0, 0]), abs=OPENCV_REL)
    assert abs(fit.a) == pytest.approx(np.hypot(matrix[0, 0], matrix[1, 0]), rel=OPENCV_REL)
    assert (fit.rotation, abs(fit.a)) == pytest.approx((angle, scale), abs=EXACT_RAD)
    assert fit.residual_px == CORNER_FLOOR_PX  # no residual: the floor


def test_rotation_sigma_matches_the_scatter_of_noisy_fits(rng) -> None:
    source = np.concatenate(list(_sheet(0.0).values()))
    target = np.concatenate(list(_sheet(0.4).values()))
    fits = [
        fit_similarity(source, target + rng.normal(0, NOISE_PX, target.shape))
        for _ in range(N_DRAWS)
    ]
    rotations = np.array([f.rotation for f in fits])
    predicted = NOISE_PX / np.sqrt(np.sum((target - target.mean(axis=0)) ** 2))
    assert np.std(rotations) == pytest.approx(predicted, rel=SIGMA_RTOL)
    assert np.median([f.rotation_sigma for f in fits]) == pytest.approx(predicted, rel=SIGMA_RTOL)


def test_fewer_than_three_points_are_refused() -> None:
    with pytest.raises(ValueError, match="expected >= 3 matching points, found 2 and 2"):
        fit_similarity(np.zeros((2, 2)), np.ones((2, 2)))


def test_body_angle_from_any_subset_after_the_layout_is_learned() -> None:
    body = RigidBody((1, 2, 3, 4))
    first = body.update({i: c for i, c in _sheet(0.1).items() if i in (1, 2)})
    assert first.angle == pytest.approx(0.1, abs=EXACT_RAD)  # tag 1's own x axis
    body.update(_sheet(0.3, shift=(300.0, 250.0)))  # 3 and 4 join, placed by 1 and 2
    for angle, subset in [(0.8, (4,)), (-1.2, (3, 4)), (2.9, (2, 3)), (-2.5, (1,))]:
        view = _sheet(angle, shift=(280.0, 200.0), scale=0.8)
        pose = body.update({i: view[i] for i in subset})
        assert pose.used == subset
        assert np.angle(np.exp(1j * (pose.angle - angle))) == pytest.approx(0.0, abs=EXACT_RAD)


def test_the_reference_is_the_first_listed_tag_in_view() -> None:
    view = _sheet(0.0)
    view[3] = _square((260.0, 300.0), 40.0, np.radians(30.0))  # tag 3 turned on the sheet
    body = RigidBody((3, 1))
    assert np.degrees(body.update(view).angle) == pytest.approx(30.0, abs=1e-6)
    assert fiducial_angle(view[3])[0] == pytest.approx(np.radians(30.0), abs=1e-9)


def test_a_tag_off_the_sheet_is_left_out() -> None:
    body = RigidBody((1, 2, 3, 4))
    body.update(_sheet(0.0))
    view = _sheet(0.5)
    view[2] = view[2] + (200.0, -20.0)  # a second print of tag 2, five sides off the sheet
    pose = body.update(view)
    assert pose.used == (1, 3, 4)
    assert pose.angle == pytest.approx(0.5, abs=EXACT_RAD)


def test_ids_of_other_markers_are_ignored() -> None:
    body = RigidBody((1, 2))
    assert body.update({9: _square((10.0, 10.0), 20.0, 0.0)}) is None
    assert body.update({1: _square((10.0, 10.0), 20.0, 0.2)}).used == (1,)


@pytest.mark.parametrize(
    ("options", "words"),
    [({"cam_id": ()}, "cam_id must list at least one id, found none"),
     ({"cam_id": (4, 4)}, r"cam_id lists an id twice: \(4, 4\)"),
     ({"cam_id": (4, -1)}, r"cam_id must be ids >= 0, found \(4, -1\)"),
     ({"cam_id": True}, "cam_id must be ids >= 0, found True"),
     ({"cam_id": (1, 2), "datum_ids": (2, 3)}, "id 2 is both a cam id and a datum id")],
)  # fmt: skip
def test_bad_cam_ids_are_named(options, words) -> None:
    with pytest.raises(TrackConfigError, match=words):
        TrackConfig(markers="aruco", **options)


def test_one_or_several_cam_ids() -> None:
    assert TrackConfig(markers="aruco", cam_id=7).cam_ids == (7,)
    assert TrackConfig(markers="aruco", cam_id=[3, 1]).cam_ids == (3, 1)
    assert TrackConfig(markers="aruco").cam_ids is None
