"""Regenerate the bundled example sessions from known parameters and a sensor model.

Each session folder gets the raw logger file, its ``session.yaml`` and a ``truth.yaml`` with
the parameters and sensor settings that made it. The simulation runs with a 1 ms step (the
fitter's default is 5 ms), so a fit also sees the discretisation error it would see on real data.

    python examples/make_examples.py            # rewrites examples/wire-*/
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from models.base import Simulation
from models.devices.sma_wire import SmaWire
from models.parameters import ParameterSet
from models.protocol import Protocol

HERE = Path(__file__).resolve().parent
GENERATOR_STEP = 1e-3  # s, finer than the fitter's 5 ms
SEED = 20261213

# The "true" material of both example wires: Flexinol-like, but not the library defaults.
TRUTH = {"As": 70.5, "Af": 81.0, "CA": 9.2e6, "h": 96.0}


@dataclass(frozen=True)
class Sensor:
    """A logger channel: noise (1 sigma) and resolution in the file's unit, scale from SI."""

    column: str
    unit: str
    per_si: float  # file value per SI value (1e3 for m -> mm)
    noise: float
    resolution: float
    offset: float = 0.0  # raw offset in the file's unit (e.g. an amplifier's zero error)


def sensor_reading(rng: np.random.Generator, si_values: np.ndarray, sensor: Sensor) -> np.ndarray:
    """Raw logger values: scaled, offset, with white noise, quantised to the resolution."""
    raw = si_values * sensor.per_si + sensor.offset + rng.normal(0.0, sensor.noise, si_values.size)
    return np.round(raw / sensor.resolution) * sensor.resolution


def decimals(resolution: float) -> int:
    return max(0, -int(math.floor(math.log10(resolution))))


def write_session(
    folder: Path,
    manifest: dict,
    columns: dict[str, np.ndarray],
    resolutions: dict[str, float],
    truth: dict,
    delimiter: str,
) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    names = list(columns)
    lines = [delimiter.join(names)]
    formats = [f"{{:.{decimals(resolutions[n])}f}}" for n in names]
    for row in zip(*(columns[n] for n in names), strict=True):
        lines.append(delimiter.join(f.format(v) for f, v in zip(formats, row, strict=True)))
    data_file = manifest["sensors"]["logger"]["file"]
    (folder / data_file).write_text("\n".join(lines) + "\n", encoding="utf-8")
    (folder / "session.yaml").write_text(
        yaml.safe_dump(manifest, sort_keys=False), encoding="utf-8"
    )
    (folder / "truth.yaml").write_text(yaml.safe_dump(truth, sort_keys=False), encoding="utf-8")


def simulate(manifest: dict, duration: float, rate_hz: float) -> tuple[np.ndarray, Simulation]:
    device = SmaWire()
    setup = device.setup(manifest["geometry"], manifest["ambient_c"])
    p = manifest["protocol"]
    protocol = Protocol.steps(p["kind"], p["steps"])
    params = ParameterSet.from_specs(device.parameters).with_values(TRUTH)
    time = np.arange(0.0, duration, 1.0 / rate_hz)
    return time, device.simulate(
        params, {"drive": protocol}, time, setup=setup, max_step=GENERATOR_STEP
    )


