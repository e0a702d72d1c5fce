"""``calib simulate``: run a device from a protocol (or its seed experiment) into a CSV table."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from calib.errors import CalibError
from calib.experiments import resolve_device, setup_of, to_inputs
from ingest.session import load_protocol_inputs, load_session
from models.base import Headline, Simulation
from models.errors import SetupError
from models.grid import MAX_GRID_POINTS
from models.parameters import ParameterSet

DEFAULT_DT = 0.01  # s, output spacing of calib simulate
TAIL_S = 10.0  # s simulated after a protocol's last break point when --t-end is not given


@dataclass(frozen=True)
class SimulationRun:
    """A simulation, a description of what was simulated, and (seed experiment) its headlines."""

    simulation: Simulation
    description: str
    headlines: tuple[Headline, ...] = ()


def run_simulation(
    model: str,
    *,
    params: ParameterSet,
    protocol_file: str | Path | None = None,
    session: str | Path | None = None,
    t_end: float | None = None,
    dt: float = DEFAULT_DT,
) -> SimulationRun:
    """Simulate ``model``: from a session's setup, a protocol file, or the seed experiment."""
    device = resolve_device(model)
    if not dt > 0:
        raise CalibError(f"--dt: must be > 0 s, found {dt!r}")
    if session is not None:
        loaded = load_session(session)
        setup = setup_of(loaded, device)
        inputs = to_inputs(device, loaded.inputs_protocols, str(loaded.manifest_path))
        what = f"session {loaded.manifest.session}"
        default_end = max(t.time[-1] for t in loaded.recording.traces.values())
    else:
        seed = device.seed_experiment()
        try:
            setup = device.setup(seed.geometry, seed.ambient_c)
        except SetupError as error:
            raise CalibError(str(error)) from None
        inputs, what, default_end = (
            seed.inputs,
            f"seed experiment: {seed.description}",
            seed.t_end,
        )
    if protocol_file is not None:
        inputs = to_inputs(device, load_protocol_inputs(protocol_file), str(protocol_file))
        what += f"; protocol from {protocol_file}"
        default_end = max(p.end_time for p in inputs.values()) + TAIL_S
    end = default_end if t_end is None else t_end
    if not end > 0:
        raise CalibError(f"--t-end: must be > 0 s, found {end!r}")
    rows = end / dt + 1
    if rows > MAX_GRID_POINTS:
        raise CalibError(
            f"--t-end {end:g} s with --dt {dt:g} s asks for {rows:.3g} output rows; expected at "
            f"most {MAX_GRID_POINTS:.0e} (a longer --dt, or a shorter --t-end)"
        )
    time = np.arange(0.0, end + 0.5 * dt, dt)
    simulation = device.simulate(params, inputs, time, setup=setup)
    seed_run = session is None and protocol_file is None and t_end is None
    return SimulationRun(simulation, what, device.headlines(simulation) if seed_run else ())


def simulation_table(simulation: Simulation, order: Sequence[str] = ()) -> str:
    """CSV text: ``time [s]`` then ``<channel> [<unit>]`` per output (DESIGN.md contract).

    Columns follow ``order`` (the device's declared outputs), then any other output.
    """
    columns = {"time [s]": simulation.time}
    names = [
        *[n for n in order if n in simulation.outputs],
        *[n for n in simulation.outputs if n not in order],
    ]
    for name in names:
        columns[f"{name} [{simulation.units[name]}]"] = simulation.outputs[name]
    return pd.DataFrame(columns).to_csv(index=False, float_format="%.10g", lineterminator="\n")


def summary_rows(simulation: Simulation) -> list[tuple[str, str, float, float, float]]:
    """(channel, unit, min, max, final value) of every output, for the terminal."""
    return [
        (name, simulation.units[name], float(np.min(v)), float(np.max(v)), float(v[-1]))
        for name, v in simulation.outputs.items()
    ]
