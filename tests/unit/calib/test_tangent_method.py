"""Tangent method (ASTM E3097): exact on straight-line loops, sane on real Flexinol curves."""

from __future__ import annotations

import numpy as np
import pytest
from smacal_testing import external, requires_shared

from calib.errors import TangentError
from calib.tangent_method import clausius_clapeyron, tangent_temperatures

EXACT = 1e-9  # straight-line loop: the construction is exact up to rounding [degC]
NOISY_K = 0.5  # with 1e-4 strain noise on a 4 % loop, corners move by a fraction of a kelvin
SYMMETRY_K = 0.01  # cosine branch: the plateau lines take in a sliver of the rounded ends
FLEXINOL = external("maestrolab_calibrating/data/NiTi_flexinol")


def trapezoid_loop(
    As: float, Af: float, Ms: float, Mf: float, n: int = 4000
) -> tuple[np.ndarray, np.ndarray]:
    """Heat 20 -> 120 degC and cool back; strain 4 % in martensite, 0 in austenite, linear ramps."""
    up = np.linspace(20.0, 120.0, n // 2)
    down = up[::-1]
    heat = 0.04 * np.clip((Af - up) / (Af - As), 0.0, 1.0)
    cool = 0.04 * np.clip((Ms - down) / (Ms - Mf), 0.0, 1.0)
    return np.concatenate([up, down]), np.concatenate([heat, cool])


def test_straight_line_loop_gives_its_corners() -> None:
    t = tangent_temperatures(*trapezoid_loop(68.0, 78.0, 52.0, 42.0))
    assert (t.As, t.Af, t.Ms, t.Mf) == pytest.approx((68.0, 78.0, 52.0, 42.0), abs=EXACT)


def test_noise_moves_the_corners_little(rng: np.random.Generator) -> None:
    T, e = trapezoid_loop(70.0, 82.0, 55.0, 44.0)
    t = tangent_temperatures(T, e + rng.normal(0.0, 1e-4, e.size))
    assert (t.As, t.Af, t.Ms, t.Mf) == pytest.approx((70.0, 82.0, 55.0, 44.0), abs=NOISY_K)


def test_cosine_loop_tangents_sit_inside_the_window_symmetrically() -> None:
    # Liang-Rogers cosine branch: the tangent corners lie inside [As, Af], symmetric about the middle
    # each branch sampled symmetrically about its window's middle (73 and 47 degC)
    up, down = np.linspace(23.0, 123.0, 4001), np.linspace(97.0, -3.0, 4001)
    heat = 0.02 * (np.cos(np.pi * np.clip((up - 68.0) / 10.0, 0.0, 1.0)) + 1.0)
    cool = 0.02 * (np.cos(np.pi * np.clip((down - 42.0) / 10.0, 0.0, 1.0)) + 1.0)
    t = tangent_temperatures(np.concatenate([up, down]), np.concatenate([heat, cool]))
    assert 68.0 < t.As < t.Af < 78.0 and t.As + t.Af == pytest.approx(68.0 + 78.0, abs=SYMMETRY_K)
    assert 42.0 < t.Mf < t.Ms < 52.0 and t.Ms + t.Mf == pytest.approx(42.0 + 52.0, abs=SYMMETRY_K)


def test_a_loop_without_cooling_is_refused() -> None:
    T, e = trapezoid_loop(68.0, 78.0, 52.0, 42.0)
    with pytest.raises(TangentError, match="heating and a cooling branch"):
        tangent_temperatures(T[:2000], e[:2000])


@requires_shared(FLEXINOL)
def test_real_flexinol_curves_follow_clausius_clapeyron() -> None:
    # maestrolab/calibrating NiTi_flexinol: isobaric curves at 50-200 MPa (SOURCES.md 1.5)
    stresses, tangents = [], []
    for mpa in (50, 100, 150, 172, 200):
        data = np.loadtxt(FLEXINOL / f"filtered_data_{mpa}MPa.txt", skiprows=1)
        t = tangent_temperatures(data[:, 0], data[:, 1])
        assert t.Mf < t.Ms < t.As < t.Af, mpa
        stresses.append(mpa * 1e6)
        tangents.append(t)
    free = clausius_clapeyron(np.array(stresses), tangents)
    # literature: 10.3 MPa/K (Liang & Rogers; seed 000 Table II); NiTi wires span about 5-15 MPa/K
    assert 5e6 < free.CA < 15e6 and 5e6 < free.CM < 15e6
    assert free.Mf < free.Ms < free.As < free.Af
