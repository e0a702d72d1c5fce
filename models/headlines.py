"""Headline outputs of a simulation: the few numbers a design study compares (pure numerics).

A sweep or a design optimises over these, not over whole time series: peak force, stroke,
rotation, peak temperature, time to 90 % of the stroke, electrical energy and efficiency, where
the device's outputs define them. Each device has a fixed list (``headline_outputs``), so a sweep
table has the same columns at every point; a value the run cannot define (an output the setup's
test does not produce, a stroke that never starts) is NaN.

"Drive end" is the end of the last interval in which an input protocol is non-zero (the heating
pulse), or the end of the run if the drive is still on; "drive start" the first time it is
non-zero. Values are in SI units (temperatures in degC).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from models.base import Inputs, Simulation

PLATEAU_WINDOW_S = 2.0  # s; a rotation plateau is the mean over the drive's last 2 s (seed 000)
RISE_FRACTION = 0.9  # "time to 90 %": 90 % of the rise from the initial value to the peak
MIN_RISE = 1e-12  # a rise below this (in the output's unit) never "starts": time to 90 % is NaN


@dataclass(frozen=True)
class HeadlineOutput:
    """A headline output: name (as in sweep columns), SI unit and what it is."""

    name: str
    unit: str
    description: str


Rule = Callable[[Simulation, Inputs], float]


def drive_window(inputs: Inputs, names: tuple[str, ...] | None = None) -> tuple[float, float]:
    """(drive start, drive end) [s] over the protocols ``names`` (default: all); inf if never on.

    The end is inf while the drive is still on at its last break point (the run's end applies).
    """
    start, end = math.inf, -math.inf
    for name, protocol in inputs.items():
        if names is not None and name not in names:
            continue
        on = np.flatnonzero(protocol.values != 0.0)
        if on.size == 0:
            continue
        start = min(start, float(protocol.time[on[0]]))
        last = on[-1]
        end = max(end, math.inf if last + 1 >= protocol.time.size else protocol.time[last + 1])
    return start, end


def _end_time(simulation: Simulation, inputs: Inputs, names: tuple[str, ...] | None) -> float:
    _, end = drive_window(inputs, names)
    last = float(simulation.time[-1])
    return last if not math.isfinite(end) else min(end, last)


def value_at(simulation: Simulation, channel: str, t: float) -> float:
    """``channel`` at ``t`` [s], linearly interpolated; NaN if the run lacks the channel."""
    if channel not in simulation.outputs:
        return math.nan
    return float(np.interp(t, simulation.time, simulation.outputs[channel]))


def peak(simulation: Simulation, channel: str) -> float:
    """The largest value of ``channel``; NaN if the run lacks it."""
    if channel not in simulation.outputs:
        return math.nan
    return float(np.max(simulation.outputs[channel]))


def time_to_fraction(time: np.ndarray, values: np.ndarray, start: float) -> float:
    """Time [s] after ``start`` at which ``values`` first reach 90 % of their rise to the peak.

    The rise is peak - value at ``start``; the crossing is interpolated linearly between samples.
    NaN if the rise is below MIN_RISE or ``start`` is not finite.
    """
    if not math.isfinite(start):
        return math.nan
    first = int(np.searchsorted(time, start))
    if first >= time.size:
        return math.nan
    base = float(values[first])
    rise = float(np.max(values[first:])) - base
    if not rise > MIN_RISE:
        return math.nan
    level = base + RISE_FRACTION * rise
    i = first + int(np.argmax(values[first:] >= level))
    if i == first:
        return float(time[i]) - start
    t0, t1, v0, v1 = time[i - 1], time[i], values[i - 1], values[i]
    return float(t0 + (level - v0) * (t1 - t0) / (v1 - v0)) - start


def _time_to_90(channel: str, names: tuple[str, ...] | None = None) -> Rule:
    def rule(simulation: Simulation, inputs: Inputs) -> float:
        if channel not in simulation.outputs:
            return math.nan
        start, _ = drive_window(inputs, names)
        return time_to_fraction(simulation.time, simulation.outputs[channel], start)

    return rule


def _peak(channel: str) -> Rule:
    return lambda simulation, inputs: peak(simulation, channel)


def _at_drive_end(channel: str, names: tuple[str, ...] | None = None) -> Rule:
    return lambda s, inputs: value_at(s, channel, _end_time(s, inputs, names))


def _plateau(channel: str, names: tuple[str, ...]) -> Rule:
    def rule(simulation: Simulation, inputs: Inputs) -> float:
        end = _end_time(simulation, inputs, names)
        window = (simulation.time >= end - PLATEAU_WINDOW_S) & (simulation.time <= end)
        if channel not in simulation.outputs or not window.any():
            return math.nan
        return float(np.mean(simulation.outputs[channel][window]))

    return rule


def electrical_energy(simulation: Simulation) -> float:
    """Integral of current x voltage over the run [J] (trapezoidal)."""
    power = simulation["current"] * simulation["voltage"]
    return float(np.trapezoid(power, simulation.time))


def contraction_work(simulation: Simulation) -> float:
    """Work the wire does on its load while it contracts [J]: sum of F dx over dx > 0."""
    dx = np.diff(simulation["displacement"])
    force = 0.5 * (simulation["force"][1:] + simulation["force"][:-1])
    return float(np.sum(force * np.clip(dx, 0.0, None)))


def _efficiency(simulation: Simulation, inputs: Inputs) -> float:
    energy = electrical_energy(simulation)
    return contraction_work(simulation) / energy if energy > 0 else math.nan


_WIRE: tuple[tuple[HeadlineOutput, Rule], ...] = (
    (HeadlineOutput("peak_force", "N", "largest axial force"), _peak("force")),
    (HeadlineOutput("stroke", "m", "largest contraction"), _peak("displacement")),
    (HeadlineOutput("peak_temperature", "degC", "largest wire temperature"), _peak("temperature")),
    (
        HeadlineOutput("time_to_90", "s", "from drive start to 90 % of the stroke"),
        _time_to_90("displacement"),
    ),
    (
        HeadlineOutput("energy", "J", "electrical energy, integral of current x voltage"),
        lambda s, i: electrical_energy(s),
    ),
    (
        HeadlineOutput("work", "J", "work done on the load while contracting, sum of F dx > 0"),
        lambda s, i: contraction_work(s),
    ),
    (HeadlineOutput("efficiency", "1", "work / electrical energy"), _efficiency),
)


def _snake() -> tuple[tuple[HeadlineOutput, Rule], ...]:
    rows: list[tuple[HeadlineOutput, Rule]] = []
    for j in (1, 2):
        wire = (f"wire_{j}",)
        rows += [
            (
                HeadlineOutput(
                    f"rotation_{j}", "rad", f"joint {j}: mean rotation over the drive's last 2 s"
                ),
                _plateau(f"angle_{j}", wire),
            ),
            (
                HeadlineOutput(f"peak_temperature_{j}", "degC", f"largest temperature of wire {j}"),
                _peak(f"temperature_{j}"),
            ),
            (
                HeadlineOutput(f"time_to_90_{j}", "s", f"joint {j}: to 90 % of its peak rotation"),
                _time_to_90(f"angle_{j}", wire),
            ),
        ]
    return tuple(rows)


def _curvature_index(simulation: Simulation, inputs: Inputs) -> float:
    left = float(simulation["curvature"][-1])
    return peak(simulation, "curvature") / left if left > 0 else math.inf


_BENDING: tuple[tuple[HeadlineOutput, Rule], ...] = (
    (HeadlineOutput("peak_curvature", "1/m", "largest rod curvature, k_max"), _peak("curvature")),
    (
        HeadlineOutput("final_curvature", "1/m", "curvature at the end of the run, k_left"),
        lambda s, i: float(s["curvature"][-1]),
    ),
    (
        HeadlineOutput("curvature_index", "1", "k_max / k_left (seed 003 Fig. 5)"),
        _curvature_index,
    ),
    (
        HeadlineOutput("peak_temperature_1", "degC", "largest temperature of w1"),
        _peak("temperature_1"),
    ),
    (
        HeadlineOutput("time_to_90", "s", "from the start of w1's drive to 90 % of k_max"),
        _time_to_90("curvature", ("duty_1",)),
    ),
)

_PPLUS: tuple[tuple[HeadlineOutput, Rule], ...] = (
    _BENDING[0],
    _BENDING[1],
    _BENDING[3],
    (
        HeadlineOutput("time_to_90", "s", "from t = 0 to 90 % of k_max"),
        lambda s, i: time_to_fraction(s.time, s["curvature"], float(s.time[0])),
    ),
)

_BIPENNATE: tuple[tuple[HeadlineOutput, Rule], ...] = (
    (HeadlineOutput("peak_force", "N", "largest blocked follower force"), _peak("force")),
    (
        HeadlineOutput("force_at_drive_end", "N", "blocked force when the current stops"),
        _at_drive_end("force"),
    ),
    (
        HeadlineOutput("torque_at_drive_end", "N*m", "paper torque when the current stops"),
        _at_drive_end("torque"),
    ),
    (
        HeadlineOutput("rotation", "rad", "cam angle theta + beta when the current stops"),
        _at_drive_end("angle"),
    ),
    (HeadlineOutput("stroke", "m", "largest follower displacement"), _peak("displacement")),
    (
        HeadlineOutput("peak_temperature", "degC", "largest spring temperature"),
        _peak("temperature"),
    ),
    (
        HeadlineOutput("time_to_90", "s", "from drive start to 90 % of the peak blocked force"),
        _time_to_90("force"),
    ),
)


def _lowest(channel: str) -> Rule:
    return lambda s, i: float(np.min(s[channel])) if channel in s.outputs else math.nan


_ISOBARIC: tuple[tuple[HeadlineOutput, Rule], ...] = (
    (HeadlineOutput("peak_strain", "1", "largest strain"), _peak("strain")),
    (
        HeadlineOutput("strain_range", "1", "largest minus smallest strain (the stroke)"),
        lambda s, i: float(np.ptp(s["strain"])),
    ),
    (
        HeadlineOutput("lowest_martensite_fraction", "1", "how far the transformation went"),
        _lowest("martensite_fraction"),
    ),
)

_GENERIC_UNITS = ("N", "m", "rad", "degC", "N*m", "1/m")  # a peak of these is a headline


def generic_headlines(outputs: Mapping[str, str]) -> tuple[tuple[HeadlineOutput, Rule], ...]:
    """``peak_<output>`` of every force, length, angle, temperature, torque or curvature output,
    and the time to 90 % of the first of them (for devices without a dedicated list)."""
    names = [n for n, unit in outputs.items() if unit in _GENERIC_UNITS]
    rows: list[tuple[HeadlineOutput, Rule]] = [
        (HeadlineOutput(f"peak_{n}", outputs[n], f"largest {n}"), _peak(n)) for n in names
    ]
    if names:
        rows.append(
            (
                HeadlineOutput("time_to_90", "s", f"from drive start to 90 % of peak {names[0]}"),
                _time_to_90(names[0]),
            )
        )
    return tuple(rows)


DEDICATED: dict[str, tuple[tuple[HeadlineOutput, Rule], ...]] = {
    "sma_wire": _WIRE,
    "snake_wire": _snake(),
    "esmaa_bending": _BENDING,
    "esmaa_bending_pplus": _PPLUS,
    "bipennate_rotary": _BIPENNATE,
    "isobaric": _ISOBARIC,
}


def _rules(device: str, outputs: Mapping[str, str]) -> tuple[tuple[HeadlineOutput, Rule], ...]:
    return DEDICATED.get(device) or generic_headlines(outputs)


def headline_outputs(device: str, outputs: Mapping[str, str]) -> tuple[HeadlineOutput, ...]:
    """The headline outputs of ``device`` (``outputs``: its declared output -> unit)."""
    return tuple(spec for spec, _ in _rules(device, outputs))


def headline_values(
    device: str, outputs: Mapping[str, str], simulation: Simulation, inputs: Inputs
) -> dict[str, float]:
    """Every headline output of ``simulation`` (run with ``inputs``), NaN where undefined."""
    return {spec.name: float(rule(simulation, inputs)) for spec, rule in _rules(device, outputs)}
