"""snake_wire (seed 000): acceptance checks 000-1 ... 000-8, step halving and a second integrator."""

from __future__ import annotations

import copy
import math
import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from models.base import Simulation
from models.devices.snake_wire import DEFAULT_MAX_STEP, PARAMETERS, SnakeWire
from models.elements.snake_joint import (
    JointMaterial,
    integrate_joint,
    joint_constants,
    link_inertias,
    paper_rhs,
)
from models.errors import SetupError, SimulationError
from models.parameter_sets.seed000 import SEED000_GEOMETRY
from models.parameters import ParameterSet
from models.protocol import Protocol

ANALYTIC_RTOL = 1e-6  # SEED_NOTES A 4, check 000-1: closed form, integrator tolerance
RECONSTRUCTION_RTOL = 1e-3  # SEED_NOTES A 4, check 000-3: regression against the reconstruction
PAPER_DT_FRACTION = 0.05  # SEED_NOTES A 4, check 000-2: 5 % of T - T_inf
PAPER_ROTATION_RTOL = 0.08  # SEED_NOTES A 4, check 000-4: +-8 % each
PAPER_RATIO_RTOL = 0.05  # SEED_NOTES A 4, check 000-5: +-5 %
INVERSE_K_RTOL = (
    0.05  # check 000-6 "rotation ~ 1/K" is qualitative: K theta constant to 000-5's 5 %
)
RETURN_DEG = 0.1  # SEED_NOTES A 4, check 000-6: back within 0.1 deg of 0 after cooling
WINDOWED_ATOL_DEG = 0.05  # SEED_NOTES A 4, check 000-7: +-0.05 deg
SINGULAR_TIME_ATOL = 0.1  # s; SEED_NOTES A 1.3 prints the blow-up time to one decimal (5.6 s)
PAPER_STEP_CONVERGENCE = 1e-5  # RK4: halving the default step moves the angles < 1e-5 x range
WINDOWED_STEP_CONVERGENCE = 5e-4  # Verlet (2nd order): the phase of the undamped joint oscillation
IVP_RTOL = 1e-4  # the bound for RK4 against LSODA (rtol 1e-10) on the same ODE
INVARIANT_RTOL = 1e-8  # exact differentials of eqs 6-7 along an RK4 path (truncation only)
INERTIA_RTOL = 5e-3  # SEED_NOTES A 1.1 prints the inertias to 3 significant figures

DEVICE = SnakeWire()
CALIBRATED_H = 95.73  # W/(m^2 K); SEED_NOTES A 1.4 column B: T_ss(6 V, 0.7 m) = 80 degC
OUTPUT_TIMES = np.arange(0.0, 50.0 + 1e-9, 0.01)


def geometry(length: float = 0.7, stiffness: float = 110.0, kinetics: str = "paper") -> dict:
    g = copy.deepcopy(SEED000_GEOMETRY)
    g["wire"]["length_m"] = length  # type: ignore[index]
    g["spring"]["stiffness_n_m_per_rad"] = stiffness  # type: ignore[index]
    g["kinetics"] = kinetics
    return g


def run(
    voltage: float,
    length: float = 0.7,
    stiffness: float = 110.0,
    kinetics: str = "paper",
    values: dict[str, float] | None = None,
    max_step: float = DEFAULT_MAX_STEP,
    time: np.ndarray = OUTPUT_TIMES,
    pulse_end: float = 20.0,
) -> Simulation:
    """Both wires at ``voltage`` from 0 to ``pulse_end`` s, then off (SEED_NOTES A 1.2)."""
    p = ParameterSet.from_specs(DEVICE.parameters).with_values(values or {})
    pulse = Protocol.steps("voltage", [[0.0, voltage], [pulse_end, 0.0]])
    setup = DEVICE.setup(geometry(length, stiffness, kinetics), 23.0)
    return DEVICE.simulate(
        p, {"wire_1": pulse, "wire_2": pulse}, time, setup=setup, max_step=max_step
    )


def plateau_deg(sim: Simulation, joint: int = 1) -> float:
    """Mean rotation over the last 2 s of the 20 s pulse (SEED_NOTES A 1.4) [deg]."""
    window = (sim.time >= 18.0) & (sim.time <= 20.0)
    return float(np.degrees(np.mean(sim[f"angle_{joint}"][window])))


def steady_temperature(voltage: float, length: float, h: float) -> float:
    """T_inf + V^2 / (R h A_s), R = 6 ohm x L_w / 0.7 m, A_s = 2 pi r_w L_w (eq 5)."""
    resistance = 6.0 * length / 0.7
    return 23.0 + voltage**2 / (resistance * h * 2.0 * math.pi * 0.25e-3 * length)


