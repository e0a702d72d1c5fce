"""The seeds' design studies, reproduced with calib.sweep and calib.design.

- seed 000 Tables III-IV: plateau rotation and peak wire temperature against the spring rate and
  the wire length (snake_wire, paper kinetics), within the tolerances of SEED_NOTES A 4;
- seed 003 Figs 3-4 and the offset: maximum curvature against rod radius, wire radius and offset
  (esmaa_bending). SEED_NOTES prints no number for these curves, nor for the k_max/k_left index
  of Fig. 5, so the curves are checked against eq 25 and their trends; the index's best radius
  is not asserted (it depends on heating and cooling constants the paper does not print);
- seed 001: torque at 10 s against coil count, cam size and current under a spring temperature
  limit (bipennate_rotary). The seed point is checked against SEED_NOTES B 4 (001-8, 001-11,
  001-13); the constrained optimum has no paper number, so it is checked against a brute-force
  grid of the same model and for its active temperature limit.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from calib.design import Constraint, Problem, optimise, parse_objective
from calib.sweep import StudyCase, run_points, sweep_table
from calib.sweep_spec import grid_points, resolve_variable
from models.parameters import ParameterSet
from models.protocol import Protocol
from models.registry import get_device

PAPER_ROTATION_RTOL = 0.08  # SEED_NOTES A 4, check 000-4: +-8 % each
PAPER_RATIO_RTOL = 0.05  # SEED_NOTES A 4, check 000-5: +-5 %
PAPER_DT_FRACTION = 0.05  # SEED_NOTES A 4, check 000-2: 5 % of T - T_inf
RECONSTRUCTION_RTOL = 1e-3  # SEED_NOTES A 4, check 000-3: regression against the reconstruction
CALIBRATED_H = 95.73  # W/(m^2 K); SEED_NOTES A 1.4 column B: T_ss(6 V, 0.7 m) = 80 degC
EQ25_RTOL = 1e-6  # the heated wire's residual martensite (R_m1 < 1e-8 at these temperatures)
K_MAX_PAPER_RTOL = 0.05  # SEED_NOTES A 4, check 003-2: +-5 %
FORCE_RTOL = 0.01  # SEED_NOTES B 4, check 001-13: +-1 % (reconstruction of section 1.2)
TEMPERATURE_ATOL = 0.5  # K; SEED_NOTES B 4, check 001-13
TORQUE_RTOL = 0.10  # SEED_NOTES B 4, check 001-11: +-10 %
LIMIT_RTOL = 1e-4  # the design's feasibility tolerance (calib.design.FEASIBLE_TOL)
GRID_SLACK = 1e-3  # the optimum may fall short of the best grid point by SLSQP's tolerance


def study(model: str, names: tuple[str, ...], *, geometry=None, inputs=None, t_end=None):  # noqa: ANN001, ANN201
    device = get_device(model)
    seed = device.seed_experiment()
    geometry = copy.deepcopy(dict(seed.geometry)) if geometry is None else geometry
    inputs = dict(seed.inputs) if inputs is None else inputs
    end = seed.t_end if t_end is None else t_end
    return StudyCase(
        model=model,
        params=ParameterSet.from_specs(device.parameters),
        geometry=geometry,
        ambient_c=seed.ambient_c,
        inputs=inputs,
        time=np.arange(0.0, end + 0.005, 0.01),
        variables=tuple(resolve_variable(device, n, geometry, inputs, "--vary") for n in names),
    )


# ---------------------------------------------------------------- seed 000, Tables III and IV


def snake_case(*names: str) -> StudyCase:
    geometry = copy.deepcopy(dict(get_device("snake_wire").seed_experiment().geometry))
    geometry["kinetics"] = "paper"  # the paper's angles need the unswitched law (A 1.3)
    return study("snake_wire", names, geometry=geometry)


@pytest.fixture(scope="module")
def table_iii():  # noqa: ANN201
    """Spring rate K = 100, 110, 120 N m/rad at 6 V, L_w = 0.7 m (seed 000 Table III)."""
    case = snake_case("geometry.spring.stiffness_n_m_per_rad")
    points = grid_points(case.variables, [np.array([100.0, 110.0, 120.0])])
    results = run_points(case, points, workers=2)
    return sweep_table(case, points, results)


@pytest.fixture(scope="module")
def table_iv():  # noqa: ANN201
    """Wire length and voltage (0.42 m, 3.2 V), (0.7 m, 6 V), (0.9 m, 8.2 V) (Table IV), with h
    as read (85) and calibrated (95.73): one run per row and h."""
    case = snake_case("geometry.wire.length_m", "input.wire_1.peak", "input.wire_2.peak", "h")
    rows = [(0.42, 3.2), (0.7, 6.0), (0.9, 8.2)]
    points = [
        {
            "geometry.wire.length_m": length,
            "input.wire_1.peak": volts,
            "input.wire_2.peak": volts,
            "h": h,
        }
        for h in (85.0, CALIBRATED_H)
        for length, volts in rows
    ]
    return sweep_table(case, points, run_points(case, points, workers=2))


def test_seed000_table_iii_rotation_against_spring_rate(table_iii) -> None:  # noqa: ANN001
    rotation = np.degrees(table_iii["rotation_1 [rad]"].to_numpy())
    for value, paper in zip(rotation, (6.1, 5.5, 5.0), strict=True):  # Table III (deg)
        assert value == pytest.approx(paper, rel=PAPER_ROTATION_RTOL)
    assert rotation[0] / rotation[2] == pytest.approx(1.22, rel=PAPER_RATIO_RTOL)  # 000-5
    # 000-6: the peak temperature does not depend on the spring rate
    peak = table_iii["peak_temperature_1 [degC]"].to_numpy()
    assert np.ptp(peak) == 0.0
    assert peak[1] == pytest.approx(87.10, rel=RECONSTRUCTION_RTOL)  # 000-3, h = 85 as read


def test_seed000_table_iv_rotation_and_temperature_against_wire_length(table_iv) -> None:  # noqa: ANN001
    as_read = table_iv[table_iv["h [W/(m^2*K)]"] == 85.0]
    rotation = np.degrees(as_read["rotation_1 [rad]"].to_numpy())
    for value, paper in zip(rotation, (4.4, 5.5, 6.2), strict=True):  # Table IV (deg)
        assert value == pytest.approx(paper, rel=PAPER_ROTATION_RTOL)
    assert rotation[2] / rotation[1] == pytest.approx(1.127, rel=PAPER_RATIO_RTOL)  # 000-5
    # 000-2: one calibrated thermal constant gives the paper's temperatures to 5 % of dT
    calibrated = table_iv[table_iv["h [W/(m^2*K)]"] == CALIBRATED_H]
    for peak, paper in zip(
        calibrated["peak_temperature_1 [degC]"], (70.0, 80.0, 88.0), strict=True
    ):
        assert abs(peak - paper) <= PAPER_DT_FRACTION * (paper - 23.0)


# ------------------------------------------------------- seed 003, curvature against the design

EXPONENT = 4  # eq 25: k_max = k_r / alpha, alpha = E R_r^4 / (E_M r_s^4)


def bending_sweep(name: str, values: list[float]):  # noqa: ANN201
    """w1 at full duty for 20 s (hot enough to finish the transformation at every radius
    swept), w2 off, then 10 s of cooling."""
    inputs = {
        "duty_1": Protocol.steps("duty", [[0.0, 1.0], [20.0, 0.0]]),
        "duty_2": Protocol.steps("duty", [[0.0, 0.0]]),
    }
    case = study("esmaa_bending", (name,), inputs=inputs, t_end=30.0)
    points = grid_points(case.variables, [np.array(values)])
    return sweep_table(case, points, run_points(case, points, workers=1))


def eq25(r_s: float = 0.25e-3, R_r: float = 5e-3) -> float:
    """k_max = k_r E_M r_s^4 / (E_rod R_r^4) with Table 1 (SEED_NOTES A 2.2, modulus E_M)."""
    return 57.0 * 60.5e9 * r_s**EXPONENT / (0.78e6 * R_r**EXPONENT)


def test_seed003_fig3_curvature_falls_with_rod_radius() -> None:
    radii = [3e-3, 4e-3, 5e-3, 6e-3, 7e-3]
    k_max = bending_sweep("R_r", radii)["peak_curvature [1/m]"].to_numpy()
    assert np.all(np.diff(k_max) < 0)  # Fig. 3: "decreasing with increasing of R_r"
    for value, radius in zip(k_max, radii, strict=True):
        assert value == pytest.approx(eq25(R_r=radius), rel=EQ25_RTOL)


def test_seed003_fig4_curvature_against_wire_radius() -> None:
    radii = [0.15e-3, 0.2e-3, 0.25e-3, 0.3e-3]
    table = bending_sweep("r_s", radii)
    k_max = table["peak_curvature [1/m]"].to_numpy()
    for value, radius in zip(k_max, radii, strict=True):
        assert value == pytest.approx(eq25(r_s=radius), rel=EQ25_RTOL)
    # eq 25 makes k_max grow as r_s^4; the paper's text says both this and the opposite
    # (SEED_NOTES A 2.3), so only the equation is checked. Table 1's 0.25 mm wire: 003-2.
    assert np.all(np.diff(k_max) > 0)
    assert k_max[2] == pytest.approx(28.5, rel=K_MAX_PAPER_RTOL)


def test_seed003_offset_does_not_move_the_actuating_curvature() -> None:
    # eq 25 is eq 19 with d_1 = 0: the restoring wire's offset does not limit k_max while w1 is
    # heated and w2 is martensite (it only sets w2's recoverable curvature, eq 21)
    k_max = bending_sweep("d_1", [1e-3, 2e-3, 3e-3, 4e-3])["peak_curvature [1/m]"].to_numpy()
    np.testing.assert_allclose(k_max, k_max[2], rtol=EQ25_RTOL)
    assert k_max[2] == pytest.approx(eq25(), rel=EQ25_RTOL)


# ------------------------------------------- seed 001, torque at 10 s under a temperature limit


def test_seed001_seed_point_matches_the_reconstruction() -> None:
    case = study("bipennate_rotary", ("n_coils",))
    n0 = case.params["n_coils"]
    (row,) = run_points(case, [{"n_coils": n0}])
    values = dict(zip([o.name for o in case.outputs], row.values, strict=True))
    assert values["force_at_drive_end"] == pytest.approx(136.0, rel=FORCE_RTOL)  # 001-8/13
    assert values["peak_temperature"] == pytest.approx(167.1, abs=TEMPERATURE_ATOL)  # 001-13
    assert values["torque_at_drive_end"] == pytest.approx(2.1, rel=TORQUE_RTOL)  # 001-11


TEMPERATURE_LIMIT = 150.0  # degC: below the seed run's 167 degC, so the limit binds


def test_seed001_constrained_torque_design() -> None:
    case = study("bipennate_rotary", ("n_coils", "geometry.cam.a_m", "input.current.peak"))
    outputs = {o.name: o for o in case.outputs}
    limit = Constraint(
        text=f"peak_temperature <= {TEMPERATURE_LIMIT} degC",
        output="peak_temperature",
        op="<=",
        limit=TEMPERATURE_LIMIT,
        unit="degC",
    )
    problem = Problem(
        case=case,
        lower=np.array([6.0, 0.070, 3.0]),
        upper=np.array([10.0, 0.085, 4.5]),
        objective=parse_objective("maximize torque_at_drive_end", outputs),
        constraints=(limit,),
    )
    result = optimise(problem, starts=3, seed=1, workers=2)
    assert result.status == "optimal", result.message
    assert result.outputs["peak_temperature"] <= TEMPERATURE_LIMIT * (1 + LIMIT_RTOL)
    assert result.active_constraints == [limit.text]
    # the same model on a 5 x 4 x 7 grid: no feasible point beats the optimum
    axes = [
        np.linspace(lo, hi, n)
        for lo, hi, n in zip(problem.lower, problem.upper, (5, 4, 7), strict=True)
    ]
    points = grid_points(case.variables, axes)
    table = sweep_table(case, points, run_points(case, points, workers=2))
    feasible = table[table["peak_temperature [degC]"] <= TEMPERATURE_LIMIT]
    best = feasible["torque_at_drive_end [N*m]"].max()
    assert math.isfinite(best)
    assert result.outputs["torque_at_drive_end"] >= best * (1 - GRID_SLACK)
