"""Seed 004 spring: eq 7 rates (check 004-1), eqs 8-9 and 12, kinetics (check 004-2), heating."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from models.constitutive.liang_rogers import heating_shape
from models.elements.spring_small import (
    SpringGeometry,
    SpringMaterial,
    extension,
    integrate_spring,
    kinetics_step,
    shear_stress,
    spring_rate,
    stiffness,
    surface_shear_stress,
)
from models.errors import ParameterError, SetupError
from models.parameter_sets.seed004 import SEED_004, SPRING_GEOMETRY, TABLE_II_AS_PRINTED
from models.thermal import time_constant, wire_resistance

CLOSED_FORM_RTOL = 1e-9  # SEED_NOTES A 4: "exact" checks agree to floating-point accuracy
IDENTITY_RTOL = 1e-12  # algebraic identities between the library's own formulas: rounding only
ANALYTIC_RTOL = 1e-6  # exponential thermal step without transformation: exact (the bound)
PRINTED_4SIG = 5e-4  # half a unit in the last digit of the 4-significant-figure SEED_NOTES values
PRINTED_2SIG_M = 0.05  # m; half a unit of the 2-significant-figure strokes 5.2 / 3.1 m
PRINTED_3SIG = 5e-3  # half a unit in the last digit of 6.37 N/m and 0.079
ODE_ATOL_K = 1e-5  # K; Heun stepper at 10 ms vs Radau (rtol 1e-10): 5e-7 seen, 20x margin
ODE_XI_ATOL = 1e-6  # xi error of the same comparison (2e-8 seen; the window's slope is 0.07/K)
STEP_HALVING = 1e-6  # halving 20 ms moves T and xi by < this x their range (6e-8 seen)
ORDER_RATIO = (3.0, 5.0)  # second order: halving the step again divides the change by about 4

GEOMETRY = SpringGeometry(
    SPRING_GEOMETRY["coil_radius_m"], SPRING_GEOMETRY["wire_radius_m"], SPRING_GEOMETRY["turns"]
)
DEFAULTS = {name: value for name, (value, _) in SEED_004.items()}
MATERIAL_NAMES = ("As", "Af", "Ms", "Mf", "Ga", "Gm", "h", "c_p", "rho", "rho_eA", "rho_eM")


def material(**overrides: float) -> SpringMaterial:
    values = {name: DEFAULTS[name] for name in MATERIAL_NAMES} | overrides
    return SpringMaterial(**values)


def test_spring_rates_follow_eq_7() -> None:
    # SEED_NOTES A 4, check 004-1: k = r^4 G / (4 R^3 N), G = E / (2 (1 + nu)), nu = 0.33
    r, R, N = 0.5e-3, 12e-3, 28  # seed 004 Table I
    for young, printed, name in ((75e9, 9.105, "Ga"), (30e9, 3.642, "Gm")):  # Table II
        expected = r**4 * (young / (2 * 1.33)) / (4 * R**3 * N)
        rate = spring_rate(DEFAULTS[name], GEOMETRY)
        assert rate == pytest.approx(expected, rel=CLOSED_FORM_RTOL)
        assert rate == pytest.approx(printed, abs=PRINTED_4SIG)  # SEED_NOTES A 3.3


def test_stiffness_mixes_linearly_in_xi_eq_12() -> None:
    k_a, k_m = spring_rate(DEFAULTS["Ga"], GEOMETRY), spring_rate(DEFAULTS["Gm"], GEOMETRY)
    assert stiffness(0.0, k_a, k_m) == k_a
    assert stiffness(1.0, k_a, k_m) == pytest.approx(k_m, rel=IDENTITY_RTOL)
    # SEED_NOTES A 3.3: K = 6.37 N/m at 45 degC on heating, where xi = 0.5
    assert stiffness(heating_shape(45.0, 34.0, 56.0), k_a, k_m) == pytest.approx(
        6.37, abs=PRINTED_3SIG
    )


def test_eq_9_is_eq_8_integrated_along_the_wire() -> None:
    G, omega, force, xi = DEFAULTS["Gm"], -0.067 * 30e9, 0.2, 0.4
    tau = surface_shear_stress(force, GEOMETRY)
    # eq 8 solved for the shear strain, then H = R * (2 pi R N) * gamma / r (eq 9's integral)
    gamma = (tau - omega / math.sqrt(3.0) * xi) / G
    assert shear_stress(gamma, xi, G, omega=omega) == pytest.approx(tau, rel=IDENTITY_RTOL)
    wire = 2 * math.pi * GEOMETRY.coil_radius * GEOMETRY.turns
    integrated = GEOMETRY.coil_radius * wire * gamma / GEOMETRY.wire_radius
    assert extension(force, xi, G, omega=omega, geometry=GEOMETRY) == pytest.approx(
        integrated, rel=IDENTITY_RTOL
    )
    # without transformation eq 9 is eq 7: H = F / k
    assert extension(force, xi, G, omega=0.0, geometry=GEOMETRY) == pytest.approx(
        force / spring_rate(G, GEOMETRY), rel=IDENTITY_RTOL
    )


@pytest.mark.parametrize(("eps_l", "stroke"), [(0.067, 5.2), (0.04, 3.1)])
def test_eq_9_transformation_stroke_is_metres_long(eps_l: float, stroke: float) -> None:
    # SEED_NOTES A 3.3: eq 9's transformation term at xi = 1 is 5.2 m (0.067) / 3.1 m (0.04)
    G = DEFAULTS["Gm"]
    omega = (
        -eps_l * 30e9
    )  # eq 3, with the E of the G used (only Omega/G = -2 (1 + nu) eps_L matters)
    assert extension(0.0, 1.0, G, omega=omega, geometry=GEOMETRY) == pytest.approx(
        stroke, abs=PRINTED_2SIG_M
    )


def test_a_100_mm_extension_is_a_small_shear_strain() -> None:
    # SEED_NOTES A 3.3: 100 mm is only 0.20 % surface shear strain
    G = DEFAULTS["Gm"]
    force = 0.1 * spring_rate(G, GEOMETRY)
    assert surface_shear_stress(force, GEOMETRY) / G == pytest.approx(2.0e-3, abs=5e-5)


def test_table_ii_as_printed_is_rejected_naming_as_and_af() -> None:
    # SEED_NOTES A 4, check 004-2: Af < As must raise an error naming As/Af
    with pytest.raises(ParameterError, match=r"'As' \(56.0\) and 'Af' \(34.0\)"):
        material(**TABLE_II_AS_PRINTED)


def heat_along(path: np.ndarray) -> float:
    xi, xi_h, xi_a = 1.0, 1.0, 1.0
    for T in path:
        xi, xi_h, xi_a = kinetics_step(T, xi, xi_h, xi_a, 34.0, 56.0, 52.0, 32.0)
    return xi


def test_swapped_window_gives_half_martensite_at_45_on_heating() -> None:
    # SEED_NOTES A 4, check 004-2: xi(45 degC) = 0.5 on heating with the 34-56 degC window
    assert heat_along(np.linspace(23.0, 45.0, 300)) == pytest.approx(0.5, rel=CLOSED_FORM_RTOL)
    # SEED_NOTES A 3.3: xi(52) = 0.079 on the heating branch
    assert heat_along(np.linspace(23.0, 52.0, 300)) == pytest.approx(0.079, abs=PRINTED_3SIG / 10)


def test_partial_heating_then_cooling_ends_martensite() -> None:
    # heat to 45 degC (xi = 0.5), cool below Mf: the cooling branch ends at xi = 1
    path = np.concatenate([np.linspace(23.0, 45.0, 200), np.linspace(45.0, 25.0, 200)])
    assert heat_along(path) == pytest.approx(1.0, abs=IDENTITY_RTOL)


def test_martensite_fraction_stays_in_0_1_under_random_currents(rng: np.random.Generator) -> None:
    time = np.linspace(0.0, 400.0, 20001)
    levels = rng.uniform(0.0, 4.5, size=40)  # A; up to ~100 degC
    current = np.repeat(levels, time.size // 40 + 1)[: time.size]
    history = integrate_spring(material(), GEOMETRY, 23.0, time=time, current=current)
    xi = history.martensite_fraction
    assert np.all((xi >= 0.0) & (xi <= 1.0))
    assert xi.min() < 0.01 and xi.max() == 1.0, "the run must cross both windows"
    k_a, k_m = spring_rate(DEFAULTS["Ga"], GEOMETRY), spring_rate(DEFAULTS["Gm"], GEOMETRY)
    assert np.all((history.stiffness >= k_m * (1 - IDENTITY_RTOL)) & (history.stiffness <= k_a))


def test_heating_without_transformation_is_the_exponential_solution() -> None:
    m = material(As=240.0, Af=250.0, Ms=-40.0, Mf=-50.0)  # windows out of reach
    time, current = np.linspace(0.0, 60.0, 601), 2.0
    history = integrate_spring(m, GEOMETRY, 21.0, time=time, current=np.full(time.size, current))
    d, length = 2 * 0.5e-3, 2 * math.pi * 12e-3 * 28  # wire of the coil: 2 r, 2 pi R N
    power = current**2 * wire_resistance(1.0, m.rho_eA, m.rho_eM, length, d)
    t_ss = 21.0 + power / (m.h * math.pi * d * length)
    tau = time_constant(m.rho, m.c_p, d, m.h)
    expected = t_ss + (21.0 - t_ss) * np.exp(-time / tau)  # T(t) of a first-order lag
    np.testing.assert_allclose(history.temperature, expected, rtol=ANALYTIC_RTOL)


def test_heating_through_the_window_agrees_with_radau() -> None:
    # second implementation: on the heating branch xi = f_H(T), so dT/dt is one ODE in T
    m, current, ambient = material(), 3.0, 23.0
    d, length = GEOMETRY.wire_diameter, GEOMETRY.wire_length
    mass_c = m.rho * math.pi * d**2 / 4 * length * m.c_p
    h_area = m.h * math.pi * d * length

    def rhs(t: float, y: np.ndarray) -> list[float]:
        xi = heating_shape(y[0], m.As, m.Af)
        r = wire_resistance(xi, m.rho_eA, m.rho_eM, length, d)
        return [(current**2 * r - h_area * (y[0] - ambient)) / mass_c]

    time = np.linspace(0.0, 80.0, 8001)
    ref = solve_ivp(rhs, (0.0, 80.0), [ambient], "Radau", t_eval=time, rtol=1e-10, atol=1e-10)
    xi_ref = np.array([heating_shape(T, m.As, m.Af) for T in ref.y[0]])
    history = integrate_spring(m, GEOMETRY, ambient, time=time, current=np.full(time.size, current))
    assert xi_ref[-1] == 0.0 and xi_ref[0] == 1.0, "the run must cross the whole window"
    np.testing.assert_allclose(history.temperature, ref.y[0], atol=ODE_ATOL_K)
    np.testing.assert_allclose(history.martensite_fraction, xi_ref, atol=ODE_XI_ATOL)


def test_halving_the_step_changes_little() -> None:
    def run(dt: float) -> tuple[np.ndarray, np.ndarray]:
        time = np.arange(0.0, 160.0 + dt / 2, dt)
        current = np.where((time >= 1.0) & (time < 61.0), 3.0, 0.0)
        history = integrate_spring(material(), GEOMETRY, 23.0, time=time, current=current)
        every = round(0.04 / dt)
        return history.temperature[::every], history.martensite_fraction[::every]

    coarse, fine, finer = run(0.02), run(0.01), run(0.005)
    for c, f, ff in zip(coarse, fine, finer, strict=True):
        change = np.max(np.abs(c - f))
        assert change <= STEP_HALVING * np.ptp(f)
        assert ORDER_RATIO[0] <= change / np.max(np.abs(f - ff)) <= ORDER_RATIO[1]


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ((-0.012, 0.5e-3, 28.0), "geometry.spring.coil_radius_m: must be > 0"),
        ((0.012, 0.0, 28.0), "geometry.spring.wire_radius_m: must be > 0"),
        ((0.012, 0.5e-3, math.nan), "geometry.spring.turns: must be > 0"),
        ((0.012, 0.02, 28.0), "geometry.spring.wire_radius_m: must be below coil_radius_m"),
    ],
)
def test_bad_spring_geometry_names_the_key(values: tuple[float, ...], message: str) -> None:
    with pytest.raises(SetupError, match=message):
        SpringGeometry(*values)