@pytest.mark.parametrize("kinetics", ["paper", "windowed"])
def test_000_1_long_pulse_settles_at_the_closed_form(kinetics: str) -> None:
    sim = run(6.0, kinetics=kinetics, time=np.array([0.0, 80.0]), pulse_end=100.0)
    # 80 s is 26 thermal time constants (3.05 s): the exponential tail is below 1e-11
    expected = steady_temperature(6.0, 0.7, 85.0)
    assert sim["temperature_1"][-1] == pytest.approx(expected, rel=ANALYTIC_RTOL)
    assert sim["temperature_2"][-1] == pytest.approx(expected, rel=ANALYTIC_RTOL)


def test_000_1_temperature_follows_the_exponential() -> None:
    sim = run(6.0, time=np.linspace(0.0, 20.0, 201))
    # tau = m_w c_p / (h A_s) = rho c_p r_w / (2 h), m_w = rho pi r_w^2 L_w (SEED_NOTES A 1.2)
    tau = 6450.0 * 322.0 * 0.25e-3 / (2.0 * 85.0)
    t_ss = steady_temperature(6.0, 0.7, 85.0)
    expected = t_ss + (23.0 - t_ss) * np.exp(-sim.time / tau)
    np.testing.assert_allclose(sim["temperature_1"], expected, rtol=ANALYTIC_RTOL)


def test_000_2_one_calibrated_constant_gives_all_four_temperatures() -> None:
    # h calibrated on the 6 V point only: T_ss(6 V, 0.7 m) = 80 degC in closed form
    resistance, area = 6.0, 2.0 * math.pi * 0.25e-3 * 0.7
    h = 6.0**2 / (resistance * area * (80.0 - 23.0))
    # paper values: SEED_NOTES A 1.4 (5 V ~62, 6 V ~80, 8.2 V at 0.9 m 88, 3.2 V at 0.42 m 70)
    for voltage, length, paper in ((5.0, 0.7, 62.0), (6.0, 0.7, 80.0), (8.2, 0.9, 88.0),
                                   (3.2, 0.42, 70.0)):  # fmt: skip
        peak = float(np.max(run(voltage, length, values={"h": h})["temperature_1"]))
        assert abs(peak - paper) <= PAPER_DT_FRACTION * (paper - 23.0), (voltage, length, peak)


def test_000_3_table_i_as_read_gives_87_1_degc() -> None:
    # SEED_NOTES A 1.4 column A: T_max(6 V, 0.7 m) = 87.10 degC with h = 85
    peak = float(np.max(run(6.0)["temperature_1"]))
    assert peak == pytest.approx(87.10, rel=RECONSTRUCTION_RTOL)


# (voltage, L_w, K, paper rotation, reconstruction column A): SEED_NOTES A 1.4, Tables III/IV
TABLE_ROTATIONS = [
    (6.0, 0.7, 100.0, 6.1, 5.963),
    (6.0, 0.7, 110.0, 5.5, 5.485),
    (6.0, 0.7, 120.0, 5.0, 5.074),
    (8.2, 0.9, 110.0, 6.2, 6.254),
    (3.2, 0.42, 110.0, 4.4, 4.164),
]


@pytest.fixture(scope="module")
def table_runs() -> dict[tuple[float, float, float], Simulation]:
    return {(v, lw, k): run(v, lw, k) for v, lw, k, _, _ in TABLE_ROTATIONS}


@pytest.mark.parametrize(("voltage", "length", "stiffness", "paper", "reference"), TABLE_ROTATIONS)
def test_000_4_paper_mode_reproduces_tables_iii_and_iv(
    table_runs: dict, voltage: float, length: float, stiffness: float, paper: float,
    reference: float,
) -> None:  # fmt: skip
    sim = table_runs[(voltage, length, stiffness)]
    for joint in (1, 2):  # the plateau is quasi-static: both joints, whatever their inertia
        rotation = plateau_deg(sim, joint)
        assert rotation == pytest.approx(paper, rel=PAPER_ROTATION_RTOL)
        assert rotation == pytest.approx(reference, rel=RECONSTRUCTION_RTOL)