def bias_spring_session(rng: np.random.Generator) -> None:
    """Displacement (laser, mm) and wire temperature (thermocouple) at 50 Hz; a minor loop."""
    manifest = {
        "session": "wire-bias-spring",
        "device": "sma_wire",
        "description": "Flexinol-like 0.010 in wire on a 1 N/mm bias spring, 680 mA: a full "
        "cycle (1-9 s), then a 4 s pulse that stops half way through the transformation "
        "(a minor loop)",
        "ambient_c": 23.0,
        "geometry": {
            "wire": {"diameter_m": 2.54e-4, "length_m": 0.10},
            "load": {"kind": "bias_spring", "stiffness_n_per_m": 1000.0, "preload_n": 3.0},
        },
        "protocol": {
            "kind": "current",
            "unit": "A",
            "steps": [[0.0, 0.0], [1.0, 0.68], [9.0, 0.0], [17.0, 0.68], [21.0, 0.0]],
        },
        "sensors": {
            "logger": {
                "file": "logger.csv",
                "format": "csv",
                "time": {"column": "t_s", "unit": "s"},
                "channels": {
                    "displacement": {"column": "x_mm", "unit": "mm"},
                    "temperature": {"column": "T_C", "unit": "degC"},
                    "current": {"column": "I_A", "unit": "A"},
                },
            }
        },
    }
    time, sim = simulate(manifest, duration=34.0, rate_hz=50.0)
    sensors = {
        "displacement": Sensor("x_mm", "mm", 1e3, noise=0.005, resolution=0.001),
        "temperature": Sensor("T_C", "degC", 1.0, noise=0.3, resolution=0.1),
        "current": Sensor("I_A", "A", 1.0, noise=0.001, resolution=0.001),
    }
    columns = {"t_s": time}
    columns.update({s.column: sensor_reading(rng, sim[ch], s) for ch, s in sensors.items()})
    resolutions = {"t_s": 0.001} | {s.column: s.resolution for s in sensors.values()}
    write_session(HERE / "wire-bias-spring", manifest, columns, resolutions, truth_of(sensors), ",")


def blocked_session(rng: np.random.Generator) -> None:
    """Blocked force (load cell amplifier, volts, 10 N/V) and temperature at 100 Hz, TSV."""
    manifest = {
        "session": "wire-blocked",
        "device": "sma_wire",
        "description": "Flexinol-like 0.010 in wire held by a load cell (blocked), 2 N preload, "
        "650 mA for 8 s",
        "ambient_c": 23.0,
        "geometry": {
            "wire": {"diameter_m": 2.54e-4, "length_m": 0.10},
            "load": {"kind": "blocked", "preload_n": 2.0},
        },
        "protocol": {
            "kind": "current",
            "unit": "A",
            "steps": [[0.0, 0.0], [1.0, 0.65], [9.0, 0.0]],
        },
        "sensors": {
            "logger": {
                "file": "loadcell.tsv",
                "format": "tsv",
                "time": {"column": "time_ms", "unit": "ms"},
                "channels": {
                    # the amplifier reads 10 N per volt with a -12 mV zero error (offset = +0.12 N)
                    "force": {"column": "F_V", "unit": "V", "scale": 10.0, "offset": 0.12},
                    "temperature": {"column": "T_C", "unit": "degC"},
                },
            }
        },
    }
    time, sim = simulate(manifest, duration=24.0, rate_hz=100.0)
    sensors = {
        "force": Sensor("F_V", "V", 0.1, noise=0.002, resolution=0.0003, offset=-0.012),
        "temperature": Sensor("T_C", "degC", 1.0, noise=0.3, resolution=0.1),
    }
    columns = {"time_ms": time * 1e3}
    columns.update({s.column: sensor_reading(rng, sim[ch], s) for ch, s in sensors.items()})
    resolutions = {"time_ms": 1.0} | {s.column: s.resolution for s in sensors.values()}
    write_session(HERE / "wire-blocked", manifest, columns, resolutions, truth_of(sensors), "\t")


def truth_of(sensors: dict[str, Sensor]) -> dict:
    return {
        "parameters": dict(TRUTH),
        "other_parameters": "library defaults of sma_wire (calib models)",
        "generator": {"max_step_s": GENERATOR_STEP, "seed": SEED},
        "sensors": {
            ch: {
                "column": s.column,
                "unit": s.unit,
                "noise_1sigma": s.noise,
                "resolution": s.resolution,
                "raw_offset": s.offset,
            }
            for ch, s in sensors.items()
        },
    }


def main() -> None:
    rng = np.random.default_rng(SEED)
    bias_spring_session(rng)
    blocked_session(rng)


if __name__ == "__main__":
    main()
