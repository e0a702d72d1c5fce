"""calib sweep: --vary parsing and addressing, headline outputs, the pool, spread, the command."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from calib.cli import main
from calib.errors import CalibError
from calib.result import FitResult, ParameterEstimate
from calib.sweep import StudyCase, evaluate, run_points, sweep_table
from calib.sweep_spec import grid_points, grid_values, range_values, resolve_variable
from calib.sweep_uncertainty import Material, sample_material
from models.base import Simulation
from models.elements.wire import STANDARD_GRAVITY
from models.headlines import contraction_work, drive_window, time_to_fraction
from models.parameters import ParameterSet
from models.protocol import Protocol
from models.registry import get_device

EXACT = 1e-12  # identities evaluated in floating point
SAMPLE_COV_RTOL = 0.1  # 4000 draws: the sample standard deviation is within ~2 % (1 sigma)
SAMPLE_CORR_ATOL = 0.05  # 4000 draws: a sample correlation's standard error is about 0.01
TRAPEZOID_RTOL = 1e-3  # an exponential sampled every 10 ms, integrated by the trapezoid rule

WIRE = get_device("sma_wire")


def wire_case(*names: str, geometry: dict | None = None, t_end: float = 12.0) -> StudyCase:
    seed = WIRE.seed_experiment()
    geometry = geometry or seed.geometry
    return StudyCase(
        model="sma_wire",
        params=ParameterSet.from_specs(WIRE.parameters),
        geometry=geometry,
        ambient_c=seed.ambient_c,
        inputs=seed.inputs,
        time=np.arange(0.0, t_end + 0.005, 0.01),
        variables=tuple(resolve_variable(WIRE, n, geometry, seed.inputs, "--vary") for n in names),
    )


def test_vary_forms() -> None:
    name, values = grid_values("h=50:150:5")
    assert name == "h" and np.allclose(values, [50, 75, 100, 125, 150], rtol=0, atol=EXACT)
    assert grid_values("geometry.wire.length_m=0.05, 0.1,0.2")[1].tolist() == [0.05, 0.1, 0.2]
    assert grid_values("h=80")[1].tolist() == [80.0]
    assert range_values("h=50:150") == ("h", 50.0, 150.0)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("h", "--vary h: expected NAME=START:STOP:N"),
        ("h=1:2", "--vary h=1:2: expected START:STOP:N"),
        ("h=1:2:x", "N must be a whole number"),
        ("h=1:2:1", "N must be >= 2"),
        ("h=1,a", "'a' is not a number"),
        ("h=nan", "values must be finite"),
    ],
)
def test_bad_vary_names_the_flag(spec: str, message: str) -> None:
    with pytest.raises(CalibError, match=message) as caught:
        grid_values(spec)
    assert str(caught.value).startswith("--vary ") and "\n" not in str(caught.value)


def test_addressing_parameters_geometry_inputs() -> None:
    seed = WIRE.seed_experiment()

    def resolve(name: str):  # noqa: ANN202
        return resolve_variable(WIRE, name, seed.geometry, seed.inputs, "--vary")

    assert (resolve("h").kind, resolve("h").unit) == ("parameter", "W/(m^2*K)")
    assert resolve("geometry.wire.length_m").unit == "m"
    assert resolve("geometry.load.stiffness_n_per_m").unit == "N/m"
    assert (resolve("input.drive.peak").kind, resolve("input.drive.peak").unit) == ("input", "A")
    assert resolve("ambient_c").unit == "degC"
    with pytest.raises(CalibError, match="--vary geometry.wire.radius_m: sma_wire has no geometry"):
        resolve("geometry.wire.radius_m")
    with pytest.raises(CalibError, match="--vary hh: not a parameter of sma_wire"):
        resolve("hh")
    with pytest.raises(CalibError, match="has no input 'heater'"):
        resolve("input.heater.peak")


def test_a_varied_value_reaches_the_simulation() -> None:
    # the geometry number, the parameter and the drive level each change the run as set directly
    case = wire_case("geometry.wire.length_m", "h", "input.drive.peak")
    point = {"geometry.wire.length_m": 0.2, "h": 120.0, "input.drive.peak": 0.5}
    seed = WIRE.seed_experiment()
    geometry = {**seed.geometry, "wire": {"diameter_m": 2.54e-4, "length_m": 0.2}}
    direct = WIRE.simulate(
        ParameterSet.from_specs(WIRE.parameters).with_values({"h": 120.0}),
        {"drive": Protocol.steps("current", [[0.0, 0.0], [1.0, 0.5], [9.0, 0.0]])},
        case.time,
        setup=WIRE.setup(geometry, seed.ambient_c),
    )
    outputs = evaluate(case, point)
    assert outputs["stroke"] == pytest.approx(float(direct["displacement"].max()), rel=EXACT)
    assert outputs["peak_temperature"] == pytest.approx(
        float(direct["temperature"].max()), rel=EXACT
    )


def test_time_to_90_of_an_exponential_is_ln_10_tau() -> None:
    # 1 - exp(-t / tau) reaches 0.9 of its rise at tau ln 10 (linear interpolation: dt^2 error)
    t = np.arange(0.0, 60.0, 0.01)
    tau, start = 3.0, 2.0
    values = np.where(t < start, 0.0, 1.0 - np.exp(-(t - start) / tau))
    assert time_to_fraction(t, values, start) == pytest.approx(tau * math.log(10.0), rel=1e-4)
    assert math.isnan(time_to_fraction(t, np.zeros_like(t), start))


def test_drive_window_is_the_pulse() -> None:
    pulse = {"drive": Protocol.steps("current", [[0.0, 0.0], [1.0, 0.65], [9.0, 0.0]])}
    assert drive_window(pulse) == (1.0, 9.0)
    assert drive_window({"drive": Protocol.steps("current", [[0.0, 0.3]])}) == (0.0, math.inf)


def test_dead_weight_work_is_weight_times_stroke() -> None:
    # against a dead weight the force is m g throughout, so sum F dx (dx > 0) = m g x_max when
    # the contraction is monotone up to its peak (independent expectation: W = m g h)
    mass = 0.3
    geometry = {
        "wire": {"diameter_m": 2.54e-4, "length_m": 0.1},
        "load": {"kind": "dead_weight", "mass_kg": mass},
    }
    case = wire_case(geometry=geometry, t_end=9.0)  # heating only: monotone contraction
    params, setup, inputs = case.params, WIRE.setup(geometry, 23.0), case.inputs
    sim: Simulation = WIRE.simulate(params, inputs, case.time, setup=setup)
    stroke = float(sim["displacement"].max() - sim["displacement"][0])
    assert contraction_work(sim) == pytest.approx(mass * STANDARD_GRAVITY * stroke, rel=1e-9)
    outputs = evaluate(case, {})
    energy = np.trapezoid(sim["current"] * sim["voltage"], sim.time)
    assert outputs["energy"] == pytest.approx(energy, rel=EXACT)
    assert outputs["efficiency"] == pytest.approx(outputs["work"] / energy, rel=EXACT)


def test_pool_gives_the_serial_table_in_order() -> None:
    case = wire_case("h", "geometry.load.stiffness_n_per_m")
    points = grid_points(case.variables, [np.array([60.0, 90.0, 140.0]), np.array([500.0, 2e3])])
    serial = run_points(case, points, workers=1)
    pooled = run_points(case, points, workers=2, points_per_task=2)
    for a, b in zip(serial, pooled, strict=True):
        np.testing.assert_array_equal(a.values, b.values)
    table = sweep_table(case, points, serial)
    assert list(table.columns[:3]) == [
        "h [W/(m^2*K)]",
        "geometry.load.stiffness_n_per_m [N/m]",
        "peak_force [N]",
    ]
    assert table["h [W/(m^2*K)]"].tolist() == [60.0, 60.0, 90.0, 90.0, 140.0, 140.0]
    # more convection, cooler wire, at every spring rate
    peak = table["peak_temperature [degC]"].to_numpy().reshape(3, 2)
    assert np.all(np.diff(peak, axis=0) < 0)


def test_a_failing_point_is_nan_with_its_error() -> None:
    case = wire_case("geometry.wire.diameter_m")
    results = run_points(case, [{"geometry.wire.diameter_m": d} for d in (2.54e-4, -1.0)])
    assert results[0].error is None and np.isfinite(results[0].values[:3]).all()
    assert "diameter" in (results[1].error or "") and np.isnan(results[1].values).all()


def test_material_samples_follow_the_covariance(rng: np.random.Generator) -> None:
    sd, r = np.array([2.0, 5.0]), 0.8
    cov = np.array([[sd[0] ** 2, r * sd[0] * sd[1]], [r * sd[0] * sd[1], sd[1] ** 2]])

    def material(h_min: float) -> Material:
        return Material(
            source="test",
            values={"As": 70.0, "h": 90.0},
            names=("As", "h"),
            mean=np.array([70.0, 90.0]),
            covariance=cov,
            lower=np.array([-50.0, h_min]),
            upper=np.array([250.0, 1e4]),
        )

    draws = sample_material(material(1.0), 4000, rng)  # bounds 16 sd away: no clipping
    As, h = (np.array([d[n] for d in draws]) for n in ("As", "h"))
    assert As.std() == pytest.approx(sd[0], rel=SAMPLE_COV_RTOL)
    assert h.std() == pytest.approx(sd[1], rel=SAMPLE_COV_RTOL)
    assert np.corrcoef(As, h)[0, 1] == pytest.approx(r, abs=SAMPLE_CORR_ATOL)
    clipped = np.array([d["h"] for d in sample_material(material(88.0), 4000, rng)])
    # 88 is 0.4 sd below the mean: P(h < 88) = Phi(-0.4) = 0.345 of the draws sit on the bound
    assert clipped.min() == 88.0
    assert np.mean(clipped == 88.0) == pytest.approx(0.345, abs=SAMPLE_CORR_ATOL)


def write_fit(path: Path, *, stderr_h: float | None = 8.0) -> Path:
    """A minimal fit.json of sma_wire with h fitted (value 110, standard error ``stderr_h``)."""
    spec = {p.name: p for p in WIRE.parameters}["h"]
    fit = FitResult(
        status="converged",
        message="",
        model="sma_wire",
        model_version="1",
        method="least_squares",
        parameters={
            "h": ParameterEstimate(
                name="h",
                unit=spec.unit,
                value=110.0,
                stderr=stderr_h,
                ci95=None,
                min=spec.lower,
                max=spec.upper,
                vary=True,
                initial=spec.default,
                reference=spec.default,
                source=spec.source,
                description=spec.description,
                origin="fitted",
            )
        },
        correlation={"h": {"h": 1.0}},
        metrics={},
        validation={},
        chisqr=1.0,
        redchi=1.0,
        aic=0.0,
        bic=0.0,
        ndata=10,
        nvarys=1,
        nfev=1,
        wall_s=0.0,
        warnings=(),
        inputs=(),
        versions={},
        command="test",
    )
    path.write_text(fit.to_json())
    return path


def test_sweep_command_writes_the_table_and_spread(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    fit = write_fit(tmp_path / "fit.json")
    out, figure = tmp_path / "sweep.csv", tmp_path / "sweep.svg"
    code = main(
        ["sweep", "sma_wire", "--vary", "geometry.wire.length_m=0.05:0.15:3",
         "--material", str(fit), "--samples", "8", "--t-end", "12", "--workers", "1",
         "--out", str(out), "--figure", str(figure)]
    )  # fmt: skip
    assert code == 0, capsys.readouterr().err
    table = pd.read_csv(out)
    assert table.columns[0] == "geometry.wire.length_m [m]" and len(table) == 3
    low, mid, high = (table[f"peak_temperature{s} [degC]"].to_numpy() for s in (" p5", "", " p95"))
    assert np.all(low <= high) and np.all(low < mid + 1e-9) and np.all(mid < high + 1e-9)
    # the material came from the fit: h = 110 at every point (not the default)
    case = wire_case("geometry.wire.length_m", t_end=12.0)
    case = StudyCase(**{**case.__dict__, "params": case.params.with_values({"h": 110.0})})
    expected = evaluate(case, {"geometry.wire.length_m": 0.1})["peak_temperature"]
    assert mid[1] == pytest.approx(expected, rel=1e-9)
    assert figure.read_text().startswith("<?xml") and "peak_temperature" in figure.read_text()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--vary", "hh=1:2:3"], "calib sweep: error: --vary hh: not a parameter of sma_wire"),
        (["--vary", "h=0:2:3"], "--vary h=0: outside the bounds"),
        (["--vary", "h=1:2:3", "--samples", "4"], "--samples: needs --material"),
        (["--vary", "h=1:2:3", "--figure", "x.gif"], "--figure x.gif: expected a name ending"),
        ([], "--vary: give at least one"),
        (
            ["--vary", "h=80", "--vary", "As=60", "--vary", "Af=80", "--figure", "f.svg"],
            "--figure: a sweep figure shows one or two --vary axes",
        ),
    ],
)
def test_bad_input_exits_2_with_one_line_and_writes_nothing(
    tmp_path: Path,
    capsys,  # noqa: ANN001
    args: list[str],
    message: str,
) -> None:
    out = tmp_path / "sweep.csv"
    code = main(["sweep", "sma_wire", *args, "--workers", "1", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1
    assert not out.exists()


def test_material_without_standard_errors_cannot_be_sampled(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    fit = write_fit(tmp_path / "fit.json", stderr_h=None)
    code = main(
        ["sweep", "sma_wire", "--vary", "h=80,90", "--material", str(fit), "--samples", "4",
         "--workers", "1", "--out", str(tmp_path / "s.csv")]
    )  # fmt: skip
    assert code == 2 and "reports no standard errors" in capsys.readouterr().err


def test_every_device_lists_headline_outputs_with_units() -> None:
    from calib.model_info import describe_models

    for model in describe_models():
        headlines = model["headline_outputs"]
        assert headlines, model["name"]
        assert all(h["unit"] and h["description"] for h in headlines)
        names = [h["name"] for h in headlines]
        assert len(names) == len(set(names)), model["name"]
    wire = next(m for m in describe_models() if m["name"] == "sma_wire")
    units = {h["name"]: h["unit"] for h in wire["headline_outputs"]}
    assert units["peak_temperature"] == "degC" and units["stroke"] == "m"


@pytest.mark.parametrize("model", ["isobaric", "origami_muscle", "knee_orthosis"])
def test_every_device_sweeps_its_seed_experiment(model: str) -> None:
    # the dedicated and the generic headline lists give finite peaks on a seed run (the generic
    # time to 90 % is undefined where the first output falls, as knee_orthosis' angle does)
    device = get_device(model)
    seed = device.seed_experiment()
    case = StudyCase(
        model=model,
        params=ParameterSet.from_specs(device.parameters),
        geometry=seed.geometry,
        ambient_c=seed.ambient_c,
        inputs=seed.inputs,
        time=np.linspace(0.0, seed.t_end, 201),
        variables=(),
    )
    (result,) = run_points(case, [{}])
    peaks = [v for o, v in zip(case.outputs, result.values, strict=True) if o.name != "time_to_90"]
    assert result.error is None and np.isfinite(peaks).all()


def test_geometry_option_switches_the_reference_setup(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    out = tmp_path / "snake.csv"
    code = main(
        ["sweep", "snake_wire", "--geometry", "kinetics=paper",
         "--vary", "geometry.spring.stiffness_n_m_per_rad=110", "--workers", "1", "--out", str(out)]
    )  # fmt: skip
    assert code == 0, capsys.readouterr().err
    rotation = math.degrees(pd.read_csv(out)["rotation_1 [rad]"].iloc[0])
    assert rotation == pytest.approx(5.485, rel=1e-3)  # SEED_NOTES A 1.4 column A, paper mode
    code = main(
        ["sweep", "snake_wire", "--geometry", "kinetics=fast", "--vary", "h=80",
         "--workers", "1", "--out", str(tmp_path / "bad.csv")]
    )  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "--geometry): geometry.kinetics: expected one of" in err
    assert not (tmp_path / "bad.csv").exists()


def test_set_wins_over_the_material_and_is_not_sampled(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    fit = write_fit(tmp_path / "fit.json")
    out = tmp_path / "s.csv"
    code = main(
        ["sweep", "sma_wire", "--vary", "geometry.wire.length_m=0.1", "--material", str(fit),
         "--set", "h=70", "--t-end", "12", "--workers", "1", "--out", str(out)]
    )  # fmt: skip
    assert code == 0, capsys.readouterr().err
    case = wire_case("geometry.wire.length_m", t_end=12.0)
    case = StudyCase(**{**case.__dict__, "params": case.params.with_values({"h": 70.0})})
    expected = evaluate(case, {"geometry.wire.length_m": 0.1})["peak_temperature"]
    assert pd.read_csv(out)["peak_temperature [degC]"].iloc[0] == pytest.approx(expected, rel=1e-9)
    code = main(
        ["sweep", "sma_wire", "--vary", "h=80", "--material", str(fit), "--set", "h=70",
         "--samples", "4", "--workers", "1", "--out", str(out)]
    )  # fmt: skip
    assert code == 2 and "reports no standard errors" in capsys.readouterr().err