def test_000_5_paper_mode_ratios(table_runs: dict) -> None:
    rot = {key: plateau_deg(sim) for key, sim in table_runs.items()}
    # SEED_NOTES A 4, check 000-5: 1.22 and 1.127 as printed
    assert rot[(6.0, 0.7, 100.0)] / rot[(6.0, 0.7, 120.0)] == pytest.approx(
        1.22, rel=PAPER_RATIO_RTOL
    )
    assert rot[(8.2, 0.9, 110.0)] / rot[(6.0, 0.7, 110.0)] == pytest.approx(
        1.127, rel=PAPER_RATIO_RTOL
    )


def test_000_6_rotation_goes_as_1_over_k_and_returns_after_cooling(table_runs: dict) -> None:
    runs = [table_runs[(6.0, 0.7, k)] for k in (100.0, 110.0, 120.0)]
    k_theta = [k * plateau_deg(sim) for k, sim in zip((100.0, 110.0, 120.0), runs, strict=True)]
    assert max(k_theta) / min(k_theta) - 1.0 <= INVERSE_K_RTOL
    peaks = [float(np.max(sim["temperature_1"])) for sim in runs]
    assert peaks[0] == pytest.approx(peaks[1], rel=1e-12) == pytest.approx(peaks[2], rel=1e-12)
    for sim in table_runs.values():
        for joint in (1, 2):
            assert abs(math.degrees(sim[f"angle_{joint}"][-1])) <= RETURN_DEG


@pytest.mark.parametrize(("voltage", "reference"), [(5.0, 0.00), (6.0, 0.21)])
def test_000_7_windowed_kinetics_barely_moves(voltage: float, reference: float) -> None:
    # SEED_NOTES A 1.4 column C: windowed law, thermal as in column B (h = 95.73)
    sim = run(voltage, kinetics="windowed", values={"h": CALIBRATED_H})
    for joint in (1, 2):
        assert plateau_deg(sim, joint) == pytest.approx(reference, abs=WINDOWED_ATOL_DEG)
    xi = sim["martensite_fraction_1"]
    assert np.all((xi >= 0.0) & (xi <= 1.0))


@pytest.mark.parametrize("values", [{"Omega": -1.12e9}, {"D": 75e9}])
def test_000_8_singular_parameter_sets_raise(values: dict[str, float]) -> None:
    with pytest.raises(SimulationError, match="singular kinetics"):
        run(6.0, values=values)
    # SEED_NOTES A 1.3: the blow-up at t ~ 5.6 s at 6 V (reproduced with the column-B thermal)
    with pytest.raises(SimulationError, match="singular kinetics") as error:
        run(6.0, values=values | {"h": CALIBRATED_H})
    found = float(re.search(r"t = ([0-9.]+) s", str(error.value)).group(1))  # type: ignore[union-attr]
    assert found == pytest.approx(5.6, abs=SINGULAR_TIME_ATOL)


def test_calibrated_thermal_gives_the_reconstructions_4_934_deg() -> None:
    # SEED_NOTES A 1.1 / 1.4 column B: 4.934 deg for joint 1 and for joint 2
    sim = run(6.0, values={"h": CALIBRATED_H})
    for joint in (1, 2):
        assert plateau_deg(sim, joint) == pytest.approx(4.934, rel=RECONSTRUCTION_RTOL)


@pytest.mark.parametrize(
    ("kinetics", "tolerance"),
    [("paper", PAPER_STEP_CONVERGENCE), ("windowed", WINDOWED_STEP_CONVERGENCE)],
)
def test_halving_the_step_changes_little(kinetics: str, tolerance: float) -> None:
    coarse = run(6.0, kinetics=kinetics)
    fine = run(6.0, kinetics=kinetics, max_step=DEFAULT_MAX_STEP / 2)
    for channel in ("angle_1", "angle_2", "temperature_1", "martensite_fraction_2"):
        span = np.ptp(fine[channel])
        assert np.max(np.abs(coarse[channel] - fine[channel])) <= tolerance * span, channel


def test_paper_mode_agrees_with_lsoda() -> None:
    # second integrator on the same ODE (eqs 1-9), across the switch-off at 20 s
    p = ParameterSet.from_specs(DEVICE.parameters)
    material = JointMaterial(**{s.name: p[s.name] for s in PARAMETERS})
    setup = DEVICE.setup(geometry(), 23.0)
    time = np.arange(0.0, 25.0 + 1e-9, 0.05)
    sim = run(6.0, time=time)
    for j, joint in enumerate(setup.joints, start=1):
        c = joint_constants(material, joint, 23.0, xi_M=1.0)
        y0, pieces = np.array([0.0, 0.0, 23.0, 0.0, 1.0]), []
        for start, end, voltage in ((0.0, 20.0, 6.0), (20.0, 25.0, 0.0)):
            sol = solve_ivp(
                lambda t, y, v=voltage, c=c: paper_rhs(y, v, c)[0], (start, end), y0,
                method="LSODA", t_eval=time[(time >= start) & (time <= end)], rtol=1e-10,
                atol=[1e-12, 1e-10, 1e-9, 1e-1, 1e-12],
            )  # fmt: skip
            assert sol.success, sol.message
            pieces.append(sol.y if start == 0.0 else sol.y[:, 1:])
            y0 = sol.y[:, -1]
        reference = np.hstack(pieces)
        scale = np.max(np.abs(reference[0]))
        assert np.max(np.abs(sim[f"angle_{j}"] - reference[0])) <= IVP_RTOL * scale
        np.testing.assert_allclose(sim[f"temperature_{j}"], reference[2], rtol=IVP_RTOL)


def test_paper_mode_keeps_the_exact_differentials_of_eqs_6_and_7() -> None:
    # eq 7 is d/dt of xi = xi_M/2 (cos phi + 1); eq 6 integrates to sigma = D eps + Theta dT + Omega dxi
    p = ParameterSet.from_specs(DEVICE.parameters)
    material = JointMaterial(**{s.name: p[s.name] for s in PARAMETERS})
    joint = DEVICE.setup(geometry(), 23.0).joints[1]
    grid = np.arange(0.0, 30.0 + 1e-9, DEFAULT_MAX_STEP)
    drive = np.where(grid[:-1] < 20.0, 6.0, 0.0)
    h = integrate_joint(material, joint, 23.0, kinetics="paper", time=grid, voltage=drive, xi_M=1.0)
    a_A = math.pi / (material.Af - material.As)
    phi = a_A * (h.temperature - material.As) - a_A / material.CA * h.stress
    phi0 = a_A * (23.0 - material.As)
    np.testing.assert_allclose(
        h.martensite_fraction - 1.0, 0.5 * (np.cos(phi) - math.cos(phi0)), atol=INVARIANT_RTOL
    )
    strain = -joint.arm / joint.wire_length * h.angle  # eq 2 integrated from rest
    sigma = material.D * strain + material.Theta * (h.temperature - 23.0)
    sigma += material.Omega * (h.martensite_fraction - 1.0)
    np.testing.assert_allclose(h.stress, sigma, atol=INVARIANT_RTOL * np.max(h.stress))


def test_link_inertias_match_the_notes() -> None:
    # SEED_NOTES A 1.1: I_1 = 0.0667 kg m^2 (L-shape), I_2 = 0.0133 kg m^2
    i1, i2 = link_inertias(0.1, 1.0)
    assert i1 == pytest.approx(0.0667, rel=INERTIA_RTOL)
    assert i2 == pytest.approx(0.0133, rel=INERTIA_RTOL)


def test_seed_experiment_and_headlines_name_their_kinetics() -> None:
    experiment = DEVICE.seed_experiment()
    time = np.arange(0.0, experiment.t_end + 1e-9, 0.01)
    p = ParameterSet.from_specs(DEVICE.parameters)
    for kinetics in ("windowed", "paper"):
        setup = DEVICE.setup(dict(experiment.geometry) | {"kinetics": kinetics}, 23.0)
        lines = DEVICE.headlines(DEVICE.simulate(p, experiment.inputs, time, setup=setup))
        by_name = {line.name: line for line in lines}
        peak = by_name["peak temperature, wire 1"]
        assert (peak.paper, peak.unit) == (80.0, "degC")
        assert peak.value == pytest.approx(87.10, rel=RECONSTRUCTION_RTOL)  # check 000-3
        rotation = by_name["plateau rotation, joint 2"]
        assert rotation.paper == 5.5 and kinetics in rotation.source
        if kinetics == "paper":  # SEED_NOTES A 1.4 column A: 5.485 deg
            assert rotation.value == pytest.approx(5.485, rel=RECONSTRUCTION_RTOL)
        else:  # the windowed law at 87 degC moves far less than the paper's 5.5 deg
            assert 0.0 < rotation.value < 1.0


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"kinetics": "tanaka"}, "geometry.kinetics"),
        ({"wire": {"radius_m": -1.0, "length_m": 0.7}}, "geometry.wire.radius_m"),
        ({"spring": {"stiffness": 110.0}}, "geometry.spring.stiffness"),
        ({"extra": 1}, "geometry.extra"),
    ],
)
def test_setup_errors_name_the_key(change: dict, key: str) -> None:
    with pytest.raises(SetupError, match=re.escape(key)):
        DEVICE.setup(geometry() | change, 23.0)
